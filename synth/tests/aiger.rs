//! AIGER front-end: parsing (ASCII, binary, AIGER 1.9), validation errors with locations,
//! the `aag` writer, and the safety game checked against a direct AIG simulation.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use synth::{
    aiger_game, aiger_game_with, parse_aiger, Aig, AigOrder, Biodivine, BitRole, Budget, Engine,
    Error, Game, LatchReset, Oxidd, Sifting,
};

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/aiger")
}

fn read_data(name: &str) -> Vec<u8> {
    std::fs::read(data_dir().join(name)).unwrap()
}

fn parse_data(name: &str) -> Aig {
    parse_aiger(name, &read_data(name)).unwrap()
}

// ----- A direct AIG simulator ---------------------------------------------------------------

/// Values of every variable for given input and latch values (AND gates in any order).
fn simulate(aig: &Aig, inputs: &[bool], latches: &[bool]) -> HashMap<u32, bool> {
    let mut val: HashMap<u32, bool> = HashMap::new();
    val.insert(0, false);
    for (x, v) in aig.inputs().iter().zip(inputs) {
        val.insert(x.lit / 2, *v);
    }
    for (x, v) in aig.latches().iter().zip(latches) {
        val.insert(x.lit / 2, *v);
    }
    // Fixpoint over the gates: the graph is acyclic, so at most |ands| rounds.
    let mut left: Vec<_> = aig.ands().to_vec();
    while !left.is_empty() {
        let before = left.len();
        left.retain(|g| {
            let a = val.get(&(g.rhs0 / 2)).map(|v| v ^ (g.rhs0 % 2 == 1));
            let b = val.get(&(g.rhs1 / 2)).map(|v| v ^ (g.rhs1 % 2 == 1));
            match (a, b) {
                (Some(a), Some(b)) => {
                    val.insert(g.lhs / 2, a && b);
                    false
                }
                _ => true,
            }
        });
        assert!(left.len() < before, "simulation stuck: cyclic AIG accepted");
    }
    val
}

fn lit_value(val: &HashMap<u32, bool>, lit: u32) -> bool {
    val[&(lit / 2)] ^ (lit % 2 == 1)
}

/// For every full assignment of the game's variables: latch functions, error, assumption and
/// initial states equal the simulation.
fn check_game_against_simulation<E: Engine>(aig: &Aig, game: &Game<E>) {
    let n = game.engine.num_vars() as usize;
    assert!(n <= 16, "too many variables for an exhaustive check");
    let ni = aig.inputs().len();
    let nl = aig.latches().len();
    assert_eq!(game.signals.len(), ni + nl);
    assert_eq!(game.latches.len(), nl);
    assert_eq!(n, ni + 2 * nl);
    // Signals: inputs in file order, then latches in file order.
    let in_var: Vec<usize> = (0..ni).map(|i| game.signals[i].bits[0].index()).collect();
    let l_var: Vec<usize> = (0..nl)
        .map(|l| game.signals[ni + l].bits[0].index())
        .collect();
    for (l, latch) in game.latches.iter().enumerate() {
        assert_eq!(latch.cur.index(), l_var[l]);
        assert_eq!(latch.next.index(), l_var[l] + 1, "next var follows cur var");
        assert_eq!(game.bits[latch.cur.index()].role, BitRole::State);
        assert_eq!(game.bits[latch.next.index()].role, BitRole::Next);
    }
    for (i, v) in in_var.iter().enumerate() {
        let want = if aig.is_controllable(i) {
            BitRole::Control
        } else {
            BitRole::Input
        };
        assert_eq!(game.bits[*v].role, want);
    }
    let (err_lit, _) = aig.error_literal().unwrap();
    for bits in 0u32..(1 << n) {
        let asg: Vec<bool> = (0..n).map(|k| bits >> k & 1 == 1).collect();
        let ins: Vec<bool> = in_var.iter().map(|v| asg[*v]).collect();
        let ls: Vec<bool> = l_var.iter().map(|v| asg[*v]).collect();
        let val = simulate(aig, &ins, &ls);
        for (l, x) in aig.latches().iter().enumerate() {
            assert_eq!(
                game.engine.eval(&game.latches[l].func, &asg),
                lit_value(&val, x.next),
                "latch {l} at {asg:?}"
            );
        }
        assert_eq!(game.safe.len(), 1);
        assert_eq!(
            !game.engine.eval(&game.safe[0].bdd, &asg),
            lit_value(&val, err_lit),
            "error at {asg:?}"
        );
        let assume = aig.constraints().iter().all(|c| lit_value(&val, c.lit));
        assert_eq!(game.engine.eval(&game.assume, &asg), assume);
        let init = aig.latches().iter().zip(&ls).all(|(x, v)| match x.reset {
            LatchReset::Zero => !v,
            LatchReset::One => *v,
            LatchReset::Uninitialized => true,
        });
        assert_eq!(game.engine.eval(&game.init, &asg), init);
    }
}

