//! `hdlgen --target aiger` on an AIGER game writes SYNTCOMP's solution format: every line of
//! the specification kept verbatim, each controllable input redefined as an AND gate of the
//! controller, the controller's gates added. Checked with SYNTCOMP's syntactic rule (as its
//! checker applies it), by simulation against the folded form (the same controller
//! substituted into the specification) on seeded random input sequences, with and without
//! `--minimize` (ABC on the controller alone), and by mutation: a dropped specification line
//! breaks the syntactic rule, a corrupted controller line changes the simulated runs.

use hdl_gen::{generate_opts, load, AigerForm, GenOptions, Limits, Style, Target};
use std::collections::HashSet;
use std::path::Path;
use synth::{parse_aiger, Aig, LatchReset};

#[path = "common/aig_sim.rs"]
mod aig_sim;
use aig_sim::have_abc;

const GAMES: [&str; 3] = [
    "../synth/tests/data/aiger/cancel_real.aag",
    "../synth/tests/data/aiger/reset19.aag",
    "../synth/tests/data/aiger/cancel_real.aig",
];

/// A 2-bit counter the environment increments; the controller must reset it before 3.
const COUNTER: &str = "aag 13 2 2 1 9\n2\n4\n6 16\n8 24\n26\n10 6 2\n12 7 3\n14 11 13\n\
16 5 14\n18 8 10\n20 9 11\n22 19 21\n24 5 22\n26 6 8\ni0 increase\n\
i1 controllable_reset\nl0 s0\nl1 s1\no0 err\n";

/// Two controllable bits, one of which must copy the input each tick.
const COPY: &str = "aag 11 3 1 1 7\n2\n4\n6\n8 22\n8\n10 4 2\n12 5 3\n14 11 13\n\
16 6 2\n18 7 3\n20 17 19\n22 14 20\ni0 u\ni1 controllable_a\ni2 controllable_b\n\
l0 q\no0 err\n";

/// `err = e`, `e' = c ≠ (u0 ⊕ u1)`, the xor built as `¬(¬u0 ∧ ¬u1) ∧ ¬(u0 ∧ u1)`: the
/// controller copies the xor, a function the specification already computes.
const XOR: &str = "aag 10 3 1 1 6\n2\n4\n6\n8 21\n8\n10 3 5\n12 4 2\n14 13 11\n\
16 15 6\n18 14 7\n20 19 17\ni0 u0\ni1 u1\ni2 controllable_c\nl0 e\no0 err\n";

