//! Every shipped model (and hdl-gen's reserved-word model) and at least 200 seeded random
//! models (the generator of `synth/tests/gen`, included with `#[path]`): the generated
//! Verilog, VHDL and C must compute the software controller.
//!
//! * Formally: `equiv::read_back` + `equiv::check` (what `dcs equiv` runs) on Verilog and
//!   VHDL, comb and seq, all files in one batch (one yosys process; GHDL on two threads).
//!   A flipped mux in every random comb design must be caught, and the reported
//!   distinguishing input is replayed on the mutant circuit by an explicit AIG simulator.
//! * By simulation over (state, input) vectors, exhaustive when they have at most 20 bits,
//!   otherwise 10^6 seeded random vectors plus corner cases: the C (comb: controller
//!   outputs; seq: controller outputs and next state, plus resets), all compiled with one gcc
//!   call and one driver, three lowerings (straight-line muxes, `--c-lowering walk` node
//!   tables, the latter also with a swapped node, which must be caught, and `--c-lowering
//!   composed` truth and block tables); the comb Verilog with one iverilog testbench for all designs, and
//!   the comb VHDL with one GHDL testbench for all designs (plus one run of their mutants).
//!
//! A missing tool fails the test when `DCS_REQUIRE_TOOLS=1` (set by `make test`).

mod common;
#[path = "../../synth/tests/gen/mod.rs"]
mod gen;

use common::{have, root};
use hdl_gen::{generate, pick_reset, Design, Style, Target};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;
use synth::{encode, synthesize, triangulate, Biodivine, BitRole, Budget, SynthOptions, Var};

fn tmp(name: &str) -> PathBuf {
    common::fresh_dir("equiv-all", name)
}

/// Random models (realizable ones) in every run.
const RANDOM_MODELS: usize = 200;
/// Largest exhaustive stimulus, in bits.
const EXHAUSTIVE_BITS: usize = 20;
/// Random vectors for larger stimuli.
const RANDOM_VECTORS: usize = 1_000_000;

/// The shipped models, the reserved-word model, then random realizable models.
fn designs() -> Vec<Design> {
    let mut out = Vec::new();
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join("models"))
        .expect("models/")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "ctrln"))
        .collect();
    files.sort();
    files.push(root().join("hdl-gen/tests/models/reserved.ctrln"));
    for f in &files {
        out.push(hdl_gen::load(f, &hdl_gen::Limits::default()).expect("model loads"));
    }
    let mut seed = 0u64;
    let mut random = 0;
    while random < RANDOM_MODELS && seed < 5_000 {
        let m = gen::model(seed);
        seed += 1;
        let Ok(game) = encode::<Biodivine>(&m, Budget::unlimited()) else {
            continue;
        };
        let Ok(sol) = synthesize(&game, &SynthOptions::default()) else {
            continue;
        };
        if !sol.realizable {
            continue;
        }
        let controller = triangulate(&game, &sol).expect("triangulates");
        out.push(Design {
            winning: sol.winning.clone(),
            game,
            controller,
            aig: None,
            path: format!("random model {}", m.name),
        });
        random += 1;
    }
    assert_eq!(random, RANDOM_MODELS, "not enough realizable random models");
    out
}

fn styles(d: &Design) -> Vec<Style> {
    let mut s = vec![Style::Comb];
    if pick_reset(&d.game, Some(&d.winning)).is_some() {
        s.push(Style::Seq);
    }
    s
}

/// Write a generated design into `dir`; the path of its main file (`.v`, `.vhd`, `.c`).
fn write(d: &Design, target: Target, style: Style, dir: &Path) -> PathBuf {
    let out = generate(d, target, style, false).expect("generates");
    std::fs::create_dir_all(dir).expect("dir");
    let mut main = None;
    for f in &out.files {
        let p = dir.join(&f.name);
        std::fs::write(&p, &f.text).expect("write");
        if [".v", ".vhd", ".c"].iter().any(|x| f.name.ends_with(x)) {
            main = Some(p);
        }
    }
    main.expect("a design file")
}

/// A port of a generated design, from its port map.
#[derive(Clone, Debug)]
struct Port {
    name: String,
    /// Driven by the design (`"direction": "out"` in the port map).
    output: bool,
    role: BitRole,
    vars: Vec<Var>,
}

fn ports(d: &Design, main: &Path) -> (String, Vec<Port>) {
    let stem = main
        .file_stem()
        .expect("stem")
        .to_string_lossy()
        .into_owned();
    let map = main.with_file_name(format!("{stem}.portmap.json"));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(map).expect("map")).expect("json");
    let mut out = Vec::new();
    for p in v["ports"].as_array().expect("ports") {
        let role = match p["role"].as_str() {
            Some("state") => BitRole::State,
            Some("input") => BitRole::Input,
            _ => BitRole::Control,
        };
        let var = p["variable"].as_str().expect("variable");
        let s = d
            .game
            .signals
            .iter()
            .find(|s| s.name == var && s.role == role)
            .expect("signal");
        out.push(Port {
            name: p["port"].as_str().expect("port").to_string(),
            output: p["direction"].as_str() == Some("out"),
            role,
            vars: s.bits.clone(),
        });
    }
    (stem, out)
}

fn code(a: &[bool], vars: &[Var]) -> u64 {
    vars.iter()
        .enumerate()
        .filter(|(_, v)| a[v.index()])
        .map(|(i, _)| 1u64 << i)
        .sum()
}

fn set(a: &mut [bool], vars: &[Var], c: u64) {
    for (i, v) in vars.iter().enumerate() {
        a[v.index()] = (c >> i) & 1 == 1;
    }
}