// ----- A tiny binary encoder (the AIGER binary format, written independently) -------------

fn varint(mut x: u32, out: &mut Vec<u8>) {
    while x & !0x7f != 0 {
        out.push((x & 0x7f) as u8 | 0x80);
        x >>= 7;
    }
    out.push(x as u8);
}

/// Binary encoding of an AIG that is already in binary normal form (inputs 2..2I, latches
/// next, AND gates with increasing lhs and rhs0 >= rhs1).
fn to_binary(aig: &Aig) -> Vec<u8> {
    let mut s = format!(
        "aig {} {} {} {} {}",
        aig.max_var(),
        aig.inputs().len(),
        aig.latches().len(),
        aig.outputs().len(),
        aig.ands().len()
    );
    let extra = [
        aig.bad().len(),
        aig.constraints().len(),
        aig.justice().len(),
        aig.fairness().len(),
    ];
    if extra.iter().any(|x| *x > 0) {
        for x in extra {
            s.push_str(&format!(" {x}"));
        }
    }
    s.push('\n');
    for l in aig.latches() {
        match l.reset {
            LatchReset::Zero => s.push_str(&format!("{}\n", l.next)),
            LatchReset::One => s.push_str(&format!("{} 1\n", l.next)),
            LatchReset::Uninitialized => s.push_str(&format!("{} {}\n", l.next, l.lit)),
        }
    }
    for o in aig
        .outputs()
        .iter()
        .chain(aig.bad())
        .chain(aig.constraints())
    {
        s.push_str(&format!("{}\n", o.lit));
    }
    let mut out = s.into_bytes();
    for g in aig.ands() {
        let (a, b) = if g.rhs0 >= g.rhs1 {
            (g.rhs0, g.rhs1)
        } else {
            (g.rhs1, g.rhs0)
        };
        varint(g.lhs - a, &mut out);
        varint(a - b, &mut out);
    }
    let mut t = String::new();
    for (k, x) in aig.inputs().iter().enumerate() {
        if let Some(n) = &x.name {
            t.push_str(&format!("i{k} {n}\n"));
        }
    }
    for (k, x) in aig.latches().iter().enumerate() {
        if let Some(n) = &x.name {
            t.push_str(&format!("l{k} {n}\n"));
        }
    }
    for (k, x) in aig.outputs().iter().enumerate() {
        if let Some(n) = &x.name {
            t.push_str(&format!("o{k} {n}\n"));
        }
    }
    for (k, x) in aig.bad().iter().enumerate() {
        if let Some(n) = &x.name {
            t.push_str(&format!("b{k} {n}\n"));
        }
    }
    for (k, x) in aig.constraints().iter().enumerate() {
        if let Some(n) = &x.name {
            t.push_str(&format!("c{k} {n}\n"));
        }
    }
    if let Some(c) = aig.comments() {
        t.push_str("c\n");
        t.push_str(c);
    }
    out.extend_from_slice(t.as_bytes());
    out
}

// ----- Random AIGs in binary normal form ----------------------------------------------------