/// The games: the shared test games and the three above (written to a scratch folder).
fn games() -> Vec<String> {
    let dir = std::env::temp_dir().join(format!("hdlgen-syntcomp-form-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch folder");
    let mut out: Vec<String> = GAMES.iter().map(|g| g.to_string()).collect();
    for (name, text) in [
        ("counter.aag", COUNTER),
        ("copy.aag", COPY),
        ("xor.aag", XOR),
    ] {
        // Both tests call this at once: write under a name of its own, then rename, so
        // neither reads the other's half-written file.
        let p = dir.join(name);
        let part = dir.join(format!("{name}.{:?}", std::thread::current().id()));
        std::fs::write(&part, text).expect("writes a game");
        std::fs::rename(&part, &p).expect("renames the game");
        out.push(p.display().to_string());
    }
    out
}

/// SYNTCOMP's syntactic rule: the solution's inputs are the specification's uncontrollable
/// inputs, and every latch, output and AND line of the specification that mentions no
/// controllable input literal is a line of the solution.
fn syntactic_rule(spec: &Aig, solution_text: &str) -> Result<(), String> {
    let sol = parse_aiger("solution.aag", solution_text.as_bytes()).map_err(|e| e.to_string())?;
    let control: HashSet<u32> = spec
        .inputs()
        .iter()
        .enumerate()
        .filter(|(i, _)| spec.is_controllable(*i))
        .map(|(_, x)| x.lit)
        .collect();
    let plain: HashSet<u32> = spec
        .inputs()
        .iter()
        .map(|x| x.lit)
        .filter(|l| !control.contains(l))
        .collect();
    let got: HashSet<u32> = sol.inputs().iter().map(|x| x.lit).collect();
    if got != plain {
        return Err(format!("inputs {got:?}, expected {plain:?}"));
    }
    let lines: HashSet<&str> = solution_text.lines().map(str::trim).collect();
    let mut wanted: Vec<Vec<u32>> = vec![];
    for l in spec.latches() {
        wanted.push(match l.reset {
            LatchReset::Zero => vec![l.lit, l.next],
            LatchReset::One => vec![l.lit, l.next, 1],
            LatchReset::Uninitialized => vec![l.lit, l.next, l.lit],
        });
    }
    wanted.extend(spec.outputs().iter().map(|o| vec![o.lit]));
    wanted.extend(spec.ands().iter().map(|g| vec![g.lhs, g.rhs0, g.rhs1]));
    for w in wanted {
        let text = w.iter().map(u32::to_string).collect::<Vec<_>>().join(" ");
        if w.iter().all(|l| !control.contains(l)) && !lines.contains(text.as_str()) {
            return Err(format!("specification line `{text}` missing"));
        }
    }
    Ok(())
}

fn same_runs(a: &Aig, b: &Aig, seed: u64) -> bool {
    aig_sim::same_runs(a, b, seed, 60, true)
}

fn aiger(path: &str, form: AigerForm, minimize: bool) -> String {
    let d = load(Path::new(path), &Limits::default()).expect("loads");
    let opts = GenOptions {
        aiger_form: form,
        minimize: minimize.then_some(1_000_000),
        ..GenOptions::default()
    };
    let out = generate_opts(&d, Target::Aiger, Style::Comb, false, &opts).expect("generates");
    out.files[0].text.clone()
}

fn check_game(path: &str, minimize: bool) {
    let spec_bytes = std::fs::read(path).expect("reads the game");
    let spec = parse_aiger(path, &spec_bytes).expect("parses the game");
    let text = aiger(path, AigerForm::Syntcomp, minimize);
    if !spec.constraints().is_empty() || !spec.bad().is_empty() {
        // Constraints or a bad-state property: the folded form (constraints folded into the
        // error output), whatever the option.
        assert_eq!(text, aiger(path, AigerForm::Folded, false), "{path}");
        return;
    }
    syntactic_rule(&spec, &text).unwrap_or_else(|e| panic!("{path}: {e}"));
    let sol = parse_aiger("solution.aag", text.as_bytes()).expect("the solution parses");
    let folded_text = aiger(path, AigerForm::Folded, false);
    let folded = parse_aiger("folded.aag", folded_text.as_bytes()).expect("folded parses");
    assert!(
        same_runs(&sol, &folded, 5),
        "{path}: SYNTCOMP form and folded form differ"
    );
    // The header's A counts exactly the gate lines.
    assert_eq!(
        text.lines()
            .next()
            .and_then(|h| h.split(' ').nth(5))
            .and_then(|a| a.parse::<usize>().ok()),
        Some(sol.ands().len())
    );
    // Mutants: a specification line dropped (replaced by a copy of its neighbour's
    // definition with another literal) breaks the rule; a controller line inverted
    // changes the runs.
    let lines: Vec<&str> = text.lines().collect();
    let ni = spec
        .inputs()
        .iter()
        .enumerate()
        .filter(|(i, _)| !spec.is_controllable(*i))
        .count();
    let first_and = 1 + ni + spec.latches().len() + 1;
    let control: Vec<u32> = (0..spec.inputs().len())
        .filter(|i| spec.is_controllable(*i))
        .map(|i| spec.inputs()[i].lit)
        .collect();
    let plain = spec
        .ands()
        .iter()
        .enumerate()
        .find(|(_, g)| [g.lhs, g.rhs0, g.rhs1].iter().all(|l| !control.contains(l)));
    if let Some((k, g)) = plain {
        let mut m: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        m[first_and + k] = format!("{} {} {}", g.lhs, g.rhs1 ^ 1, g.rhs0);
        assert!(
            syntactic_rule(&spec, &(m.join("\n") + "\n")).is_err(),
            "{path}: the rule misses a changed specification gate"
        );
    }
    let mut caught = false;
    for k in 0..spec.inputs().len() {
        if !spec.is_controllable(k) {
            continue;
        }
        let c = spec.inputs()[k].lit;
        let idx = first_and + spec.ands().len();
        let mut m: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        let Some(pos) = (idx..m.len()).find(|&j| m[j].starts_with(&format!("{c} "))) else {
            continue;
        };
        let f: Vec<u32> = m[pos].split(' ').map(|x| x.parse().unwrap()).collect();
        m[pos] = format!("{} {} {}", f[0], f[1] ^ 1, f[2] ^ 1);
        let bad = parse_aiger("mutant.aag", (m.join("\n") + "\n").as_bytes()).unwrap();
        caught |= !same_runs(&bad, &folded, 5);
    }
    assert!(
        caught,
        "{path}: no inverted controller line changed the runs"
    );
}

#[test]
fn syntcomp_form_keeps_the_specification_and_computes_the_folded_runs() {
    for g in games() {
        check_game(&g, false);
    }
}

#[test]
fn syntcomp_form_with_the_controller_minimized_by_abc() {
    if !have_abc() {
        return;
    }
    for g in games() {
        check_game(&g, true);
    }
}

/// A controller gate computing a function of the specification reuses its gate: the xor
/// game's solution is its 6 gates plus the controllable input's line, no controller gate of
/// its own, with and without ABC (the mux lowering builds the xor another way, so
/// structural hashing alone would add 3).
#[test]
fn controller_functions_of_the_specification_cost_no_gates() {
    let path = games()
        .into_iter()
        .find(|g| g.ends_with("xor.aag"))
        .expect("xor game");
    for minimize in [false, true] {
        if minimize && !have_abc() {
            continue;
        }
        let text = aiger(&path, AigerForm::Syntcomp, minimize);
        assert!(
            text.starts_with("aag 10 2 1 1 7\n"),
            "minimize {minimize}:\n{text}"
        );
    }
}

/// A corrupting stand-in for `hdlgen`: runs the real one, then complements the first input
/// of the line that redefines the counter game's controllable input (so the controller
/// resets exactly when it should not).
const CORRUPT: &str = r#"#!/bin/sh
"$DCS_REAL_HDLGEN" "$@" || exit $?
out=""; prev=""
for a in "$@"; do [ "$prev" = "-o" ] && out=$a; prev=$a; done
case "$out" in
  *counter*) awk 'NR == 1 { i = $3; l = $4; o = $5 }
    NR > 1 + i + l + o && $1 == 4 && NF == 3 && !done { $2 = ($2 % 2 == 0) ? $2 + 1 : $2 - 1; done = 1 }
    { print }' "$out" > "$out.x" && mv "$out.x" "$out" ;;
