//! Lookahead extraction (`synth::lookahead`, `Extraction::Lookahead`) against the
//! explicit-state oracle, on seeded random models whose controls act through latches
//! (`q := k`, the shape of the generated UAV axis models).
//!
//! The oracle groups the winning (state, admissible input) pairs by their *prediction*: the
//! next values of the state variables that are not latches, with the current values of the
//! latches. For every model the oracle solves:
//!
//! * the extraction fails with `NoCommonMove` exactly when some group has no move that all of
//!   its members allow (so the check can fail: the test asserts it does on some models);
//! * otherwise, in every winning pair, the controller picks the preferred-value choice
//!   (`docs/semantics.md`) among the moves its whole group allows, so it is inside `K` and a
//!   function of the prediction; the oracle's closed-loop check and `verify` accept it;
//! * the table functions read only predicted next-state bits, latches and earlier controls;
//! * a model whose non-latch state reads a control directly is refused (`ReadsControl`), and
//!   one with a control no latch copies is refused (`NotLatched`).
//!
//! Every check runs once per BDD engine.

mod gen;
mod oracle;

use gen::latched::{case, Case, Shape};
use oracle::{Layout, Oracle, OracleSolution};
use std::collections::BTreeMap;
use synth::{
    encode, lookahead, parse_model, synthesize, triangulate_with, verify, Biodivine, Budget,
    Engine, Error, Extraction, Game, LookaheadError, Model, Oxidd, Sifting, SynthOptions, Var,
};

/// What a model showed.
#[derive(Default, Debug)]
struct Tally {
    /// Lookahead controllers checked.
    extracted: usize,
    /// Models refused with `NoCommonMove`, as the oracle predicts.
    no_common: usize,
    /// Models refused for their shape.
    refused: usize,
    /// Winning pairs whose group holds more than one pair (the ∀ matters there).
    shared: usize,
}

/// A prediction: the next values of the non-latch state variables and the current values
/// of the latches, in declaration order.
type Key = Vec<i64>;

/// For every prediction, how many winning pairs make it and which controls all of them allow.
type Groups = BTreeMap<Key, (usize, Vec<bool>)>;

/// The oracle's groups: for every winning pair `(s, u)` (index `s * nu + u`), its
/// prediction key; and for every key the controls all of its pairs allow.
fn groups(o: &Oracle, want: &OracleSolution, latches: &[usize]) -> (Vec<Option<Key>>, Groups) {
    let mut key_of = vec![None; o.ns() * o.nu()];
    let mut common = Groups::new();
    for s in 0..o.ns() {
        for u in 0..o.nu() {
            let allowed: Vec<bool> = (0..o.nc()).map(|c| want.k[o.idx(s, u, c)]).collect();
            let Some(c) = allowed.iter().position(|a| *a) else {
                continue;
            };
            let n = o.next[o.idx(s, u, c)].expect("an allowed move has a successor");
            let key: Vec<i64> = (0..o.svars.len())
                .map(|i| {
                    if latches.contains(&i) {
                        o.states[s][i]
                    } else {
                        o.states[n][i]
                    }
                })
                .collect();
            let entry = common
                .entry(key.clone())
                .or_insert_with(|| (0, vec![true; o.nc()]));
            entry.0 += 1;
            for (e, a) in entry.1.iter_mut().zip(&allowed) {
                *e &= *a;
            }
            key_of[s * o.nu() + u] = Some(key);
        }
    }
    (key_of, common)
}

fn check<E: Engine>(c: &Case, m: &Model, t: &mut Tally) -> Result<(), String> {
    let o = Oracle::new(m);
    let want = o.solve();
    if !want.realizable {
        return Ok(());
    }
    let game: Game<E> = encode::<E>(m, Budget::unlimited()).map_err(|e| format!("encode: {e}"))?;
    let opts = SynthOptions {
        decompose: false,
        ..SynthOptions::default()
    };
    let sol = synthesize(&game, &opts).map_err(|e| format!("synthesize: {e}"))?;
    let latch_idx: Vec<usize> = o
        .svars
        .iter()
        .enumerate()
        .filter(|(_, v)| c.latches.contains(&m.var(**v).name))
        .map(|(i, _)| i)
        .collect();
    let (key_of, common) = groups(&o, &want, &latch_idx);
    let stuck = common.iter().find(|(_, (_, a))| !a.iter().any(|x| *x));
    let got = lookahead(&game, &sol);
    let la = match (c.shape, got) {
        (Shape::ReadsControl, Err(LookaheadError::ReadsControl { control, .. })) => {
            if !control.starts_with("k0") {
                return Err(format!("ReadsControl names `{control}`, not k0"));
            }
            t.refused += 1;
            return Ok(());
        }
        (Shape::NotLatched, Err(LookaheadError::NotLatched { control })) => {
            if !control.starts_with('z') {
                return Err(format!("NotLatched names `{control}`, not z"));
            }
            t.refused += 1;
            return Ok(());
        }
        (Shape::Latched, Err(LookaheadError::NoCommonMove { prediction })) => {
            if stuck.is_none() {
                return Err(format!(
                    "NoCommonMove at {prediction}, but the oracle finds a common move for \
                     every prediction"
                ));
            }
            t.no_common += 1;
            return Ok(());
        }
        (Shape::Latched, Ok(la)) => la,
        (shape, Err(e)) => return Err(format!("{shape:?} model: unexpected error {e}")),
        (shape, Ok(_)) => return Err(format!("{shape:?} model: lookahead did not refuse it")),
    };
    if let Some((key, _)) = stuck {
        return Err(format!(
            "the oracle finds no common move for prediction {key:?}, lookahead extracted one"
        ));
    }
    // The table reads predicted next-state bits, latches and controls only.
    let mut may: Vec<Var> = la.predicted.iter().map(|p| p.1).collect();
    may.extend(la.latched.iter().map(|l| l.0));
    may.extend(game.controls.iter().map(|c| c.var));
    for (v, f) in &la.table {
        if let Some(x) = game.engine.support(f).iter().find(|x| !may.contains(x)) {
            return Err(format!(
                "table function of {} reads {}",
                game.bit_name(*v),
                game.bit_name(*x)
            ));
        }
    }
    // The controller is the preferred choice among each group's common moves.
    let lay = Layout::new(m, &game)?;
    let prefer: Vec<bool> = game.controls.iter().map(|c| c.prefer).collect();
    let bits_of: Vec<Vec<bool>> = (0..o.nc())
        .map(|x| oracle::control_bits(&game, &lay, &o, x))
        .collect();
    let ch = oracle::choices(&game, &lay, &o, &la.controller);
    for s in 0..o.ns() {
        for u in 0..o.nu() {
            let Some(key) = &key_of[s * o.nu() + u] else {
                continue;
            };
            let (size, allowed) = &common[key];
            t.shared += usize::from(*size > 1);
            let allowed: Vec<Vec<bool>> = (0..o.nc())
                .filter(|x| allowed[*x])
                .map(|x| bits_of[x].clone())
                .collect();
            let g = oracle::greedy(&allowed, &prefer);
            let (_, bits) = &ch[s * o.nu() + u];
            if *bits != g {
                return Err(format!(
                    "in {} / {} (prediction {key:?}) the controller picks {bits:?}, the \
                     preferred common move is {g:?}",
                    o.show_state(s),
                    o.show_input(u)
                ));
            }
        }
    }
    let f = o.closed_loop(&|s, u| ch[s * o.nu() + u].0);
    if !f.is_empty() {
        return Err(format!("oracle rejects the closed loop: {f:?}"));
    }
    let rep = verify(&game, &la.controller).map_err(|e| format!("verify: {e}"))?;
    if !rep.ok() {
        return Err(format!("verify rejects it: {:?}", rep.checks));
    }
    t.extracted += 1;
    Ok(())
}