fn random_aag(rng: &mut ChaCha8Rng) -> String {
    let ni = rng.gen_range(0..4u32);
    let nl = rng.gen_range(0..4u32);
    let na = rng.gen_range(0..8u32);
    let nc = rng.gen_range(0..2u32);
    let m = ni + nl + na;
    let lit_below = |rng: &mut ChaCha8Rng, var_limit: u32| -> u32 {
        let v = rng.gen_range(0..var_limit);
        2 * v + rng.gen_range(0..2)
    };
    let mut ands = Vec::new();
    for k in 0..na {
        let lhs_var = ni + nl + k + 1;
        let a = lit_below(rng, lhs_var);
        let b = lit_below(rng, lhs_var);
        ands.push((2 * lhs_var, a.max(b), a.min(b)));
    }
    let any_lit = |rng: &mut ChaCha8Rng| lit_below(rng, m + 1);
    let mut s = if nc > 0 {
        format!("aag {m} {ni} {nl} 1 {na} 0 {nc} 0 0\n")
    } else {
        format!("aag {m} {ni} {nl} 1 {na}\n")
    };
    for i in 0..ni {
        s.push_str(&format!("{}\n", 2 * (i + 1)));
    }
    for l in 0..nl {
        let lit = 2 * (ni + l + 1);
        let next = any_lit(rng);
        match rng.gen_range(0..3) {
            0 => s.push_str(&format!("{lit} {next}\n")),
            1 => s.push_str(&format!("{lit} {next} 1\n")),
            _ => s.push_str(&format!("{lit} {next} {lit}\n")),
        }
    }
    let out = any_lit(rng);
    s.push_str(&format!("{out}\n"));
    for _ in 0..nc {
        // Constraints over latches and uncontrollable inputs only: use latch literals.
        if nl > 0 {
            let l = rng.gen_range(0..nl);
            s.push_str(&format!("{}\n", 2 * (ni + l + 1) + rng.gen_range(0..2)));
        } else {
            s.push_str("1\n");
        }
    }
    for (lhs, a, b) in ands {
        s.push_str(&format!("{lhs} {a} {b}\n"));
    }
    for i in 0..ni {
        if rng.gen_bool(0.5) {
            s.push_str(&format!("i{i} controllable_c{i}\n"));
        } else if rng.gen_bool(0.5) {
            s.push_str(&format!("i{i} env{i}\n"));
        }
    }
    if rng.gen_bool(0.5) {
        s.push_str("c\nrandom\n");
    }
    s
}

// ----- Tests --------------------------------------------------------------------------------

const ALL_ORDERS: [AigOrder; 5] = [
    AigOrder::Structural,
    AigOrder::Deep,
    AigOrder::Force,
    AigOrder::File,
    AigOrder::Auto,
];

const DATA_FILES: [&str; 4] = [
    "cancel_real.aag",
    "echo_unreal.aag",
    "reset19.aag",
    "noname.aag",
];

#[test]
fn parses_hand_written_files() {
    let a = parse_data("cancel_real.aag");
    assert_eq!(a.max_var(), 4);
    assert_eq!(a.inputs().len(), 2);
    assert_eq!(a.latches().len(), 1);
    assert_eq!(a.latches()[0].next, 8);
    assert_eq!(a.latches()[0].reset, LatchReset::Zero);
    assert_eq!(a.latches()[0].name.as_deref(), Some("pending"));
    assert_eq!(a.outputs()[0].lit, 6);
    assert_eq!(a.ands().len(), 1);
    assert!(!a.is_controllable(0));
    assert!(a.is_controllable(1));
    assert!(!a.is_controllable(7));
    assert!(a.comments().unwrap().starts_with("Hand-written"));
    assert!(!a.is_binary());

    let r = parse_data("reset19.aag");
    assert_eq!(r.outputs().len(), 0);
    assert_eq!(r.bad().len(), 1);
    assert_eq!(r.bad()[0].name.as_deref(), Some("bad"));
    assert_eq!(r.constraints().len(), 1);
    assert_eq!(r.constraints()[0].lit, 13);
    assert_eq!(r.latches()[0].reset, LatchReset::One);
    assert_eq!(r.latches()[1].reset, LatchReset::Uninitialized);
    assert_eq!(r.error_literal().unwrap(), (10, "bad".to_string()));

    let n = parse_data("noname.aag");
    assert_eq!(n.input_name(2), "i2");
    assert_eq!(n.latch_name(0), "l0");
    assert!(n.comments().is_none());
}

#[test]
fn games_match_simulation_on_hand_written_files() {
    fn on<E: Engine>() {
        for f in DATA_FILES {
            let aig = parse_data(f);
            for order in ALL_ORDERS {
                let game = aiger_game_with::<E>(&aig, order, Budget::unlimited()).unwrap();
                check_game_against_simulation(&aig, &game);
            }
        }
    }
    on::<Biodivine>();
    on::<Oxidd>();
    on::<Sifting<16>>();
}

#[test]
fn game_fields_of_cancel_real() {
    let aig = parse_data("cancel_real.aag");
    let g = aiger_game::<Biodivine>(&aig, Budget::unlimited()).unwrap();
    assert_eq!(g.name, "cancel_real");
    // Structural order: error = pending (latch), then its next function !c & u (first
    // fan-in first).
    let names: Vec<&str> = g.bits.iter().map(|b| b.name.as_str()).collect();
    assert_eq!(names, ["pending", "pending'", "controllable_c", "u"]);
    assert_eq!(g.inputs.len(), 1);
    assert_eq!(g.bit_name(g.inputs[0]), "u");
    assert_eq!(g.controls.len(), 1);
    assert!(!g.controls[0].prefer);
    assert_eq!(g.bit_name(g.controls[0].var), "controllable_c");
    assert_eq!(g.safe[0].label, "AIGER error output err stays 0");
    assert!(g.objectives.is_empty());
    assert!(g.engine.is_const(&g.assume, true));

    let f = aiger_game_with::<Biodivine>(&aig, AigOrder::File, Budget::unlimited()).unwrap();
    let names: Vec<&str> = f.bits.iter().map(|b| b.name.as_str()).collect();
    assert_eq!(names, ["u", "controllable_c", "pending", "pending'"]);
}