/// Stimulus assignments over the state and input bits: every one when there are at most
/// [`EXHAUSTIVE_BITS`], else corners (all 0, all 1, walking 1 and 0) and seeded random ones.
fn stimuli(d: &Design, stim: &[Var], seed: u64) -> (Vec<Vec<bool>>, bool) {
    let n = d.game.bits.len();
    let mut out = Vec::new();
    if stim.len() <= EXHAUSTIVE_BITS {
        for k in 0u64..(1u64 << stim.len()) {
            let mut a = vec![false; n];
            set(&mut a, stim, k);
            out.push(a);
        }
        return (out, true);
    }
    out.push(vec![false; n]);
    let mut ones = vec![false; n];
    stim.iter().for_each(|v| ones[v.index()] = true);
    out.push(ones.clone());
    for v in stim {
        let mut a = vec![false; n];
        a[v.index()] = true;
        out.push(a);
        let mut a = ones.clone();
        a[v.index()] = false;
        out.push(a);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..RANDOM_VECTORS {
        let mut a = vec![false; n];
        for v in stim {
            a[v.index()] = rng.gen();
        }
        out.push(a);
    }
    (out, false)
}

/// Vector file (one line per vector: a reset flag, then the stimulus codes, hex) and the
/// expected output lines (controller codes; for seq also the next state codes).
fn vectors(d: &Design, ps: &[Port], style: Style, seed: u64) -> (String, Vec<String>, usize) {
    let e = &d.game.engine;
    let stim_ports: Vec<&Port> = ps.iter().filter(|p| p.role != BitRole::Control).collect();
    let stim: Vec<Var> = stim_ports.iter().flat_map(|p| p.vars.clone()).collect();
    let ctl: Vec<&Port> = ps.iter().filter(|p| p.role == BitRole::Control).collect();
    let state: Vec<&Port> = ps.iter().filter(|p| p.role == BitRole::State).collect();
    let (mut rows, _) = stimuli(d, &stim, seed);
    let mut flags = vec![false; rows.len()];
    if style == Style::Seq {
        // A few vectors that reset first: the state comes from the reset, not the vector.
        let reset = pick_reset(&d.game, Some(&d.winning)).expect("reset");
        let extra = rows.len().min(8);
        for k in 0..extra {
            let mut a = rows[k].clone();
            for (v, b) in &reset {
                a[v.index()] = *b;
            }
            rows.push(a);
            flags.push(true);
        }
    }
    let mut input = String::new();
    let mut expect = Vec::with_capacity(rows.len());
    for (a, flag) in rows.iter_mut().zip(&flags) {
        let _ = write!(input, "{:x}", u8::from(*flag));
        for p in &stim_ports {
            let _ = write!(input, " {:x}", code(a, &p.vars));
        }
        input.push('\n');
        d.controller.apply(e, a);
        let mut line: Vec<String> = ctl
            .iter()
            .map(|p| format!("{:x}", code(a, &p.vars)))
            .collect();
        if style == Style::Seq {
            let next = d.game.step_bits(a);
            let mut b = a.clone();
            for (l, x) in d.game.latches.iter().zip(next) {
                b[l.cur.index()] = x;
            }
            line.extend(state.iter().map(|p| format!("{:x}", code(&b, &p.vars))));
        }
        expect.push(line.join(" "));
    }
    let n = expect.len();
    (input, expect, n)
}

/// Compare simulator output with the expected lines (numerically, so that leading zeros of
/// Verilog's `%h` do not matter).
fn compare(what: &str, got: &str, expect: &[String], input: &str) -> Result<(), String> {
    let parse = |l: &str| -> Option<Vec<u64>> {
        l.split_whitespace()
            .map(|w| u64::from_str_radix(w, 16).ok())
            .collect()
    };
    let got: Vec<&str> = got.lines().collect();
    if got.len() != expect.len() {
        return Err(format!(
            "{what}: {} output lines, expected {}",
            got.len(),
            expect.len()
        ));
    }
    for (k, (g, x)) in got.iter().zip(expect).enumerate() {
        if parse(g) != parse(x) {
            let stim = input.lines().nth(k).unwrap_or("?");
            return Err(format!(
                "{what}: vector {k} (flag and stimulus `{stim}`): got `{g}`, expected `{x}`"
            ));
        }
    }
    Ok(())
}

/// Explicit evaluation of an AIG (no BDDs): the oracle for distinguishing inputs.
fn eval_aig(aig: &synth::Aig, inputs: &[bool]) -> Vec<bool> {
    let mut val: std::collections::HashMap<u32, bool> = std::collections::HashMap::new();
    val.insert(0, false);
    for (i, x) in aig.inputs().iter().enumerate() {
        val.insert(x.lit / 2, inputs[i]);
    }
    let lit = |val: &std::collections::HashMap<u32, bool>, l: u32| -> Option<bool> {
        val.get(&(l / 2)).map(|b| *b ^ (l % 2 == 1))
    };
    // Gates in any order: repeat until every gate is known (yosys writes them in order).
    let mut pending: Vec<&synth::AigAnd> = aig.ands().iter().collect();
    while !pending.is_empty() {
        let before = pending.len();
        pending.retain(|g| match (lit(&val, g.rhs0), lit(&val, g.rhs1)) {
            (Some(a), Some(b)) => {
                val.insert(g.lhs / 2, a && b);
                false
            }
            _ => true,
        });
        assert!(pending.len() < before, "cyclic AIG");
    }
    aig.outputs()
        .iter()
        .map(|o| lit(&val, o.lit).unwrap_or(false))
        .collect()
}

/// Rewrite the first line that `flip` changes (the first mux whose operands differ).
fn flip_first(text: &str, flip: impl Fn(&str) -> Option<String>) -> Option<String> {
    let mut done = false;
    let mut out = String::new();
    for l in text.lines() {
        match flip(l).filter(|_| !done) {
            Some(line) => {
                out.push_str(&line);
                done = true;
            }
            None => out.push_str(l),
        }
        out.push('\n');
    }
    done.then_some(out)
}

/// Flip the operands of the first Verilog mux (`assign n = c ? a : b;`) whose operands
/// differ.
fn flip_mux(text: &str) -> Option<String> {
    flip_first(text, |l| {
        if !l.trim_start().starts_with("assign dcs_n") {
            return None;
        }
        let (q, c) = (l.find(" ? ")?, l.rfind(" : ")?);
        let a = &l[q + 3..c];
        let b = l[c + 3..].trim_end_matches(';');
        (a != b).then(|| format!("{} ? {b} : {a};", &l[..q]))
    })
}

#[test]
fn verilog_and_vhdl_are_formally_equivalent_and_mutants_are_caught() {
    if !have("yosys") || !have("ghdl") {
        return;
    }
    let t = Instant::now();
    let ds = designs();
    let t_synth = t.elapsed().as_secs_f64();
    let dir = tmp("formal");
    // (design index, style, path, mutant?)
    let mut jobs: Vec<(usize, Style, PathBuf, bool)> = Vec::new();
    for (k, d) in ds.iter().enumerate() {
        for style in styles(d) {
            for target in [Target::Verilog, Target::Vhdl] {
                // `ghdl --out=verilog` keeps VHDL names that are Verilog keywords (`module`),
                // which yosys then cannot parse: a documented limit of the VHDL route.
                if target == Target::Vhdl && d.game.name == "reserved" {
                    continue;
                }
                let sub = dir.join(format!("{k}-{}-{}", style.as_str(), target.as_str()));
                let main = write(d, target, style, &sub);
                if target == Target::Verilog && style == Style::Comb && d.path.starts_with("random")
                {
                    let text = std::fs::read_to_string(&main).expect("read");
                    if let Some(m) = flip_mux(&text) {
                        let mdir = sub.join("mutant");
                        std::fs::create_dir_all(&mdir).expect("dir");
                        let mp = mdir.join(main.file_name().expect("name"));
                        std::fs::write(&mp, m).expect("write");
                        jobs.push((k, style, mp, true));
                    }
                }
                jobs.push((k, style, main, false));
            }
        }
    }
    let t_gen = t.elapsed().as_secs_f64() - t_synth;
    let paths: Vec<PathBuf> = jobs.iter().map(|j| j.2.clone()).collect();
    let backs = equiv::read_back(&paths);
    let t_tools = t.elapsed().as_secs_f64() - t_synth - t_gen;
    let mut failures = Vec::new();
    let (mut proved, mut caught, mut unobservable) = (0, 0, 0);
    for ((k, style, path, mutant), back) in jobs.iter().zip(backs) {
        let d = &ds[*k];
        let back = back.unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let r = equiv::check(d, &back).expect("check runs");
        assert_eq!(r.style, *style, "{}", path.display());
        match (mutant, &r.mismatch) {
            (false, None) => proved += 1,
            (false, Some(m)) => failures.push(format!("{}: {}", path.display(), m.reason)),
            (true, None) => {
                // A flipped mux that only a controller bit's impossible value reaches is
                // unobservable: the mutant must then agree with the controller everywhere.
                let e = &d.game.engine;
                let (_, ps) = ports(
                    d,
                    &path
                        .parent()
                        .expect("dir")
                        .join("..")
                        .join(path.file_name().expect("name")),
                );
                let stim: Vec<Var> = ps
                    .iter()
                    .filter(|p| p.role != BitRole::Control)
                    .flat_map(|p| p.vars.clone())
                    .collect();
                let (rows, exhaustive) = stimuli(d, &stim, 1);
                assert!(exhaustive, "random models are small");
                let mut same = true;
                for mut a in rows {
                    let ins: Vec<bool> = back
                        .inputs
                        .iter()
                        .map(|pb| {
                            let p = ps.iter().find(|p| p.name == pb.port).expect("port");
                            a[p.vars[pb.bit].index()]
                        })
                        .collect();
                    let outs = eval_aig(&back.aig, &ins);
                    d.controller.apply(e, &mut a);
                    for (o, pb) in back.outputs.iter().enumerate() {
                        let p = ps.iter().find(|p| p.name == pb.port).expect("port");
                        same &= a[p.vars[pb.bit].index()] == outs[o];
                    }
                }
                if same {
                    unobservable += 1;
                } else {
                    failures.push(format!("{}: mutant not caught", path.display()));
                }
            }
            (true, Some(m)) => {
                // Replay the distinguishing input on the mutant circuit, explicitly.
                let e = &d.game.engine;
                let mut a = vec![false; d.game.bits.len()];
                let (_, ps) = ports(
                    d,
                    &path
                        .parent()
                        .expect("dir")
                        .join("..")
                        .join(path.file_name().expect("name")),
                );
                for pv in &m.input {
                    let p = ps.iter().find(|p| p.name == pv.port).expect("port");
                    let c = u64::from_str_radix(&pv.bits, 2).expect("bits");
                    set(&mut a, &p.vars, c);
                }
                let ins: Vec<bool> = back
                    .inputs
                    .iter()
                    .map(|pb| {
                        let p = ps.iter().find(|p| p.name == pb.port).expect("port");
                        a[p.vars[pb.bit].index()]
                    })
                    .collect();
                let outs = eval_aig(&back.aig, &ins);
                d.controller.apply(e, &mut a);
                let mut differs = false;
                for (o, pb) in back.outputs.iter().enumerate() {
                    let p = ps.iter().find(|p| p.name == pb.port).expect("port");
                    let want = a[p.vars[pb.bit].index()];
                    let listed = m.diffs.iter().any(|x| x.port == pb.port && x.bit == pb.bit);
                    assert_eq!(
                        want != outs[o],
                        listed,
                        "{}: diff list wrong for {}[{}]",
                        path.display(),
                        pb.port,
                        pb.bit
                    );
                    differs |= want != outs[o];
                }
                assert!(
                    differs,
                    "{}: input does not distinguish: {m:?}",
                    path.display()
                );
                caught += 1;
            }
        }
    }
    let t_check = t.elapsed().as_secs_f64() - t_synth - t_gen - t_tools;
    eprintln!(
        "formal: {} designs of {} models proved equivalent, {caught} mutants caught \
         ({unobservable} more are equivalent: the flipped mux is unreachable); \
         synthesis {t_synth:.1} s, generation {t_gen:.1} s, ghdl+yosys {t_tools:.1} s, \
         BDD comparison {t_check:.1} s",
        proved,
        ds.len()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(caught >= RANDOM_MODELS / 2, "only {caught} mutants");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The C driver for one design: read vectors, print outputs.
fn c_driver(k: usize, stem: &str, ps: &[Port], style: Style) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "#include \"{stem}.h\"");
    let _ = writeln!(s, "static int run{k}(FILE *in, FILE *out) {{");
    let _ = writeln!(s, "    unsigned long long f, v;");
    if style == Style::Seq {
        let _ = writeln!(
            s,
            "    {stem}_state s; {stem}_in i; {stem}_out o;\n    (void)v;"
        );
    } else {
        let _ = writeln!(s, "    {stem}_in i; {stem}_out o;\n    (void)v;");
    }
    let _ = writeln!(s, "    while (fscanf(in, \"%llx\", &f) == 1) {{");
    for p in ps.iter().filter(|p| p.role != BitRole::Control) {
        let field = match (style, p.role) {
            (Style::Seq, BitRole::State) => format!("s.{}", p.name),
            _ => format!("i.{}", p.name),
        };
        let _ = writeln!(
            s,
            "        if (fscanf(in, \"%llx\", &v) != 1) return 1;\n        {field} = v;"
        );
    }
    let mut outs: Vec<String> = ps
        .iter()
        .filter(|p| p.role == BitRole::Control)
        .map(|p| format!("o.{}", p.name))
        .collect();
    if style == Style::Seq {
        let _ = writeln!(s, "        if (f) {stem}_reset(&s);");
        let _ = writeln!(s, "        {stem}_step(&s, &i, &o);");
        outs.extend(
            ps.iter()
                .filter(|p| p.role == BitRole::State)
                .map(|p| format!("s.{}", p.name)),
        );
    } else {
        let _ = writeln!(s, "        {stem}_step(&i, &o);");
    }
    let fmt = vec!["%llx"; outs.len()].join(" ");
    let args: String = outs
        .iter()
        .map(|o| format!(", (unsigned long long){o}"))
        .collect();
    let _ = writeln!(s, "        fprintf(out, \"{fmt}\\n\"{args});");
    let _ = writeln!(s, "    }}\n    return 0;\n}}");
    s
}

/// Swap the children of the first mux node of a walk design's table (`{0, 0, 0}, {1, 1, 0},
/// {lo, hi, v}`); `None` when the table has no mux node.
fn swap_first_walk_node(text: &str) -> Option<String> {
    let t = text.find("_nodes[")?;
    let mut at = t;
    // The first `{` opens the initializer.
    for _ in 0..4 {
        at += text[at..].find('{')? + 1;
    }
    let end = at + text[at..].find('}')?;
    let f: Vec<&str> = text[at..end].split(", ").collect();
    let [lo, hi, v, pad] = f.as_slice() else {
        return None;
    };
    Some(format!(
        "{}{hi}, {lo}, {v}, {pad}{}",
        &text[..at],
        &text[end..]
    ))
}

/// One C build of every design: the straight-line muxes, the node-table walk, or the walk
/// with its first mux node swapped (`mutant`; designs without a mux node are left out).
/// Returns the driver and, per unit, its design index, style, main file, ports and driver
/// number.
#[allow(clippy::type_complexity)]
fn c_build(
    ds: &[Design],
    dir: &Path,
    lowering: hdl_gen::CLowering,
    mutant: bool,
) -> (PathBuf, Vec<(usize, Style, PathBuf, Vec<Port>)>) {
    let mut units = Vec::new();
    let mut driver = String::from("#include <stdio.h>\n#include <stdlib.h>\n");
    let mut table = Vec::new();
    std::fs::create_dir_all(dir).expect("dir");
    for (k, d) in ds.iter().enumerate() {
        for style in styles(d) {
            let opts = hdl_gen::GenOptions {
                c_lowering: lowering,
                ..hdl_gen::GenOptions::default()
            };
            let out = hdl_gen::generate_opts(d, Target::C, style, false, &opts).expect("generates");
            let mut main = None;
            let mut skip = false;
            for f in &out.files {
                let p = dir.join(&f.name);
                let mut text = f.text.clone();
                if f.name.ends_with(".c") {
                    main = Some(p.clone());
                    if mutant {
                        match swap_first_walk_node(&text) {
                            Some(m) => text = m,
                            None => skip = true,
                        }
                    }
                }
                std::fs::write(&p, &text).expect("write");
            }
            let main = main.expect("a C file");
            if skip {
                continue;
            }
            let n = units.len();
            let (stem, ps) = ports(d, &main);
            driver.push_str(&c_driver(n, &stem, &ps, style));
            table.push(format!("run{n}"));
            units.push((k, style, main, ps));
        }
    }
    let _ = writeln!(
        driver,
        "static int (*const runs[])(FILE *, FILE *) = {{ {} }};",
        table.join(", ")
    );
    driver.push_str(
        "int main(int argc, char **argv) {\n    int k;\n    if (argc != 2) return 2;\n    \
         k = atoi(argv[1]);\n    if (k < 0 || k >= (int)(sizeof runs / sizeof runs[0])) return 2;\n    \
         return runs[k](stdin, stdout);\n}\n",
    );
    std::fs::write(dir.join("driver.c"), driver).expect("driver");
    // One object per file, two compilers at a time. The straight-line mux C of the big
    // flight controllers (over 1 MB) is compiled at -O1: it takes ~5x longer to compile but
    // runs its 10^6 vectors ~4x faster; everything else at -O0.
    let mut files: Vec<PathBuf> = units.iter().map(|u| u.2.clone()).collect();
    files.push(dir.join("driver.c"));
    let next = std::sync::atomic::AtomicUsize::new(0);
    let errors = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|sc| {
        for _ in 0..2 {
            sc.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(f) = files.get(i) else { break };
                let big = std::fs::metadata(f).is_ok_and(|m| m.len() > 1_000_000);
                let o = Command::new("gcc")
                    .args([
                        "-std=c99",
                        if big { "-O1" } else { "-O0" },
                        "-Wall",
                        "-Werror",
                        "-c",
                    ])
                    .arg(f)
                    .arg("-o")
                    .arg(f.with_extension("o"))
                    .current_dir(dir)
                    .output()
                    .expect("gcc");
                if !o.status.success() {
                    errors.lock().expect("lock").push(format!(
                        "gcc {}: {}",
                        f.display(),
                        String::from_utf8_lossy(&o.stderr)
                    ));
                }
            });
        }
    });
    let errors = errors.into_inner().expect("lock");
    assert!(errors.is_empty(), "{}", errors.join("\n"));
    let o = Command::new("gcc")
        .arg("-o")
        .arg("driver")
        .args(files.iter().map(|f| f.with_extension("o")))
        .current_dir(dir)
        .output()
        .expect("gcc");
    assert!(
        o.status.success(),
        "gcc: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    (dir.join("driver"), units)
}