esac
"#;

/// `scripts/abc-check.sh` (`make abc-check`, run by CI over the shared suite) on a suite of
/// the games above: every solution is proved safe and the script exits 0; with a corrupted
/// controller it reports the game UNSAFE and exits 1.
#[test]
fn abc_check_proves_the_solutions_and_catches_a_corrupted_controller() {
    if !have_abc() || !aig_sim::have("yosys") || !aig_sim::have("python3") {
        return;
    }
    let dir = std::env::temp_dir().join(format!("hdlgen-abc-check-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let suite = dir.join("suite");
    std::fs::create_dir_all(&suite).expect("scratch folder");
    let mut index = String::from("file\tlatches\tands\tstatus\tsolved_by\tref_size\n");
    for (name, text) in [("counter", COUNTER), ("copy", COPY), ("xor", XOR)] {
        std::fs::write(suite.join(format!("{name}.aag")), text).expect("writes a game");
        index.push_str(&format!("{name}.aag\t1\t1\trealizable\t-\t\n"));
    }
    std::fs::write(suite.join("INDEX.tsv"), index).expect("writes the index");
    let real = env!("CARGO_BIN_EXE_hdlgen");
    let corrupt = dir.join("corrupt.sh");
    std::fs::write(&corrupt, CORRUPT).expect("writes the wrapper");
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&corrupt, std::fs::Permissions::from_mode(0o755)).expect("chmod");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../scripts/abc-check.sh");
    let run = |hdlgen: &Path, out: &str| {
        let o = std::process::Command::new("bash")
            .arg(script)
            .arg(hdlgen)
            .arg(&suite)
            .arg(dir.join(out))
            .env("DCS_REAL_HDLGEN", real)
            .output()
            .expect("runs abc-check.sh");
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stdout).into_owned(),
        )
    };
    let (code, rows) = run(Path::new(real), "good");
    assert_eq!(code, Some(0), "{rows}");
    for name in ["counter", "copy", "xor"] {
        let row = rows.lines().find(|l| l.starts_with(name)).unwrap_or("");
        assert!(row.ends_with(" safe"), "{name}: {rows}");
    }
    let (code, rows) = run(&corrupt, "bad");
    assert_eq!(code, Some(1), "{rows}");
    let row = rows
        .lines()
        .find(|l| l.starts_with("counter"))
        .unwrap_or("");
    assert!(row.contains("UNSAFE"), "{rows}");
    assert!(
        rows.lines()
            .any(|l| l.starts_with("xor") && l.ends_with(" safe")),
        "{rows}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