#[test]
fn structural_order_follows_the_error_cone() {
    // Error depends on input 2 and latch 1 only; latch 1's next depends on input 0; latch 0 and
    // input 1 are unreferenced and go last, in file order.
    let src = "aag 6 3 2 1 1\n2\n4\n6\n8 0\n10 2\n12\n12 10 6\n";
    let aig = parse_aiger("s.aag", src.as_bytes()).unwrap();
    let g = aiger_game::<Biodivine>(&aig, Budget::unlimited()).unwrap();
    let names: Vec<&str> = g.bits.iter().map(|b| b.name.as_str()).collect();
    assert_eq!(names, ["l1", "l1'", "i2", "i0", "i1", "l0", "l0'"]);
}

#[test]
fn order_names_parse() {
    for (s, o) in [
        ("structural", AigOrder::Structural),
        ("deep", AigOrder::Deep),
        ("file", AigOrder::File),
        ("force", AigOrder::Force),
        ("auto", AigOrder::Auto),
    ] {
        assert_eq!(s.parse::<AigOrder>().unwrap(), o);
    }
    assert_eq!(AigOrder::default(), AigOrder::Structural);
    let e = "dfs".parse::<AigOrder>().unwrap_err();
    assert!(e.to_string().contains("`dfs`"));
}

#[test]
fn deep_order_searches_latches_at_once() {
    // Error = l0 & i1; l0's next = i0. Structural: l0, i1, then i0 (from l0's function);
    // deep: l0, i0 (at once), then i1.
    let src = "aag 4 2 1 1 1\n2\n4\n6 2\n8\n8 6 4\n";
    let aig = parse_aiger("d.aag", src.as_bytes()).unwrap();
    let names = |o| {
        let g = aiger_game_with::<Biodivine>(&aig, o, Budget::unlimited()).unwrap();
        g.bits.iter().map(|b| b.name.clone()).collect::<Vec<_>>()
    };
    assert_eq!(names(AigOrder::Structural), ["l0", "l0'", "i1", "i0"]);
    assert_eq!(names(AigOrder::Deep), ["l0", "l0'", "i0", "i1"]);
}

#[test]
fn random_games_match_simulation() {
    let mut rng = ChaCha8Rng::seed_from_u64(0xA16E5);
    for _ in 0..300 {
        let text = random_aag(&mut rng);
        let aig = parse_aiger("random.aag", text.as_bytes()).unwrap();
        for order in ALL_ORDERS {
            let game = aiger_game_with::<Biodivine>(&aig, order, Budget::unlimited()).unwrap();
            check_game_against_simulation(&aig, &game);
            let game = aiger_game_with::<Oxidd>(&aig, order, Budget::unlimited()).unwrap();
            check_game_against_simulation(&aig, &game);
        }
        // Writer round trip and binary encoding give the same structure.
        let again = parse_aiger("again.aag", aig.write_aag().as_bytes()).unwrap();
        assert_eq!(aig, again, "{text}");
        let bin = parse_aiger("random.aig", &to_binary(&aig)).unwrap();
        assert!(bin.is_binary());
        assert_eq!(aig, bin, "{text}");
    }
}

#[test]
fn write_round_trip_on_hand_written_files() {
    for f in DATA_FILES {
        let aig = parse_data(f);
        let text = aig.write_aag();
        let again = parse_aiger(f, text.as_bytes()).unwrap();
        assert_eq!(aig, again);
        assert_eq!(text, again.write_aag());
    }
    // Files with a canonical header are reproduced byte for byte.
    let src = read_data("reset19.aag");
    assert_eq!(parse_data("reset19.aag").write_aag().as_bytes(), &src[..]);
}

#[test]
fn binary_file_matches_ascii() {
    for f in ["cancel_real", "reset19"] {
        let ascii = parse_data(&format!("{f}.aag"));
        let encoded = to_binary(&ascii);
        let path = data_dir().join(format!("{f}.aig"));
        if std::env::var_os("UPDATE_SNAPSHOTS").is_some() {
            std::fs::write(&path, &encoded).unwrap();
        }
        let stored = std::fs::read(&path).unwrap();
        assert_eq!(
            stored, encoded,
            "{f}.aig is stale (UPDATE_SNAPSHOTS=1 regenerates it)"
        );
        let bin = parse_aiger(&format!("{f}.aig"), &stored).unwrap();
        assert!(bin.is_binary());
        assert_eq!(bin, ascii);
        let game = aiger_game::<Biodivine>(&bin, Budget::unlimited()).unwrap();
        check_game_against_simulation(&bin, &game);
    }
}