fn run<E: Engine>() {
    let mut t = Tally::default();
    let mut failures = vec![];
    for seed in 0..600u64 {
        let c = case(seed);
        let m = match parse_model(&format!("lookahead{seed}.ctrln"), &c.text) {
            Ok(m) => m,
            Err(e) => panic!(
                "seed {seed}: the generator wrote a bad model: {e}\n{}",
                c.text
            ),
        };
        if let Err(e) = check::<E>(&c, &m, &mut t) {
            failures.push((seed, e, c.text));
        }
    }
    println!("lookahead: {t:?}, {} failures", failures.len());
    for (seed, e, text) in failures.iter().take(3) {
        eprintln!("---- seed {seed} ----\n{e}\n{text}");
    }
    assert!(
        failures.is_empty(),
        "{} models fail; seeds {:?}",
        failures.len(),
        failures.iter().map(|f| f.0).collect::<Vec<_>>()
    );
    assert!(
        t.extracted >= 100,
        "only {} controllers extracted",
        t.extracted
    );
    assert!(
        t.no_common >= 5,
        "NoCommonMove fired on {} models only",
        t.no_common
    );
    assert!(
        t.refused >= 10,
        "only {} models refused for their shape",
        t.refused
    );
    assert!(
        t.shared >= 1000,
        "only {} pairs share a prediction",
        t.shared
    );
}

#[test]
fn lookahead_controllers_follow_the_oracle_biodivine() {
    run::<Biodivine>();
}

#[test]
fn lookahead_controllers_follow_the_oracle_oxidd() {
    run::<Oxidd>();
}

/// Under constant reordering (a sift as soon as the store holds 16 nodes).
#[test]
fn lookahead_controllers_follow_the_oracle_sifting() {
    run::<Sifting<16>>();
}

/// `Extraction::Lookahead` through `triangulate_with`: the same controller, and the
/// shape errors as `synth::Error::Lookahead` (exit status 1).
#[test]
fn triangulate_with_lookahead_wraps_the_errors() {
    let (mut ok, mut refused) = (0, 0);
    for seed in 0..300u64 {
        let c = case(seed);
        let m = parse_model("t.ctrln", &c.text).expect("generated model parses");
        let game: Game<Biodivine> = encode(&m, Budget::unlimited()).expect("encodes");
        let sol = synthesize(&game, &SynthOptions::default()).expect("solves");
        if !sol.realizable {
            continue;
        }
        match (
            lookahead(&game, &sol),
            triangulate_with(&game, &sol, Extraction::Lookahead),
        ) {
            (Ok(la), Ok(ctl)) => {
                for ((v1, f1), (v2, f2)) in la.controller.funcs.iter().zip(&ctl.funcs) {
                    assert_eq!(v1, v2);
                    assert!(f1 == f2, "seed {seed}: different functions");
                }
                let rep = verify(&game, &ctl).expect("verify runs");
                assert!(
                    rep.ok(),
                    "seed {seed}: decomposed lookahead controller: {rep:?}"
                );
                ok += 1;
            }
            (Err(a), Err(Error::Lookahead(b))) => {
                assert_eq!(a.to_string(), b.to_string());
                assert_eq!(Error::Lookahead(b).exit_code(), 1);
                refused += 1;
            }
            (a, b) => panic!(
                "seed {seed}: lookahead {:?} but triangulate_with {:?}",
                a.map(|_| ()),
                b.map(|_| ())
            ),
        }
    }
    assert!(
        ok >= 40 && refused >= 20,
        "{ok} extracted, {refused} refused"
    );
}