fn run_driver(driver: &Path, n: usize, inp: &Path) -> String {
    let o = Command::new(driver)
        .arg(n.to_string())
        .stdin(std::fs::File::open(inp).expect("open"))
        .output()
        .expect("driver runs");
    assert!(o.status.success(), "driver {n} failed");
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn c_simulates_like_the_software_controller() {
    if !have("gcc") {
        return;
    }
    use hdl_gen::CLowering;
    let t = Instant::now();
    let ds = designs();
    let dir = tmp("c");
    let (driver, units) = c_build(&ds, &dir.join("muxes"), CLowering::Muxes, false);
    let (walk, walk_units) = c_build(&ds, &dir.join("walk"), CLowering::Walk, false);
    let (mutant, mutant_units) = c_build(&ds, &dir.join("mutant"), CLowering::Walk, true);
    let t_composed = Instant::now();
    let (composed, composed_units) =
        c_build(&ds, &dir.join("composed"), CLowering::Composed, false);
    let t_composed = t_composed.elapsed().as_secs_f64();
    assert_eq!(units.len(), walk_units.len());
    assert_eq!(units.len(), composed_units.len());
    let t_build = t.elapsed().as_secs_f64();
    // The vectors come from the software controller on this thread (a `Design` is not
    // `Sync`); two workers run the drivers (single-threaded processes) and compare.
    struct Job {
        n: usize,
        full: bool,
        mutant: Option<usize>,
        main: PathBuf,
        input: String,
        expect: Vec<String>,
    }
    let acc = std::sync::Mutex::new((0usize, Vec::new(), 0usize, 0usize));
    let (tx, rx) = std::sync::mpsc::sync_channel::<Job>(1);
    let rx = std::sync::Mutex::new(rx);
    let (mut total, mut exhaustive) = (0usize, 0usize);
    // Workers still running: a worker that panics (a failed driver) must not leave this
    // thread blocked on a full channel.
    struct Alive<'a>(&'a std::sync::atomic::AtomicUsize);
    impl Drop for Alive<'_> {
        fn drop(&mut self) {
            self.0.fetch_sub(1, std::sync::atomic::Ordering::SeqCst);
        }
    }
    let alive = std::sync::atomic::AtomicUsize::new(2);
    std::thread::scope(|sc| {
        for _ in 0..2 {
            sc.spawn(|| {
                let _alive = Alive(&alive);
                loop {
                    let job = rx.lock().expect("lock").recv();
                    let Ok(j) = job else { break };
                    let inp = dir.join(format!("in{}.txt", j.n));
                    std::fs::write(&inp, &j.input).expect("vectors");
                    let mut failures = Vec::new();
                    let got = run_driver(&driver, j.n, &inp);
                    if let Err(e) =
                        compare(&j.main.display().to_string(), &got, &j.expect, &j.input)
                    {
                        failures.push(e);
                    }
                    // The node-table walk of the same design, on the same vectors.
                    let got = run_driver(&walk, j.n, &inp);
                    let w = &walk_units[j.n].2;
                    if let Err(e) = compare(&w.display().to_string(), &got, &j.expect, &j.input) {
                        failures.push(e);
                    }
                    // The composed form (truth tables, block tables) on the same vectors.
                    let got = run_driver(&composed, j.n, &inp);
                    let w = &composed_units[j.n].2;
                    if let Err(e) = compare(&w.display().to_string(), &got, &j.expect, &j.input) {
                        failures.push(e);
                    }
                    // Its corrupted table must differ somewhere (always, with exhaustive vectors).
                    let (mut caught, mut full_mutant) = (0, 0);
                    if let Some(m) = j.mutant {
                        let got = run_driver(&mutant, m, &inp);
                        let differs = compare("", &got, &j.expect, &j.input).is_err();
                        caught = usize::from(differs);
                        if j.full {
                            full_mutant = 1;
                            if !differs {
                                failures.push(format!(
                                    "{}: the walk with a swapped node passed every vector",
                                    mutant_units[m].2.display()
                                ));
                            }
                        }
                    }
                    let _ = std::fs::remove_file(&inp);
                    let mut a = acc.lock().expect("lock");
                    a.0 += 1;
                    a.1.extend(failures);
                    a.2 += caught;
                    a.3 += full_mutant;
                }
            });
        }
        for (n, (k, style, main, ps)) in units.iter().enumerate() {
            let d = &ds[*k];
            let (input, expect, count) = vectors(d, ps, *style, n as u64);
            let stim_bits: usize = ps
                .iter()
                .filter(|p| p.role != BitRole::Control)
                .map(|p| p.vars.len())
                .sum();
            let full = stim_bits <= EXHAUSTIVE_BITS;
            exhaustive += usize::from(full);
            total += count;
            let mutant = mutant_units.iter().position(|u| u.0 == *k && u.1 == *style);
            let job = Job {
                n,
                full,
                mutant,
                main: main.clone(),
                input,
                expect,
            };
            let mut job = job;
            loop {
                match tx.try_send(job) {
                    Ok(()) => break,
                    Err(std::sync::mpsc::TrySendError::Full(j)) => {
                        if alive.load(std::sync::atomic::Ordering::SeqCst) == 0 {
                            break;
                        }
                        job = j;
                        std::thread::sleep(std::time::Duration::from_millis(5));
                    }
                    Err(std::sync::mpsc::TrySendError::Disconnected(_)) => break,
                }
            }
        }
        drop(tx);
    });
    let (ran, failures, caught, exhaustive_mutants) = acc.into_inner().expect("lock");
    assert_eq!(ran, units.len(), "a driver run failed");
    eprintln!(
        "C: {} designs ({exhaustive} exhaustive), {total} vectors, muxes, walk and composed; {} walk \
         mutants, {caught} caught ({exhaustive_mutants} exhaustive); gcc {t_build:.1} s (composed \
         {t_composed:.1} s), total {:.1} s",
        units.len(),
        mutant_units.len(),
        t.elapsed().as_secs_f64()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(exhaustive_mutants > 0 && caught >= exhaustive_mutants);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn comb_verilog_simulates_like_the_software_controller() {
    if !have("iverilog") {
        return;
    }
    let t = Instant::now();
    let ds = designs();
    let dir = tmp("verilog");
    let mut bench = VerilogBench::new();
    let mut files = Vec::new();
    let mut expects = Vec::new();
    let mut total = 0usize;
    let mut skipped = 0usize;
    for (k, d) in ds.iter().enumerate() {
        let main = write(d, Target::Verilog, Style::Comb, &dir.join(format!("d{k}")));
        let (stem, ps) = ports(d, &main);
        // iverilog needs about an hour for 10^6 vectors of a 10,000-mux design on this
        // machine: designs with more than 2^20 stimuli (uav_attitude) are left to the
        // formal check and the C simulation here.
        if stimulus_bits(&ps) > EXHAUSTIVE_BITS {
            skipped += 1;
            continue;
        }
        let (input, expect, count) = vectors(d, &ps, Style::Comb, k as u64);
        total += count;
        std::fs::write(dir.join(format!("in{k}.txt")), &input).expect("vectors");
        let flag = format!("f{k}");
        let (i, o) = (format!("in{k}.txt"), format!("out{k}.txt"));
        bench.replay(k, &stem, &ps, &[], (&i, &o), &[flag], "", "");
        files.push(main);
        expects.push((k, input, expect));
    }
    bench.run(&dir, "equiv_tb", &files);
    let mut failures = Vec::new();
    for (file, (k, input, expect)) in files.iter().zip(&expects) {
        let got = std::fs::read_to_string(dir.join(format!("out{k}.txt"))).unwrap_or_default();
        if let Err(e) = compare(&file.display().to_string(), &got, expect, input) {
            failures.push(e);
        }
    }
    eprintln!(
        "Verilog (iverilog): {} comb designs (every stimulus), {skipped} larger ones left to the \
         formal check, {total} vectors, {:.1} s",
        files.len(),
        t.elapsed().as_secs_f64()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// State and input bits a comb design reads.
fn stimulus_bits(ps: &[Port]) -> usize {
    ps.iter()
        .filter(|p| p.role != BitRole::Control)
        .map(|p| p.vars.len())
        .sum()
}

/// Binary digits of `c`, `w` wide, most significant first (VHDL's `read` of a
/// `std_logic_vector` wants exactly the vector's length).
fn bits(c: u64, w: usize) -> String {
    (0..w)
        .rev()
        .map(|i| if (c >> i) & 1 == 1 { '1' } else { '0' })
        .collect()
}

/// Swap the two operands of the first VHDL mux (`x <= a when c = '1' else b;`) whose
/// operands differ.
fn flip_vhdl_mux(text: &str) -> Option<String> {
    flip_first(text, |l| {
        if !l.trim_start().starts_with("dcs_n") {
            return None;
        }
        let (a0, w, e) = (l.find(" <= ")?, l.find(" when ")?, l.rfind(" else ")?);
        let a = &l[a0 + 4..w];
        let b = l[e + 6..].trim_end_matches(';');
        (a != b).then(|| format!("{} <= {b}{} else {a};", &l[..a0], &l[w..e]))
    })
}

/// A batch Verilog testbench under construction: one `initial` block replays every
/// design's vector file in turn (`$fscanf`/`$fwrite`, hex columns).
struct VerilogBench {
    decls: String,
    body: String,
}

impl VerilogBench {
    fn new() -> Self {
        VerilogBench {
            decls: String::from("    integer fi, fo, r;\n"),
            body: String::new(),
        }
    }

    /// Instantiate design `k` (`extra`: connections before the ports) and replay `file`
    /// into `out`: each line starts with the columns read into `flags` (then `pre` runs),
    /// each input port is read next, and after 1 ns every output port is written; `post`
    /// ends a cycle.
    #[allow(clippy::too_many_arguments)]
    fn replay(
        &mut self,
        k: usize,
        stem: &str,
        ps: &[Port],
        extra: &[String],
        (file, out): (&str, &str),
        flags: &[String],
        pre: &str,
        post: &str,
    ) {
        let mut conns = extra.to_vec();
        let (mut reads, mut outs) = (String::new(), Vec::new());
        for (j, p) in ps.iter().enumerate() {
            let sig = format!("d{k}_{j}");
            let kind = if p.output { "wire" } else { "reg" };
            let _ = writeln!(self.decls, "    {kind} [{}:0] {sig};", p.vars.len() - 1);
            if p.output {
                outs.push(sig.clone());
            } else {
                let _ = writeln!(reads, "            r = $fscanf(fi, \"%h\", {sig});");
            }
            conns.push(format!(".{}({sig})", p.name));
        }
        for f in flags {
            let _ = writeln!(self.decls, "    reg [63:0] {f};");
        }
        let _ = writeln!(self.decls, "    {stem} u{k} ({});", conns.join(", "));
        let scan = format!(
            "r = $fscanf(fi, \"{}\", {});",
            vec!["%h"; flags.len()].join(" "),
            flags.join(", ")
        );
        let fmt = vec!["%h"; outs.len()].join(" ");
        let _ = writeln!(
            self.body,
            "        fi = $fopen(\"{file}\", \"r\"); fo = $fopen(\"{out}\", \"w\");\n        \
             {scan}\n        while (r == {n}) begin\n{pre}{reads}            #1;\n            \
             $fwrite(fo, \"{fmt}\\n\", {});\n{post}            {scan}\n        end\n        \
             $fclose(fi); $fclose(fo);",
            outs.join(", "),
            n = flags.len()
        );
    }

    /// Write the testbench `top` into `dir`, compile it with `designs` and run it.
    fn run(&self, dir: &Path, top: &str, designs: &[PathBuf]) {
        let tb = format!(
            "`timescale 1ns / 1ps\nmodule {top};\n{}    initial begin\n{}        $finish;\n    \
             end\nendmodule\n",
            self.decls, self.body
        );
        let file = format!("{top}.v");
        std::fs::write(dir.join(&file), tb).expect("tb");
        run_tool(dir, "iverilog", &["-g2005", "-o", "sim", &file], designs);
        run_tool(dir, "vvp", &["-n", "sim"], &[]);
    }
}

/// A batch VHDL testbench under construction: one process replays every design's vector
/// file in turn (`std.textio`, binary columns).
#[derive(Default)]
struct VhdlBench {
    decls: String,
    insts: String,
    vars: String,
    body: String,
}

impl VhdlBench {
    /// Instantiate design `k` (`extra`: associations before the ports, e.g. the clock) and
    /// replay `in{k}.txt` into `out{k}.txt`: `pre` reads the leading columns, each input
    /// port is read next, and after 1 ns every output port is written; `post` ends a cycle.
    fn replay(
        &mut self,
        k: usize,
        stem: &str,
        ps: &[Port],
        extra: &[String],
        pre: &str,
        post: &str,
    ) {
        let mut assoc = extra.to_vec();
        let (mut reads, mut writes) = (String::new(), String::new());
        for (j, p) in ps.iter().enumerate() {
            let sig = format!("s{k}_{j}");
            let range = format!("std_logic_vector({} downto 0)", p.vars.len() - 1);
            let _ = writeln!(self.decls, "    signal {sig} : {range};");
            assoc.push(format!("{} => {sig}", p.name));
            if p.output {
                if !writes.is_empty() {
                    writes.push_str("            write(lo, string'(\" \"));\n");
                }
                let _ = writeln!(writes, "            write(lo, {sig});");
            } else {
                let _ = writeln!(self.vars, "        variable v{k}_{j} : {range};");
                let _ = writeln!(reads, "            read(li, v{k}_{j}); {sig} <= v{k}_{j};");
            }
        }
        let _ = writeln!(
            self.insts,
            "    u{k} : entity work.{stem} port map ({});",
            assoc.join(", ")
        );
        let _ = write!(
            self.body,
            "        file_open(fi, \"in{k}.txt\", read_mode);\n        \
             file_open(fo, \"out{k}.txt\", write_mode);\n        \
             while not endfile(fi) loop\n            readline(fi, li);\n{pre}{reads}            \
             wait for 1 ns;\n{writes}            writeline(fo, lo);\n{post}        end loop;\n        \
             file_close(fi);\n        file_close(fo);\n"
        );
    }

    /// Write the testbench `top` into `dir`, then analyse `designs` and it, elaborate and run.
    fn run(&self, dir: &Path, top: &str, designs: &[PathBuf]) {
        let tb = format!(
            "library ieee;\nuse ieee.std_logic_1164.all;\nuse std.textio.all;\n\n\
             entity {top} is\nend entity {top};\n\n\
             architecture sim of {top} is\n{}begin\n{}\
             \n    run : process\n        file fi : text;\n        file fo : text;\n        \
             variable li, lo : line;\n{}    begin\n{}        wait;\n    end process;\n\
             end architecture sim;\n",
            self.decls, self.insts, self.vars, self.body
        );
        let file = dir.join(format!("{top}.vhd"));
        std::fs::write(&file, tb).expect("tb");
        let mut sources = designs.to_vec();
        sources.push(file);
        run_tool(dir, "ghdl", &["-a", "--std=08"], &sources);
        run_tool(dir, "ghdl", &["-e", "--std=08", top], &[]);
        run_tool(
            dir,
            "ghdl",
            &["-r", "--std=08", top, "--assert-level=error"],
            &[],
        );
    }
}

/// Run a simulator step in `dir`; its failure fails the test with its output.
fn run_tool(dir: &Path, tool: &str, args: &[&str], extra: &[PathBuf]) {
    let o = Command::new(tool)
        .args(args)
        .args(extra)
        .current_dir(dir)
        .output()
        .expect(tool);
    assert!(
        o.status.success(),
        "{tool} {}: {}{}",
        args.join(" "),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// One GHDL run over every comb design with at most 2^20 stimuli (one testbench that
/// instantiates them all, vectors in binary text files). `mutate` flips a mux in each
/// design first (designs where that is impossible are left out). Per simulated design:
/// its file and the first difference from the software controller, if any.
fn vhdl_batch(
    ds: &[Design],
    dir: &Path,
    mutate: bool,
) -> (Vec<(PathBuf, Option<String>)>, usize, usize) {
    let mut bench = VhdlBench::default();
    let mut files = Vec::new();
    let mut expects = Vec::new();
    let (mut total, mut skipped) = (0usize, 0usize);
    for (k, d) in ds.iter().enumerate() {
        let main = write(d, Target::Vhdl, Style::Comb, &dir.join(format!("d{k}")));
        let (stem, ps) = ports(d, &main);
        if stimulus_bits(&ps) > EXHAUSTIVE_BITS {
            // As for iverilog: 10^6 vectors of the largest designs are left to the formal
            // check and the C simulation.
            skipped += 1;
            continue;
        }
        if mutate {
            let text = std::fs::read_to_string(&main).expect("design");
            let Some(m) = flip_vhdl_mux(&text) else {
                skipped += 1;
                continue;
            };
            std::fs::write(&main, m).expect("mutant");
        }
        let (input, expect, count) = vectors(d, &ps, Style::Comb, k as u64);
        total += count;
        // Re-encode the stimulus columns (hex codes after the reset flag) in binary.
        let stim: Vec<&Port> = ps.iter().filter(|p| p.role != BitRole::Control).collect();
        let mut bin = String::with_capacity(input.len() * 2);
        for line in input.lines() {
            let fields: Vec<String> = line
                .split_whitespace()
                .skip(1)
                .zip(&stim)
                .map(|(c, p)| bits(u64::from_str_radix(c, 16).unwrap_or(0), p.vars.len()))
                .collect();
            bin.push_str(&fields.join(" "));
            bin.push('\n');
        }
        std::fs::write(dir.join(format!("in{k}.txt")), &bin).expect("vectors");
        bench.replay(k, &stem, &ps, &[], "", "");
        files.push(main);
        expects.push((k, input, expect));
    }
    bench.run(dir, "equiv_tb", &files);
    let mut out = Vec::new();
    for (file, (k, input, expect)) in files.into_iter().zip(&expects) {
        let got = std::fs::read_to_string(dir.join(format!("out{k}.txt"))).unwrap_or_default();
        let r = compare(
            &file.display().to_string(),
            &bin_to_hex(&got),
            expect,
            input,
        )
        .err();
        out.push((file, r));
    }
    (out, total, skipped)
}

#[test]
fn comb_vhdl_simulates_like_the_software_controller_and_mutants_are_caught() {
    if !have("ghdl") {
        return;
    }
    let t = Instant::now();
    let ds = designs();
    let dir = tmp("vhdl");
    let (runs, total, skipped) = vhdl_batch(&ds, &dir, false);
    let failures: Vec<String> = runs.iter().filter_map(|(_, e)| e.clone()).collect();
    eprintln!(
        "VHDL (GHDL): {} comb designs (every stimulus), {skipped} larger ones left to the \
         formal check, {total} vectors, {:.1} s",
        runs.len(),
        t.elapsed().as_secs_f64()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // Every mutant (a flipped mux: a different function, and every stimulus is applied)
    // must be caught.
    let mdir = tmp("vhdl-mutants");
    let (mutants, _, _) = vhdl_batch(&ds, &mdir, true);
    let missed: Vec<String> = mutants
        .iter()
        .filter(|(_, e)| e.is_none())
        .map(|(f, _)| f.display().to_string())
        .collect();
    eprintln!(
        "VHDL mutants: {} simulated, {} missed",
        mutants.len(),
        missed.len()
    );
    assert!(mutants.len() >= 100, "too few mutants: {}", mutants.len());
    assert!(
        missed.is_empty(),
        "mutants not caught: {}",
        missed.join(", ")
    );
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&mdir);
}

/// One cycle of a random walk: reset flag, tick flag, input codes.
type Cycle = (bool, bool, Vec<u64>);

/// Cycles per seq design in the HDL random walks.
const SEQ_CYCLES: usize = 2_000;

/// A seeded random walk of a seq design from its reset state: per cycle the reset and tick
/// flags and the input codes, and the expected state and controller codes (in port order,
/// inputs left out) before the clock edge. Resets hit about one cycle in 200.
fn seq_walk(d: &Design, ps: &[Port], seed: u64) -> (Vec<Cycle>, Vec<String>) {
    let e = &d.game.engine;
    let reset = pick_reset(&d.game, Some(&d.winning)).expect("reset");
    let inputs: Vec<&Port> = ps.iter().filter(|p| p.role == BitRole::Input).collect();
    let shown: Vec<&Port> = ps.iter().filter(|p| p.role != BitRole::Input).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut a = vec![false; d.game.bits.len()];
    let (mut stim, mut expect) = (Vec::new(), Vec::new());
    for cycle in 0..SEQ_CYCLES {
        let rst = cycle == 0 || rng.gen_ratio(1, 200);
        let tick = rng.gen_ratio(7, 8);
        let codes: Vec<u64> = inputs
            .iter()
            .map(|p| rng.gen_range(0..1u64 << p.vars.len()))
            .collect();
        for (p, c) in inputs.iter().zip(&codes) {
            set(&mut a, &p.vars, *c);
        }
        d.controller.apply(e, &mut a);
        stim.push((rst, tick, codes));
        if cycle > 0 {
            // Before the first edge the registers are not reset yet.
            let line: Vec<String> = shown
                .iter()
                .map(|p| format!("{:x}", code(&a, &p.vars)))
                .collect();
            expect.push(line.join(" "));
        } else {
            expect.push(String::from("*"));
        }
        if rst {
            for (v, b) in &reset {
                a[v.index()] = *b;
            }
        } else if tick {
            let next = d.game.step_bits(&a);
            for (l, x) in d.game.latches.iter().zip(next) {
                a[l.cur.index()] = x;
            }
        }
    }
    (stim, expect)
}

/// Compare a random walk's outputs, skipping the first cycle (registers not yet reset).
fn compare_walk(what: &str, got: &str, expect: &[String]) -> Result<(), String> {
    let got: Vec<&str> = got.lines().collect();
    if got.len() != expect.len() {
        return Err(format!(
            "{what}: {} lines, expected {}",
            got.len(),
            expect.len()
        ));
    }
    let parse = |l: &str| -> Option<Vec<u64>> {
        l.split_whitespace()
            .map(|w| u64::from_str_radix(w, 16).ok())
            .collect()
    };
    for (k, (g, x)) in got.iter().zip(expect).enumerate().skip(1) {
        if parse(g) != parse(x) {
            return Err(format!("{what}: cycle {k}: got `{g}`, expected `{x}`"));
        }
    }
    Ok(())
}

/// Binary columns of a GHDL output file back to hex.
fn bin_to_hex(text: &str) -> String {
    text.lines()
        .map(|l| {
            let cols: Vec<String> = l
                .split_whitespace()
                .map(|c| format!("{:x}", u64::from_str_radix(c, 2).unwrap_or(u64::MAX)))
                .collect();
            cols.join(" ") + "\n"
        })
        .collect()
}

/// One iverilog run and one GHDL run over the random walks of every seq design in `ds`
/// (one testbench per simulator instantiating them all, one clock per design). `mutate`
/// flips a mux in each design first (designs where that is impossible are left out).
/// Per simulated design and simulator: its file and the first difference, if any.
fn seq_batch(ds: &[Design], dir: &Path, mutate: bool) -> Vec<(PathBuf, Option<String>)> {
    let (iv, gh) = (have("iverilog"), have("ghdl"));
    // Verilog: one testbench, one clock per design.
    let mut vbench = VerilogBench::new();
    // VHDL: one testbench, one clock signal per design.
    let mut bench = VhdlBench::default();
    let (mut vfiles, mut hfiles, mut runs) = (Vec::new(), Vec::new(), Vec::new());
    for (k, d) in ds.iter().enumerate() {
        let vmain = write(d, Target::Verilog, Style::Seq, &dir.join(format!("v{k}")));
        let hmain = write(d, Target::Vhdl, Style::Seq, &dir.join(format!("h{k}")));
        if mutate {
            let v = flip_mux(&std::fs::read_to_string(&vmain).expect("design"));
            let h = flip_vhdl_mux(&std::fs::read_to_string(&hmain).expect("design"));
            let (Some(v), Some(h)) = (v, h) else {
                continue;
            };
            std::fs::write(&vmain, v).expect("mutant");
            std::fs::write(&hmain, h).expect("mutant");
        }
        let (vstem, vps) = ports(d, &vmain);
        let (hstem, hps) = ports(d, &hmain);
        let (stim, expect) = seq_walk(d, &vps, 1000 + k as u64);
        let (mut vin, mut hin) = (String::new(), String::new());
        let inputs: Vec<&Port> = vps.iter().filter(|p| p.role == BitRole::Input).collect();
        for (rst, tick, codes) in &stim {
            let _ = write!(vin, "{:x} {:x}", u8::from(*rst), u8::from(*tick));
            let _ = write!(hin, "{} {}", u8::from(*rst), u8::from(*tick));
            for (p, c) in inputs.iter().zip(codes) {
                let _ = write!(vin, " {c:x}");
                let _ = write!(hin, " {}", bits(*c, p.vars.len()));
            }
            vin.push('\n');
            hin.push('\n');
        }
        std::fs::write(dir.join(format!("vin{k}.txt")), vin).expect("vectors");
        std::fs::write(dir.join(format!("in{k}.txt")), hin).expect("vectors");
        // Verilog instance and replay loop (the reset and tick columns first).
        let _ = writeln!(vbench.decls, "    reg c{k} = 1'b0, r{k}, t{k};");
        vbench.replay(
            k,
            &vstem,
            &vps,
            &[
                format!(".dcs_clk(c{k})"),
                format!(".dcs_rst(r{k})"),
                format!(".dcs_tick(t{k})"),
            ],
            (&format!("vin{k}.txt"), &format!("vout{k}.txt")),
            &[format!("fr{k}"), format!("ft{k}")],
            &format!("            r{k} = fr{k}[0]; t{k} = ft{k}[0];\n"),
            &format!("            c{k} = 1'b1; #1; c{k} = 1'b0; #1;\n"),
        );
        // VHDL instance and replay loop (the reset and tick columns first).
        let _ = writeln!(
            bench.decls,
            "    signal c{k}, r{k}, t{k} : std_logic := '0';"
        );
        let _ = writeln!(bench.vars, "        variable b{k}r, b{k}t : std_logic;");
        bench.replay(
            k,
            &hstem,
            &hps,
            &[
                format!("dcs_clk => c{k}"),
                format!("dcs_rst => r{k}"),
                format!("dcs_tick => t{k}"),
            ],
            &format!(
                "            read(li, b{k}r); read(li, b{k}t); r{k} <= b{k}r; t{k} <= b{k}t;\n"
            ),
            &format!("            c{k} <= '1'; wait for 1 ns; c{k} <= '0'; wait for 1 ns;\n"),
        );
        vfiles.push(vmain);
        hfiles.push(hmain);
        runs.push((k, expect));
    }
    let mut out = Vec::new();
    if iv {
        vbench.run(dir, "seq_tb", &vfiles);
        for (f, (k, expect)) in vfiles.iter().zip(&runs) {
            let got = std::fs::read_to_string(dir.join(format!("vout{k}.txt"))).unwrap_or_default();
            out.push((
                f.clone(),
                compare_walk(&f.display().to_string(), &got, expect).err(),
            ));
        }
    }
    if gh {
        bench.run(dir, "seq_tb", &hfiles);
        for (f, (k, expect)) in hfiles.iter().zip(&runs) {
            let got = std::fs::read_to_string(dir.join(format!("out{k}.txt"))).unwrap_or_default();
            let r = compare_walk(&f.display().to_string(), &bin_to_hex(&got), expect);
            out.push((f.clone(), r.err()));
        }
    }
    out
}

#[test]
fn seq_verilog_and_vhdl_follow_the_software_model_cycle_by_cycle() {
    let t = Instant::now();
    // Designs with more than 2^20 stimuli (uav_attitude: 10,886 muxes) take most of the
    // simulators' time; their seq RTL is proved formally and replayed cycle by cycle by
    // the checked-in testbenches (`make testbenches`).
    let ds: Vec<Design> = designs()
        .into_iter()
        .filter(|d| styles(d).contains(&Style::Seq))
        .filter(|d| {
            let stim = d.game.signals.iter().filter(|s| s.role != BitRole::Control);
            stim.map(|s| s.bits.len()).sum::<usize>() <= EXHAUSTIVE_BITS
        })
        .collect();
    let dir = tmp("seq");
    let runs = seq_batch(&ds, &dir, false);
    let failures: Vec<String> = runs.iter().filter_map(|(_, e)| e.clone()).collect();
    eprintln!(
        "seq random walks: {} designs x {SEQ_CYCLES} cycles, {} simulator runs, {:.1} s",
        ds.len(),
        runs.len(),
        t.elapsed().as_secs_f64()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // A flipped mux may sit in logic the walk never reaches, so not every mutant shows;
    // most must.
    let mdir = tmp("seq-mutants");
    let mutants = seq_batch(&ds, &mdir, true);
    let caught = mutants.iter().filter(|(_, e)| e.is_some()).count();
    eprintln!("seq mutants: {caught} of {} caught", mutants.len());
    assert!(
        mutants.len() >= 100 && caught * 4 >= mutants.len() * 3,
        "only {caught} of {} seq mutants caught",
        mutants.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&mdir);
}