#[test]
fn binary_multi_byte_deltas() {
    // 200 inputs; one AND gate of the first and the last input: deltas need two bytes.
    let mut bytes = b"aig 201 200 0 1 1\n402\n".to_vec();
    varint(402 - 400, &mut bytes);
    varint(400 - 2, &mut bytes);
    let aig = parse_aiger("wide.aig", &bytes).unwrap();
    assert_eq!(aig.ands()[0].lhs, 402);
    assert_eq!(aig.ands()[0].rhs0, 400);
    assert_eq!(aig.ands()[0].rhs1, 2);
}

#[test]
fn rejects_liveness_and_ambiguous_errors() {
    let cases: [(&str, &str, &str); 4] = [
        (
            "j.aag",
            "aag 1 1 0 0 0 0 0 1 0\n2\n1\n2\n",
            "j.aag:1:19: not a safety game",
        ),
        (
            "f.aag",
            "aag 1 1 0 0 0 0 0 0 1\n2\n3\n",
            "f.aag:1:21: not a safety game",
        ),
        (
            "two.aag",
            "aag 1 1 0 2 0\n2\n2\n3\n",
            "two.aag:1:11: not a safety game",
        ),
        (
            "none.aag",
            "aag 1 1 0 0 0\n2\n",
            "none.aag:1:11: not a safety game",
        ),
    ];
    for (name, src, want) in cases {
        let aig = parse_aiger(name, src.as_bytes()).unwrap();
        let err = aiger_game::<Biodivine>(&aig, Budget::unlimited()).unwrap_err();
        let msg = err.to_string();
        assert!(msg.starts_with(want), "{name}: got `{msg}`, want `{want}`");
    }
}

#[test]
fn rejects_constraints_on_controllable_inputs() {
    let src = "aag 1 1 0 1 0 0 1 0 0\n2\n0\n2\ni0 controllable_x\n";
    let aig = parse_aiger("cc.aag", src.as_bytes()).unwrap();
    let msg = aiger_game::<Biodivine>(&aig, Budget::unlimited())
        .unwrap_err()
        .to_string();
    assert!(msg.starts_with("cc.aag:1:17:"), "{msg}");
    assert!(msg.contains("controllable_x"), "{msg}");
}

#[test]
fn budget_exhaustion_is_reported() {
    // A 10-input parity chain with a node limit of 3.
    let mut s = String::from("aag 40 10 0 1 30\n");
    for i in 1..=10 {
        s.push_str(&format!("{}\n", 2 * i));
    }
    // x_k = x_{k-1} xor in_k, as three gates each.
    let mut acc = 2u32;
    let mut next = 11u32;
    let mut gates = String::new();
    for i in 2..=10u32 {
        let b = 2 * i;
        let (g1, g2, g3) = (2 * next, 2 * next + 2, 2 * next + 4);
        gates.push_str(&format!("{g1} {acc} {}\n", b + 1));
        gates.push_str(&format!("{g2} {} {b}\n", acc + 1));
        gates.push_str(&format!("{g3} {} {}\n", g1 + 1, g2 + 1));
        acc = g3 + 1;
        next += 3;
    }
    // Pad to 30 gates with a dummy gate chain.
    for k in 0..3u32 {
        gates.push_str(&format!("{} 2 4\n", 2 * (next + k)));
    }
    s.push_str(&format!("{acc}\n"));
    s.push_str(&gates);
    let aig = parse_aiger("parity.aag", s.as_bytes()).unwrap();
    fn on<E: Engine>(aig: &Aig) {
        let ok = aiger_game::<E>(aig, Budget::unlimited());
        assert!(ok.is_ok());
        let Err(err) = aiger_game::<E>(aig, Budget::new(Some(3), None)) else {
            panic!("{}: a node limit of 3 must stop the parity chain", E::NAME);
        };
        assert!(matches!(err, Error::Exhausted(_)), "{} {err}", E::NAME);
    }
    on::<Biodivine>(&aig);
    on::<Oxidd>(&aig);
    on::<Sifting>(&aig);
}

/// Each malformed file gives an error located at `name:line:col` with a telling message.
#[test]
fn malformed_files_give_located_errors() {
    let cases: &[(&[u8], &str, &str)] = &[
        (b"hello\n", "bad.aag:1:1:", "not an AIGER file"),
        (b"aag 1 1 0\n", "bad.aag:1:1:", "malformed header"),
        (b"aag 1 x 0 0 0\n", "bad.aag:1:7:", "expected a number"),
        (
            b"aag 1 1 1 0 0\n2\n4 2\n",
            "bad.aag:1:5:",
            "M = 1 is smaller than I + L + A = 2",
        ),
        (b"aag 1 1 0 0 0\n3\n", "bad.aag:2:1:", "even"),
        (b"aag 1 1 0 0 0\n0\n", "bad.aag:2:1:", "constant"),
        (b"aag 1 1 0 1 0\n2\n4\n", "bad.aag:3:1:", "out of range"),
        (b"aag 2 2 0 0 0\n2\n2\n", "bad.aag:3:1:", "defined twice"),
        (
            b"aag 2 1 0 1 1\n2\n4\n4 2 6\n",
            "bad.aag:4:5:",
            "out of range",
        ),
        (
            b"aag 3 1 0 1 1\n2\n4\n4 2 6\n",
            "bad.aag:4:5:",
            "not an input, latch or AND",
        ),
        (
            b"aag 3 1 0 1 2\n2\n4\n4 2 6\n6 4 2\n",
            "bad.aag:",
            "cyclic definition",
        ),
        (b"aag 2 1 0 1 1\n2\n4\n5 2 2\n", "bad.aag:4:1:", "even"),
        (
            b"aag 2 1 0 1 1\n2\n4\n4 2\n",
            "bad.aag:4:1:",
            "expected 3 numbers, found 2",
        ),
        (
            b"aag 2 1 0 1 1\n2\n4\n4 2 3 9\n",
            "bad.aag:4:7:",
            "expected 3 numbers, found 4",
        ),
        (
            b"aag 2 1 1 1 0\n2\n4 2 7\n4\n",
            "bad.aag:3:5:",
            "latch reset",
        ),
        (b"aag 3 1 0 1 2\n2\n4\n", "bad.aag:4:1:", "end of file"),
        (
            b"aag 2 1 0 1 1\n2\n4\n4 2 x\n",
            "bad.aag:4:5:",
            "expected a number",
        ),
        (
            b"aag 2 1 0 1 1\n2\n4\n4 2 \x01\n",
            "bad.aag:4:5:",
            "non-text byte 0x01",
        ),
        (
            b"aag 1 1 0 0 0\n2\ni1 foo\n",
            "bad.aag:3:2:",
            "only 1 input",
        ),
        (
            b"aag 1 1 0 0 0\n2\ni0 a\ni0 b\n",
            "bad.aag:4:1:",
            "named twice",
        ),
        (
            b"aag 1 1 0 0 0\n2\nx0 a\n",
            "bad.aag:3:1:",
            "unexpected `x0`",
        ),
        (
            b"aag 1 1 0 0 0\n2\ni0\n",
            "bad.aag:3:1:",
            "malformed symbol",
        ),
        (
            b"aag 1 1 0 0 0\n2\n99999999999\n",
            "bad.aag:3:1:",
            "unexpected",
        ),
        (b"aag 1 1 0 0 0\n99999999999\n", "bad.aag:2:1:", "too large"),
        (b"aag 1 1 0 0 0 1\n2\n", "bad.aag:3:1:", "end of file"),
    ];
    for (src, loc, msg) in cases {
        let err = parse_aiger("bad.aag", src).unwrap_err();
        let text = err.to_string();
        assert!(
            text.starts_with(loc) && text.contains(msg),
            "{:?}: got `{text}`, want `{loc}` ... `{msg}`",
            String::from_utf8_lossy(src)
        );
        assert!(matches!(err, Error::Input(_)));
    }
}

#[test]
fn malformed_binary_files_give_located_errors() {
    let cases: &[(&[u8], &str, &str)] = &[
        // M != I + L + A.
        (
            b"aig 3 1 0 1 1\n4\n\x02\x02",
            "bad.aig:1:5:",
            "M = I + L + A",
        ),
        // Truncated inside the AND gates (a varint with its continuation bit set).
        (b"aig 2 1 0 1 1\n4\n\x82", "bad.aig:3:2:", "end of file"),
        // Missing the second delta.
        (b"aig 2 1 0 1 1\n4\n\x02", "bad.aig:3:2:", "end of file"),
        // First delta larger than the lhs.
        (b"aig 2 1 0 1 1\n4\n\x05\x00", "bad.aig:3:1:", "first delta"),
        // Zero delta: a self-loop.
        (b"aig 2 1 0 1 1\n4\n\x00\x00", "bad.aig:3:1:", "first delta"),
        // Second delta larger than the first fan-in.
        (
            b"aig 2 1 0 1 1\n4\n\x01\x07",
            "bad.aig:3:2:",
            "second delta",
        ),
        // Latch reset nonsense.
        (b"aig 1 0 1 0 0\n2 5\n", "bad.aig:2:3:", "latch reset"),
        // Varint overflow.
        (
            b"aig 2 1 0 1 1\n4\n\xff\xff\xff\xff\x7f\x00",
            "bad.aig:3:1:",
            "32 bits",
        ),
        // Garbage after the gates.
        (
            b"aig 2 1 0 1 1\n4\n\x02\x02zz\n",
            "bad.aig:3:3:",
            "unexpected `zz`",
        ),
        // Far too many implicit inputs.
        (
            b"aig 99999999 99999999 0 0 0\n",
            "bad.aig:1:14:",
            "too many inputs",
        ),
        // Header announces more gates than bytes.
        (b"aig 1000 0 0 0 1000\n", "bad.aig:2:1:", "end of file"),
    ];
    for (src, loc, msg) in cases {
        let err = parse_aiger("bad.aig", src).unwrap_err();
        let text = err.to_string();
        assert!(
            text.starts_with(loc) && text.contains(msg),
            "{:?}: got `{text}`, want `{loc}` ... `{msg}`",
            String::from_utf8_lossy(src)
        );
    }
    // The diagnostic renders (the span lies inside the lossy text).
    for (src, _, _) in cases {
        let err = parse_aiger("bad.aig", src).unwrap_err();
        let mut out = String::new();
        miette::GraphicalReportHandler::new()
            .render_report(&mut out, &err)
            .unwrap();
        assert!(out.contains("bad.aig"));
    }
}

/// Random byte mutations and truncations of valid files never panic; errors are located.
#[test]
fn fuzzed_inputs_never_panic() {
    let mut seeds: Vec<(String, Vec<u8>)> = Vec::new();
    for f in DATA_FILES {
        let bytes = read_data(f);
        let aig = parse_aiger(f, &bytes).unwrap();
        seeds.push((f.to_string(), bytes));
        seeds.push((f.replace(".aag", ".aig"), to_binary(&aig)));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut oks = 0;
    for round in 0..4000 {
        let (name, base) = &seeds[round % seeds.len()];
        let mut b = base.clone();
        let edits = rng.gen_range(1..4);
        for _ in 0..edits {
            if b.is_empty() {
                break;
            }
            let at = rng.gen_range(0..b.len());
            match rng.gen_range(0..6) {
                0 => b.truncate(at),
                1 => b[at] = rng.gen(),
                2 => b[at] = b"0123456789 \n"[rng.gen_range(0..12)],
                3 => {
                    b.remove(at);
                }
                4 => b.insert(at, rng.gen()),
                _ => b.insert(at, b"0123456789 \n"[rng.gen_range(0..12)]),
            }
        }
        match parse_aiger(name, &b) {
            Ok(aig) => {
                oks += 1;
                let again = parse_aiger(name, aig.write_aag().as_bytes()).unwrap();
                assert_eq!(aig, again);
                let budget = Budget::new(Some(10_000), None);
                if let Ok(game) = aiger_game::<Biodivine>(&aig, budget) {
                    if game.engine.num_vars() <= 10 {
                        check_game_against_simulation(&aig, &game);
                    }
                }
            }
            Err(e) => {
                let text = e.to_string();
                let prefix = format!("{name}:");
                assert!(text.starts_with(&prefix), "{text}");
                let mut out = String::new();
                miette::GraphicalReportHandler::new()
                    .render_report(&mut out, &e)
                    .unwrap();
            }
        }
    }
    assert!(oks > 0);
}

// ----- The shared SYNTCOMP benchmarks (when present) ----------------------------------------

fn syntcomp_dir() -> Option<PathBuf> {
    let dir = match std::env::var_os("DCS_SYNTCOMP_DIR") {
        Some(d) => PathBuf::from(d),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/benchmarks/syntcomp"),
    };
    dir.join("INDEX.tsv").exists().then_some(dir)
}

#[test]
fn parses_syntcomp_benchmarks() {
    let Some(dir) = syntcomp_dir() else {
        eprintln!("SYNTCOMP benchmarks not found; skipped");
        return;
    };
    let index = std::fs::read_to_string(dir.join("INDEX.tsv")).unwrap();
    let mut lines = index.lines();
    let header: Vec<&str> = lines.next().unwrap().split('\t').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (cf, cl, ca) = (col("file"), col("latches"), col("ands"));
    let mut count = 0;
    for line in lines.filter(|l| !l.trim().is_empty()) {
        let f: Vec<&str> = line.split('\t').collect();
        let bytes = std::fs::read(dir.join(f[cf])).unwrap();
        let aig = parse_aiger(f[cf], &bytes).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            aig.latches().len(),
            f[cl].parse::<usize>().unwrap(),
            "{}",
            f[cf]
        );
        assert_eq!(
            aig.ands().len(),
            f[ca].parse::<usize>().unwrap(),
            "{}",
            f[ca]
        );
        let (err, _) = aig.error_literal().unwrap();
        assert!(err <= 2 * aig.max_var() + 1);
        let again = parse_aiger(f[cf], aig.write_aag().as_bytes()).unwrap();
        assert_eq!(aig, again, "{}", f[cf]);
        let game = aiger_game::<Biodivine>(&aig, Budget::new(Some(1 << 18), None));
        match game {
            Ok(g) => {
                assert_eq!(g.latches.len(), aig.latches().len());
                let n = (0..aig.inputs().len())
                    .filter(|i| aig.is_controllable(*i))
                    .count();
                assert_eq!(g.controls.len(), n);
                assert!(n > 0, "{}: no controllable input", f[cf]);
                if g.engine.num_vars() <= 12 {
                    check_game_against_simulation(&aig, &g);
                }
            }
            Err(Error::Exhausted(_)) => {}
            Err(e) => panic!("{e}"),
        }
        count += 1;
    }
    assert!(count > 0);
}

/// Outputs, properties and next-state values of `a` and `b` agree on random valuations (same
/// input and latch order), and so do the latch resets.
fn same_behaviour(a: &Aig, b: &Aig, rng: &mut ChaCha8Rng) {
    assert_eq!(a.inputs().len(), b.inputs().len());
    assert_eq!(a.latches().len(), b.latches().len());
    assert_eq!(a.outputs().len(), b.outputs().len());
    for (x, y) in a.latches().iter().zip(b.latches()) {
        assert_eq!(x.reset, y.reset);
        assert_eq!(x.name, y.name);
    }
    for (x, y) in a.inputs().iter().zip(b.inputs()) {
        assert_eq!(x.name, y.name);
    }
    for _ in 0..64 {
        let ins: Vec<bool> = (0..a.inputs().len()).map(|_| rng.gen_bool(0.5)).collect();
        let ls: Vec<bool> = (0..a.latches().len()).map(|_| rng.gen_bool(0.5)).collect();
        let (va, vb) = (simulate(a, &ins, &ls), simulate(b, &ins, &ls));
        for (x, y) in a.latches().iter().zip(b.latches()) {
            assert_eq!(lit_value(&va, x.next), lit_value(&vb, y.next));
        }
        let sigs = |g: &Aig| -> Vec<u32> {
            g.outputs()
                .iter()
                .chain(g.bad())
                .chain(g.constraints())
                .map(|s| s.lit)
                .collect()
        };
        for (x, y) in sigs(a).iter().zip(&sigs(b)) {
            assert_eq!(lit_value(&va, *x), lit_value(&vb, *y));
        }
    }
}

#[test]
fn binary_writer_renumbers_and_keeps_behaviour() {
    let mut rng = ChaCha8Rng::seed_from_u64(0xB1A);
    // Not in binary normal form: the latch is numbered before the inputs, gates out of order.
    let text = "aag 5 2 1 1 2\n8\n4\n2 10 1\n10\n10 6 9\n6 8 4\ni0 a\ni1 b\nl0 q\no0 err\nc\nhi\n";
    let aig = parse_aiger("odd.aag", text.as_bytes()).unwrap();
    let bin = parse_aiger("odd.aig", &aig.write_aig()).unwrap();
    assert!(bin.is_binary());
    same_behaviour(&aig, &bin, &mut rng);
    assert_eq!(bin.comments(), Some("hi\n"));
    for f in DATA_FILES {
        let aig = parse_data(f);
        let bin = parse_aiger(f, &aig.write_aig()).unwrap();
        same_behaviour(&aig, &bin, &mut rng);
    }
    for _ in 0..200 {
        let text = random_aag(&mut rng);
        let aig = parse_aiger("random.aag", text.as_bytes()).unwrap();
        let bin = parse_aiger("random.aig", &aig.write_aig()).unwrap();
        same_behaviour(&aig, &bin, &mut rng);
    }
}
