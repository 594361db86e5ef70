//! Tests that run external tools on generated code: lint/compile of every target for a model
//! whose variables are reserved words, testbenches that pass, and mutation tests (corrupted RTL
//! must make each testbench fail). A missing tool skips a test with a note, unless
//! `DCS_REQUIRE_TOOLS=1` (set by `make test`, which installs the tools) makes it a failure.

use hdl_gen::{generate, load, Limits, OutFile, Style, Target};
use std::path::{Path, PathBuf};
use std::process::Command;

fn have(tool: &str) -> bool {
    let ok = Command::new("sh")
        .arg("-c")
        .arg(format!("command -v {tool}"))
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        assert!(
            std::env::var_os("DCS_REQUIRE_TOOLS").is_none(),
            "{tool} is required (DCS_REQUIRE_TOOLS is set)"
        );
        eprintln!("note: {tool} not found, skipping");
    }
    ok
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hdlgen-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("tmp dir");
    d
}

fn write(dir: &Path, files: &[OutFile]) {
    for f in files {
        std::fs::write(dir.join(&f.name), &f.text).expect("write");
    }
}

fn run(dir: &Path, cmd: &str) -> (bool, String) {
    let o = Command::new("sh")
        .arg("-c")
        .arg(cmd)
        .current_dir(dir)
        .output()
        .expect("sh runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    (o.status.success() && !text.contains("FAIL"), text)
}

fn model(rel: &str) -> hdl_gen::Design {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(rel);
    load(&p, &Limits::default()).expect("loads")
}

const RESERVED: &str = "tests/models/reserved.ctrln";
const COUNTER: &str = "../models/counter.ctrln";

#[test]
fn verilog_lints_clean_and_testbench_passes() {
    if !have("verilator") || !have("iverilog") {
        return;
    }
    lint_and_simulate_verilog(RESERVED, "reserved");
}

/// Comb and seq Verilog of a model: `verilator --lint-only -Wall` clean, and the testbench
/// passes under iverilog.
fn lint_and_simulate_verilog(rel: &str, stem: &str) {
    let d = model(rel);
    for style in [Style::Comb, Style::Seq] {
        let dir = tmp(&format!("v-{stem}-{}", style.as_str()));
        let out = generate(&d, Target::Verilog, style, true).expect("gen");
        write(&dir, &out.files);
        write(&dir, &out.testbench);
        let n = format!("dcs_{stem}_{}", style.as_str());
        let (ok, log) = run(&dir, &format!("verilator --lint-only -Wall {n}.v"));
        assert!(ok, "verilator lint: {log}");
        let (ok, log) = run(
            &dir,
            &format!("iverilog -g2012 -o sim {n}_tb.v {n}.v && vvp -n sim"),
        );
        assert!(ok && log.contains("PASS"), "iverilog: {log}");
    }
}

/// A zero-width variable (`int[0..0]`, one padding bit in the ports) must still give legal
/// Verilog: its reset literal once came out as `0'b`.
#[test]
fn zero_width_variables_lint_clean_and_testbench_passes() {
    if !have("verilator") || !have("iverilog") {
        return;
    }
    lint_and_simulate_verilog("tests/models/zero_width.ctrln", "zero_width");
}

#[test]
fn vhdl_analyzes_and_testbench_passes() {
    if !have("ghdl") {
        return;
    }
    analyze_and_simulate_vhdl(RESERVED, "reserved");
}

/// The zero-width model in VHDL: its reset literal once came out as `""` (which does not fit
/// the one padding bit) and its testbench connected an undeclared signal.
#[test]
fn zero_width_variables_in_vhdl_analyze_and_testbench_passes() {
    if !have("ghdl") {
        return;
    }
    analyze_and_simulate_vhdl("tests/models/zero_width.ctrln", "zero_width");
}

/// Comb and seq VHDL of a model: `ghdl -a --std=08` accepts design and testbench, and the
/// testbench passes.
fn analyze_and_simulate_vhdl(rel: &str, stem: &str) {
    let d = model(rel);
    for style in [Style::Comb, Style::Seq] {
        let dir = tmp(&format!("vhd-{stem}-{}", style.as_str()));
        let out = generate(&d, Target::Vhdl, style, true).expect("gen");
        write(&dir, &out.files);
        write(&dir, &out.testbench);
        let n = format!("dcs_{stem}_{}", style.as_str());
        let (ok, log) = run(
            &dir,
            &format!("ghdl -a --std=08 {n}.vhd {n}_tb.vhd && ghdl -e --std=08 {n}_tb && ghdl -r --std=08 {n}_tb --assert-level=error"),
        );
        assert!(ok && log.contains("PASS"), "ghdl: {log}");
    }
}

#[test]
fn c_compiles_pedantic_and_testbench_passes() {
    if !have("gcc") {
        return;
    }
    let d = model(RESERVED);
    for style in [Style::Comb, Style::Seq] {
        let dir = tmp(&format!("c-{}", style.as_str()));
        let out = generate(&d, Target::C, style, true).expect("gen");
        write(&dir, &out.files);
        write(&dir, &out.testbench);
        let n = format!("dcs_reserved_{}", style.as_str());
        let (ok, log) = run(
            &dir,
            &format!("gcc -std=c99 -Wall -Wextra -Werror -pedantic -o tb {n}_tb.c {n}.c && ./tb"),
        );
        assert!(ok && log.contains("PASS"), "gcc: {log}");
    }
}

#[test]
fn rust_module_compiles_no_std() {
    let d = model(RESERVED);
    for style in [Style::Comb, Style::Seq] {
        let dir = tmp(&format!("rs-{}", style.as_str()));
        let out = generate(&d, Target::Rust, style, false).expect("gen");
        write(&dir, &out.files);
        let n = format!("dcs_reserved_{}", style.as_str());
        std::fs::write(
            dir.join("lib.rs"),
            format!("#![no_std]\n#![deny(warnings)]\n#[path = \"{n}.rs\"]\npub mod m;\n"),
        )
        .expect("write");
        let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
        let (ok, log) = run(
            &dir,
            &format!("{rustc} --edition 2021 --crate-type rlib -o lib.rlib lib.rs"),
        );
        assert!(ok, "rustc: {log}");
    }
}

/// Corrupt one mux (swap its inputs) or one reset bit; each testbench must then fail.
fn mutate(text: &str, target: Target) -> Vec<String> {
    let mut out = Vec::new();
    let (pat, swap): (&str, fn(&str) -> String) = match target {
        Target::Verilog => ("assign dcs_n", |l: &str| {
            // assign dcs_nK = SEL ? HI : LO;  ->  SEL ? LO : HI
            let (head, rest) = l.split_once(" ? ").unwrap_or((l, ""));
            let (hi, lo) = rest
                .trim_end_matches(';')
                .split_once(" : ")
                .unwrap_or(("", ""));
            format!("{head} ? {lo} : {hi};")
        }),
        Target::Vhdl => ("    dcs_n", |l: &str| {
            // dcs_nK <= HI when SEL = '1' else LO;
            let (head, rest) = l.split_once(" <= ").unwrap_or((l, ""));
            let (hi, rest) = rest.split_once(" when ").unwrap_or(("", ""));
            let (sel, lo) = rest
                .trim_end_matches(';')
                .split_once(" else ")
                .unwrap_or(("", ""));
            format!("{head} <= {lo} when {sel} else {hi};")
        }),
        Target::Rust => ("    let dcs_n", |l: &str| {
            // let dcs_nK: bool = if SEL { HI } else { LO };
            let (head, rest) = l.split_once(" { ").unwrap_or((l, ""));
            let (hi, lo) = rest.split_once(" } else { ").unwrap_or(("", ""));
            let lo = lo.trim_end_matches(';').trim_end_matches(" }");
            format!("{head} {{ {lo} }} else {{ {hi} }};")
        }),
        _ => ("    const unsigned dcs_n", |l: &str| {
            let (head, rest) = l.split_once(" ? ").unwrap_or((l, ""));
            let (hi, lo) = rest
                .trim_end_matches(';')
                .split_once(" : ")
                .unwrap_or(("", ""));
            format!("{head} ? {lo} : {hi};")
        }),
    };
    let lines: Vec<&str> = text.lines().collect();
    let muxes: Vec<usize> = (0..lines.len())
        .filter(|&i| lines[i].trim_start().starts_with(pat.trim_start()))
        .collect();
    // The last mux feeds an output root; the first is deep in the DAG.
    for &i in [muxes.last(), muxes.first()].into_iter().flatten() {
        let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        l[i] = swap(lines[i]);
        out.push(l.join("\n") + "\n");
    }
    out
}

#[test]
fn mutation_testbenches_fail_on_corrupted_rtl() {
    let d = model(COUNTER);
    let mut checked = 0;
    for (target, tools, ext) in [
        (Target::Verilog, &["iverilog"][..], "v"),
        (Target::Vhdl, &["ghdl"][..], "vhd"),
        (Target::C, &["gcc"][..], "c"),
        (Target::Rust, &[][..], "rs"),
    ] {
        if !tools.iter().all(|t| have(t)) {
            continue;
        }
        for style in [Style::Comb, Style::Seq] {
            let dir = tmp(&format!("mut-{}-{}", target.as_str(), style.as_str()));
            let out = generate(&d, target, style, true).expect("gen");
            write(&dir, &out.files);
            write(&dir, &out.testbench);
            let n = format!("dcs_counter_{}", style.as_str());
            let cmd = match target {
                Target::Verilog => format!("iverilog -g2012 -o sim {n}_tb.v {n}.v && vvp -n sim"),
                Target::Vhdl => format!("ghdl -a --std=08 {n}.vhd {n}_tb.vhd && ghdl -e --std=08 {n}_tb && ghdl -r --std=08 {n}_tb --assert-level=error"),
                Target::Rust => {
                    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
                    format!("{rustc} --edition 2021 -D warnings --crate-type rlib --crate-name {n} {n}.rs && {rustc} --edition 2021 -D warnings --extern {n}=lib{n}.rlib -o tb {n}_tb.rs && ./tb")
                }
                _ => format!("gcc -std=c99 -Wall -Wextra -Werror -pedantic -o tb {n}_tb.c {n}.c && ./tb"),
            };
            let (ok, log) = run(&dir, &cmd);
            assert!(ok, "unmutated {n}.{ext} must pass: {log}");
            let file = dir.join(format!("{n}.{ext}"));
            let text = std::fs::read_to_string(&file).expect("read");
            let mutants = mutate(&text, target);
            assert!(!mutants.is_empty());
            for m in mutants {
                assert_ne!(m, text);
                std::fs::write(&file, &m).expect("write");
                let (ok, log) = run(&dir, &cmd);
                assert!(!ok, "a corrupted {n}.{ext} passed its testbench:\n{log}");
                assert!(
                    log.contains("first differing vector"),
                    "no vector printed: {log}"
                );
                checked += 1;
            }
            std::fs::write(&file, &text).expect("restore");
        }
    }
    eprintln!("{checked} mutants rejected");
}

#[test]
fn aiger_controlled_system_is_safe_under_abc() {
    if !have("yosys") || !have("berkeley-abc") {
        return;
    }
    let d = model(COUNTER);
    let out = generate(&d, Target::Aiger, Style::Seq, false).expect("gen");
    let dir = tmp("abc");
    write(&dir, &out.files);
    let n = &out.files[0].name;
    let (_, log) = run(
        &dir,
        &format!("yosys -q -p 'read_aiger {n}; write_aiger x.aig' && berkeley-abc -c 'read_aiger x.aig; pdr'"),
    );
    assert!(log.contains("Property proved"), "abc: {log}");
}

#[test]
fn abc_rejects_the_aiger_of_a_corrupted_controller() {
    // The ABC check must be able to fail: a controller whose first bit is forced to the wrong
    // constant must give an AIGER that ABC does not prove safe (and that `verify` rejects).
    if !have("yosys") || !have("berkeley-abc") {
        return;
    }
    use synth::{encode, parse_model, synthesize, triangulate, verify, Biodivine, Budget, Engine};
    let src = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(COUNTER))
        .expect("model");
    let m = parse_model("counter.ctrln", &src).expect("parse");
    let g = encode::<Biodivine>(&m, Budget::unlimited()).expect("encode");
    let sol = synthesize(&g, &synth::SynthOptions::default()).expect("synth");
    let ctl = triangulate(&g, &sol).expect("triangulate");
    let mut broken = None;
    for value in [false, true] {
        for i in 0..ctl.funcs.len() {
            let mut m = ctl.clone();
            m.funcs[i].1 = g.engine.constant(value);
            if !verify(&g, &m).expect("verify").ok() {
                broken = Some(m);
            }
        }
    }
    let mutant = broken.expect("some constant controller bit breaks the counter");
    let file = synth::ControllerFile::new(&g, &sol, &mutant);
    let dir = tmp("abc-mutant");
    let json = dir.join("mutant.json");
    std::fs::write(&json, serde_json::to_string(&file).expect("json")).expect("write");
    let d = load(&json, &Limits::default()).expect("loads the mutant");
    let out = generate(&d, Target::Aiger, Style::Seq, false).expect("gen");
    write(&dir, &out.files);
    let n = &out.files[0].name;
    let (_, log) = run(
        &dir,
        &format!("yosys -q -p 'read_aiger {n}; write_aiger x.aig' && berkeley-abc -c 'read_aiger x.aig; pdr'"),
    );
    assert!(
        !log.contains("Property proved"),
        "abc proved a broken controller: {log}"
    );
    assert!(
        log.contains("was asserted"),
        "abc found no counterexample: {log}"
    );
}

#[test]
fn registered_comb_outputs_pass_and_latency_is_checked() {
    // `--register-outputs`: the Verilog (lint-clean) and VHDL testbenches pass, and the
    // Verilog testbench rejects a design whose output "register" is combinational.
    if !have("verilator") || !have("iverilog") || !have("ghdl") {
        return;
    }
    use hdl_gen::{generate_opts, GenOptions};
    let d = model(RESERVED);
    let opts = GenOptions {
        register_outputs: true,
        ..GenOptions::default()
    };
    let n = "dcs_reserved_comb";
    let dir = tmp("reg-v");
    let out = generate_opts(&d, Target::Verilog, Style::Comb, true, &opts).expect("gen");
    write(&dir, &out.files);
    write(&dir, &out.testbench);
    let v = &out.files[0].text;
    assert!(v.contains("input  wire dcs_clk") && v.contains("always @(posedge dcs_clk)"));
    let (ok, log) = run(&dir, &format!("verilator --lint-only -Wall {n}.v"));
    assert!(ok, "verilator lint: {log}");
    let sim = format!("iverilog -g2012 -o sim {n}_tb.v {n}.v && vvp -n sim");
    let (ok, log) = run(&dir, &sim);
    assert!(ok && log.contains("PASS"), "iverilog: {log}");
    // The mutant: the output "register" follows its input combinationally (on `counter`,
    // whose outputs change between neighbouring vectors).
    let dir = tmp("reg-v-mutant");
    let n = "dcs_counter_comb";
    let out =
        generate_opts(&model(COUNTER), Target::Verilog, Style::Comb, true, &opts).expect("gen");
    write(&dir, &out.files);
    write(&dir, &out.testbench);
    let v = &out.files[0].text;
    let sim = format!("iverilog -g2012 -o sim {n}_tb.v {n}.v && vvp -n sim");
    let (ok, log) = run(&dir, &sim);
    assert!(ok && log.contains("PASS"), "iverilog: {log}");
    let comb = v.replace("always @(posedge dcs_clk)", "always @(*)");
    assert_ne!(&comb, v);
    std::fs::write(dir.join(format!("{n}.v")), comb).expect("write");
    let (ok, log) = run(&dir, &sim);
    assert!(
        !ok && log.contains("FAIL"),
        "unregistered outputs passed: {log}"
    );

    let n = "dcs_reserved_comb";
    let dir = tmp("reg-vhd");
    let out = generate_opts(&d, Target::Vhdl, Style::Comb, true, &opts).expect("gen");
    write(&dir, &out.files);
    write(&dir, &out.testbench);
    let (ok, log) = run(
        &dir,
        &format!("ghdl -a --std=08 {n}.vhd {n}_tb.vhd && ghdl -e --std=08 {n}_tb && ghdl -r --std=08 {n}_tb --assert-level=error"),
    );
    assert!(ok && log.contains("PASS"), "ghdl: {log}");
}

#[test]
fn aiger_controlled_system_checks_every_initial_state() {
    // `multi_init` allows x <= 4 in any mode: the AIGER picks the initial state with extra
    // inputs and ABC proves it safe from all of them. With `!initial` widened to every state
    // (x = 6 already violates x <= 5) ABC must find the counterexample, which a controlled
    // system that only starts in the reset state (x = 0) would miss.
    if !have("yosys") || !have("berkeley-abc") {
        return;
    }
    use synth::{encode, parse_model, synthesize, triangulate, Biodivine, Budget, Engine};
    const MULTI: &str = "tests/models/multi_init.ctrln";
    let check = |d: &hdl_gen::Design, dir: &str| -> String {
        let out = generate(d, Target::Aiger, Style::Seq, false).expect("gen");
        assert!(out.files[0].text.contains("dcs_initial_x[0]"));
        let dir = tmp(dir);
        write(&dir, &out.files);
        let n = &out.files[0].name;
        run(
            &dir,
            &format!("yosys -q -p 'read_aiger {n}; write_aiger x.aig' && berkeley-abc -c 'read_aiger x.aig; pdr'"),
        )
        .1
    };
    let log = check(&model(MULTI), "abc-multi");
    assert!(log.contains("Property proved"), "abc: {log}");

    let src =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(MULTI)).expect("model");
    let m = parse_model("multi_init.ctrln", &src).expect("parse");
    let mut g = encode::<Biodivine>(&m, Budget::unlimited()).expect("encode");
    let sol = synthesize(&g, &synth::SynthOptions::default()).expect("synth");
    let ctl = triangulate(&g, &sol).expect("triangulate");
    g.init = g.engine.tt();
    let file = synth::ControllerFile::new(&g, &sol, &ctl);
    let dir = tmp("abc-multi-mutant");
    let json = dir.join("wide.json");
    std::fs::write(&json, serde_json::to_string(&file).expect("json")).expect("write");
    let d = load(&json, &Limits::default()).expect("loads");
    let log = check(&d, "abc-multi-mutant-out");
    assert!(
        log.contains("was asserted"),
        "abc found no counterexample: {log}"
    );
}

/// The generated C with `--c-lowering walk` for every lowering and style.
fn walk_c(d: &hdl_gen::Design, style: Style, lowering: hdl_gen::Lowering) -> hdl_gen::Output {
    let opts = hdl_gen::GenOptions {
        lowering,
        c_lowering: hdl_gen::CLowering::Walk,
        ..hdl_gen::GenOptions::default()
    };
    hdl_gen::generate_opts(d, Target::C, style, true, &opts).expect("gen")
}

/// Corrupt the node table of a walk design: swap the children of node `k` (a mux), or
/// shorten every walk by one step. `None` when there is no such node.
fn corrupt_table(text: &str, k: usize) -> Option<String> {
    let start = text.find("_nodes[")?;
    let open = start + text[start..].find("= {")? + 3;
    let end = open + text[open..].find("};")?;
    let mut table = String::new();
    let mut found = false;
    for (i, part) in text[open..end].split('{').enumerate() {
        if i > 0 {
            table.push('{');
        }
        // Part i > 0 is node i - 1; mux k is node k + 2.
        if i != k + 3 {
            table.push_str(part);
            continue;
        }
        let (inner, rest) = part.split_once('}')?;
        let f: Vec<&str> = inner.split(", ").collect();
        if f.len() != 4 {
            return None;
        }
        table.push_str(&format!("{}, {}, {}, {}}}{rest}", f[1], f[0], f[2], f[3]));
        found = true;
    }
    found.then(|| format!("{}{table}{}", &text[..open], &text[end..]))
}

#[test]
fn c_walk_compiles_pedantic_testbench_passes_and_corrupted_tables_fail() {
    if !have("gcc") {
        return;
    }
    let mut mutants = 0;
    for (rel, stem) in [(RESERVED, "reserved"), (COUNTER, "counter")] {
        let d = model(rel);
        for style in [Style::Comb, Style::Seq] {
            for lowering in [
                hdl_gen::Lowering::Chained,
                hdl_gen::Lowering::Flat,
                hdl_gen::Lowering::Direct,
            ] {
                let dir = tmp(&format!("walk-{stem}-{}-{lowering:?}", style.as_str()));
                let out = walk_c(&d, style, lowering);
                write(&dir, &out.files);
                write(&dir, &out.testbench);
                let n = format!("dcs_{stem}_{}", style.as_str());
                let cmd = format!(
                    "gcc -std=c99 -Wall -Wextra -Werror -pedantic -o tb {n}_tb.c {n}.c && ./tb"
                );
                let (ok, log) = run(&dir, &cmd);
                assert!(ok && log.contains("PASS"), "{n} walk {lowering:?}: {log}");
                let file = dir.join(format!("{n}.c"));
                let text = std::fs::read_to_string(&file).expect("read");
                assert!(text.contains("_walk("), "not a walk design");
                if stem != "counter" {
                    continue;
                }
                // Comb (exhaustive vectors): every mux node swapped in turn must fail the
                // testbench; seq (walks from reset): the first and the last mux.
                let muxes: usize = out.report[0]
                    .split(": ")
                    .nth(1)
                    .and_then(|r| r.split(' ').next())
                    .and_then(|m| m.parse().ok())
                    .expect("mux count in the report");
                assert!(muxes > 0, "no node to corrupt");
                let picks: Vec<usize> = match style {
                    Style::Comb => (0..muxes).collect(),
                    Style::Seq => vec![0, muxes - 1],
                };
                for k in picks {
                    let m = corrupt_table(&text, k).expect("mux node");
                    std::fs::write(&file, &m).expect("write");
                    let (ok, log) = run(&dir, &cmd);
                    assert!(
                        !ok,
                        "{n} walk {lowering:?}: node {k} swapped passed:\n{log}"
                    );
                    mutants += 1;
                }
                // Walks that stop at node 2 as if it were a terminal.
                let m = text.replacen("at >= 2u", "at > 2u", 1);
                assert_ne!(m, text);
                std::fs::write(&file, &m).expect("write");
                let (ok, _) = run(&dir, &cmd);
                assert!(!ok, "{n} walk {lowering:?}: walks stopping early passed");
                mutants += 1;
            }
        }
    }
    eprintln!("{mutants} corrupted walk tables rejected");
}

/// The generated C with `--c-lowering table`.
fn table_c(d: &hdl_gen::Design, style: Style, lowering: hdl_gen::Lowering) -> hdl_gen::Output {
    let opts = hdl_gen::GenOptions {
        lowering,
        c_lowering: hdl_gen::CLowering::Table,
        ..hdl_gen::GenOptions::default()
    };
    hdl_gen::generate_opts(d, Target::C, style, true, &opts).expect("gen")
}

/// The links of a table design's `_tab` array: (offset of the list in the text, its end,
/// the links).
fn table_links(text: &str) -> Option<(usize, usize, Vec<u64>)> {
    let start = text.find("_tab[")?;
    let open = start + text[start..].find("= {")? + 3;
    let end = open + text[open..].find("};")?;
    let links = text[open..end]
        .split(',')
        .map(|x| x.trim().trim_end_matches('u'))
        .filter(|x| !x.is_empty())
        .map(|x| x.parse().ok())
        .collect::<Option<Vec<u64>>>()?;
    Some((open, end, links))
}

#[test]
fn c_table_compiles_pedantic_testbench_passes_and_corrupted_entries_fail() {
    if !have("gcc") {
        return;
    }
    let width = 1usize << synth::BLOCK_VARS;
    let mut mutants = 0;
    for (rel, stem) in [
        (RESERVED, "reserved"),
        (COUNTER, "counter"),
        ("../models/uav_mutex.ctrln", "uav_mutex"),
    ] {
        let d = model(rel);
        for style in [Style::Comb, Style::Seq] {
            for lowering in [
                hdl_gen::Lowering::Chained,
                hdl_gen::Lowering::Flat,
                hdl_gen::Lowering::Direct,
            ] {
                let dir = tmp(&format!("table-{stem}-{}-{lowering:?}", style.as_str()));
                let out = table_c(&d, style, lowering);
                write(&dir, &out.files);
                write(&dir, &out.testbench);
                let n = format!("dcs_{stem}_{}", style.as_str());
                let cmd = format!(
                    "gcc -std=c99 -Wall -Wextra -Werror -pedantic -o tb {n}_tb.c {n}.c && ./tb"
                );
                let (ok, log) = run(&dir, &cmd);
                assert!(ok && log.contains("PASS"), "{n} table {lowering:?}: {log}");
                let file = dir.join(format!("{n}.c"));
                let text = std::fs::read_to_string(&file).expect("read");
                assert!(
                    text.contains("_tab[") && text.contains("_walk("),
                    "not a table design"
                );
                if stem != "counter" || style != Style::Comb {
                    continue;
                }
                // Comb (exhaustive vectors): in every root entry, two different children
                // swapped must fail the testbench.
                let (open, end, links) = table_links(&text).expect("table");
                let mut roots: Vec<u64> = text
                    .match_indices("_walk(c, ")
                    .filter_map(|(i, m)| {
                        let rest = &text[i + m.len()..];
                        rest[..rest.find('u')?].parse().ok()
                    })
                    .collect();
                roots.sort_unstable();
                roots.dedup();
                let first = |link: u64| (link >> 8) as usize;
                let mut swapped = 0;
                for r in roots
                    .iter()
                    .filter(|r| **r >= (2u64 << (8 + synth::BLOCK_VARS)))
                {
                    let base = first(*r);
                    let Some(entry) = links.get(base..base + width) else {
                        panic!("root {r} outside the table");
                    };
                    let Some(j) = entry.iter().position(|c| *c != entry[0]) else {
                        continue;
                    };
                    let mut bad = links.clone();
                    bad.swap(base, base + j);
                    let list: Vec<String> = bad.iter().map(|l| format!(" {l}u,")).collect();
                    let m = format!("{}{}\n{}", &text[..open], list.concat(), &text[end..]);
                    std::fs::write(&file, &m).expect("write");
                    let (ok, log) = run(&dir, &cmd);
                    assert!(
                        !ok,
                        "{n} table {lowering:?}: root {r} swapped passed:\n{log}"
                    );
                    swapped += 1;
                    mutants += 1;
                }
                assert!(
                    swapped > 0,
                    "{n} table {lowering:?}: no root entry to corrupt"
                );
                // Walks that stop one entry early.
                let m = text.replacen("while (at >= ", "while (at >= 2u * ", 1);
                assert_ne!(m, text);
                std::fs::write(&file, &m).expect("write");
                let (ok, _) = run(&dir, &cmd);
                assert!(!ok, "{n} table {lowering:?}: walks stopping early passed");
                mutants += 1;
            }
        }
    }
    eprintln!("{mutants} corrupted block tables rejected");
}

/// The generated C with `--c-lowering composed`.
fn composed_c(d: &hdl_gen::Design, style: Style, lowering: hdl_gen::Lowering) -> hdl_gen::Output {
    let opts = hdl_gen::GenOptions {
        lowering,
        c_lowering: hdl_gen::CLowering::Composed,
        ..hdl_gen::GenOptions::default()
    };
    hdl_gen::generate_opts(d, Target::C, style, true, &opts).expect("gen")
}

/// The values of the `static const` array `NAME[` in `text`: (offset of the list, its end,
/// the values).
fn c_array(text: &str, name: &str) -> Option<(usize, usize, Vec<u64>)> {
    let start = text.find(&format!("{name}["))?;
    let open = start + text[start..].find("= {")? + 3;
    let end = open + text[open..].find("};")?;
    let values = text[open..end]
        .split(',')
        .map(|x| x.trim().trim_end_matches('u').trim_end_matches("ll"))
        .map(|x| x.trim_end_matches('u'))
        .filter(|x| !x.is_empty())
        .map(|x| x.parse().ok())
        .collect::<Option<Vec<u64>>>()?;
    Some((open, end, values))
}

/// `text` with the array list between `open` and `end` replaced by `values`.
fn with_array(text: &str, open: usize, end: usize, values: &[u64]) -> String {
    let list: Vec<String> = values.iter().map(|v| format!(" {v}u,")).collect();
    format!("{}{}\n{}", &text[..open], list.concat(), &text[end..])
}

/// `--c-lowering composed`: every model, style and lowering compiles pedantic and passes its
/// testbench (the vectors are the software controller's outputs: every input combination
/// for the comb designs of the counter, `reserved` and `uav_mutex`, seeded random plus
/// corner cases and reachable states otherwise). Composed netlists (flat, direct) get
/// truth tables (counter, `uav_mutex`), block-table walks (`wide`: two one-output components
/// over 18 tested bits sharing one table) or a vector table (`vector`: three outputs over 18
/// tested bits, one walk); chained falls back to `--c-lowering table`. Corrupted truth-table
/// entries, gather tables, block-table entries and vector-table rows, and walks that stop
/// early (after two of three steps), must each fail the testbench.
#[test]
fn c_composed_compiles_pedantic_testbench_passes_and_corrupted_entries_fail() {
    if !have("gcc") {
        return;
    }
    let mut mutants = 0;
    for (rel, stem) in [
        (RESERVED, "reserved"),
        (COUNTER, "counter"),
        ("../models/uav_mutex.ctrln", "uav_mutex"),
        ("tests/models/wide.ctrln", "wide"),
        ("tests/models/vector.ctrln", "vector"),
    ] {
        let d = model(rel);
        for style in [Style::Comb, Style::Seq] {
            for lowering in [
                hdl_gen::Lowering::Chained,
                hdl_gen::Lowering::Flat,
                hdl_gen::Lowering::Direct,
            ] {
                let dir = tmp(&format!("composed-{stem}-{}-{lowering:?}", style.as_str()));
                let out = composed_c(&d, style, lowering);
                write(&dir, &out.files);
                write(&dir, &out.testbench);
                let n = format!("dcs_{stem}_{}", style.as_str());
                let cmd = format!(
                    "gcc -std=c99 -Wall -Wextra -Werror -pedantic -o tb {n}_tb.c {n}.c && ./tb"
                );
                let (ok, log) = run(&dir, &cmd);
                assert!(
                    ok && log.contains("PASS"),
                    "{n} composed {lowering:?}: {log}"
                );
                let file = dir.join(format!("{n}.c"));
                let text = std::fs::read_to_string(&file).expect("read");
                let composed = text.contains("hdlgen --c-lowering composed");
                let chained = lowering == hdl_gen::Lowering::Chained;
                // Seq flat: the next-state functions read the controller bits.
                let reads_controls =
                    chained || (style == Style::Seq && lowering == hdl_gen::Lowering::Flat);
                // Composed netlists must get the composed form; the others get it when
                // nothing reads a controller bit (a constant or single-output controller),
                // else the table fallback (`uav_mutex`'s chained bits read earlier ones).
                if !reads_controls {
                    assert!(composed, "{n} composed {lowering:?}: not composed");
                }
                if !composed {
                    assert!(
                        text.contains("_tab["),
                        "{n} {lowering:?}: no table fallback"
                    );
                }
                if stem == "uav_mutex" && chained {
                    assert!(!composed, "{n} {lowering:?}: chained bits composed");
                }
                if style != Style::Comb
                    || lowering != hdl_gen::Lowering::Direct
                    || stem == "reserved"
                {
                    continue;
                }
                let truth = c_array(&text, &format!("{n}_tt0"));
                assert_eq!(
                    truth.is_some(),
                    !matches!(stem, "wide" | "vector"),
                    "{n}: truth table expected for at most 16 tested bits"
                );
                let mut fails = |m: String, what: &str| {
                    std::fs::write(&file, &m).expect("write");
                    let (ok, log) = run(&dir, &cmd);
                    assert!(!ok, "{n} composed: {what} passed:\n{log}");
                    mutants += 1;
                };
                if let Some((open, end, entries)) = truth {
                    // Exhaustive vectors cover every entry: flip bit 0 of spread entries.
                    let step = (entries.len() / 6).max(1);
                    for e in (0..entries.len()).step_by(step) {
                        let mut bad = entries.clone();
                        bad[e] ^= 1;
                        fails(
                            with_array(&text, open, end, &bad),
                            &format!("entry {e} flipped"),
                        );
                    }
                }
                if let Some((open, end, lut)) = c_array(&text, &format!("{n}_lut0")) {
                    // The gathered byte always read as 0 (the outputs depend on its bits, as a
                    // reduced BDD tests only variables it depends on, and the vectors are
                    // exhaustive, so some vector differs).
                    let bad = vec![lut[0]; lut.len()];
                    fails(with_array(&text, open, end, &bad), "gather table corrupted");
                }
                if stem == "wide" {
                    // Two components, one shared table; swapping two different children
                    // of the root entry, and walks stopping one entry early, fail.
                    assert_eq!(text.matches(&format!("_walk6({n}_tab0, ")).count(), 2);
                    let (open, end, links) = c_array(&text, &format!("{n}_tab0")).expect("table");
                    // The first step is taken in the step function: `tab0[base + window]`.
                    let base: usize = text
                        .split(&format!("_walk6({n}_tab0, c0, {n}_tab0["))
                        .nth(1)
                        .and_then(|r| r.split('u').next())
                        .and_then(|r| r.parse().ok())
                        .expect("root entry");
                    let entry = &links[base..base + 64];
                    let j = entry.iter().position(|c| *c != entry[0]).expect("a test");
                    let mut bad = links.clone();
                    bad.swap(base, base + j);
                    fails(with_array(&text, open, end, &bad), "root entry swapped");
                    let m = text.replacen("while (at >= ", "if (at >= ", 1);
                    assert_ne!(m, text);
                    fails(m, "walks stopping after two steps");
                }
                if stem == "vector" {
                    // One walk yields the three outputs: a flipped bit of a terminal's row,
                    // and the walk stopping after two of its three steps, fail.
                    assert_eq!(text.matches(&format!("_vwalk6({n}_tab0, ")).count(), 1);
                    assert!(!text.contains("_walk6("), "{n}: block walks");
                    let (open, end, links) = c_array(&text, &format!("{n}_tab0")).expect("table");
                    for bit in [1, 2, 4] {
                        let mut bad = links.clone();
                        bad[0] ^= bit;
                        fails(with_array(&text, open, end, &bad), "row 0 flipped");
                    }
                    let m = text.replacen("while (at >= end)", "if (at >= end)", 1);
                    assert_ne!(m, text);
                    fails(m, "the walk stopping after two steps");
                }
            }
        }
    }
    eprintln!("{mutants} corrupted composed tables rejected");
}

/// The generated Verilog with `--verilog-lowering composed`.
fn composed_v(d: &hdl_gen::Design, style: Style) -> hdl_gen::Output {
    let opts = hdl_gen::GenOptions {
        verilog_lowering: hdl_gen::VerilogLowering::Composed,
        ..hdl_gen::GenOptions::default()
    };
    hdl_gen::generate_opts(d, Target::Verilog, style, true, &opts).expect("gen")
}

/// `text` with the hex digits of the first `from ... = <w>'h<digits>;` statement changed by
/// `f` (None when there is no such statement).
fn with_rom_entry(text: &str, from: &str, f: impl Fn(&str) -> String) -> Option<String> {
    let at = text.find(from)? + from.len();
    let h = at + text[at..].find('h')? + 1;
    let end = h + text[h..].find(';')?;
    Some(format!(
        "{}{}{}",
        &text[..h],
        f(&text[h..end]),
        &text[end..]
    ))
}

/// `--verilog-lowering composed`: the small models' comb and seq designs are `verilator
/// --lint-only -Wall` clean and pass their testbenches (the software controller's outputs)
/// under iverilog, and the counter's seq and `uav_mutex`'s comb design also under `verilator
/// --binary`; the
/// composed form is what they get (truth tables, block-table walks for `wide`, a vector
/// table for `vector`). A flipped truth-table entry (exhaustive comb vectors), a zeroed
/// block-table row (every link of `wide`'s first root entry false) and a zeroed first ROM
/// row of `vector` (its terminals' rows) must fail the testbench.
#[test]
fn verilog_composed_lints_passes_testbenches_and_corrupted_roms_fail() {
    if !have("verilator") || !have("iverilog") {
        return;
    }
    let mut mutants = 0;
    for (rel, stem) in [
        (COUNTER, "counter"),
        ("../models/uav_mutex.ctrln", "uav_mutex"),
        (RESERVED, "reserved"),
        ("tests/models/wide.ctrln", "wide"),
        ("tests/models/vector.ctrln", "vector"),
        ("tests/models/multi_init.ctrln", "multi_init"),
        ("tests/models/zero_width.ctrln", "zero_width"),
    ] {
        let d = model(rel);
        for style in [Style::Comb, Style::Seq] {
            let dir = tmp(&format!("vcomposed-{stem}-{}", style.as_str()));
            let out = composed_v(&d, style);
            write(&dir, &out.files);
            write(&dir, &out.testbench);
            let n = format!("dcs_{stem}_{}", style.as_str());
            let file = dir.join(format!("{n}.v"));
            let text = std::fs::read_to_string(&file).expect("read");
            assert!(
                text.contains("hdlgen --verilog-lowering composed"),
                "{n}: not composed"
            );
            let (ok, log) = run(&dir, &format!("verilator --lint-only -Wall {n}.v"));
            assert!(ok, "{n} verilator lint: {log}");
            let sim = format!("iverilog -g2012 -o sim {n}_tb.v {n}.v && vvp -n sim");
            let (ok, log) = run(&dir, &sim);
            assert!(ok && log.contains("PASS"), "{n} iverilog: {log}");
            // Verilator builds take seconds: one per style.
            if (stem, style) == ("counter", Style::Seq)
                || (stem, style) == ("uav_mutex", Style::Comb)
            {
                let vl = format!(
                    "verilator --binary -Wno-fatal -Wno-lint -Wno-style --top-module {n}_tb \
                     -Mdir obj -CFLAGS -O0 -o sim {n}_tb.v {n}.v >vl.log 2>&1 && ./obj/sim"
                );
                let (ok, log) = run(&dir, &vl);
                assert!(ok && log.contains("PASS"), "{n} verilator: {log}");
            }
            if style != Style::Comb {
                continue;
            }
            let mut fails = |m: String, what: &str| {
                std::fs::write(&file, &m).expect("write");
                let (ok, log) = run(&dir, &sim);
                assert!(!ok, "{n} composed: {what} passed:\n{log}");
                mutants += 1;
            };
            if stem == "counter" || stem == "uav_mutex" {
                assert!(text.contains("dcs_tt0[0] = "), "{n}: no truth table");
                // Exhaustive vectors cover every entry: flip bit 0 of a few.
                for e in [0, 5, 63] {
                    let bad = with_rom_entry(&text, &format!("dcs_tt0[{e}] = "), |h| {
                        let v = u64::from_str_radix(h, 16).expect("hex");
                        format!("{:0w$x}", v ^ 1, w = h.len())
                    })
                    .expect("entry");
                    fails(bad, &format!("entry {e} flipped"));
                }
            }
            if stem == "wide" {
                assert!(text.contains("dcs_tab0_rows[2] = "), "{n}: no block table");
                let bad = with_rom_entry(&text, "dcs_tab0_rows[2] = ", |h| "0".repeat(h.len()))
                    .expect("row");
                fails(bad, "row 2 zeroed");
            }
            if stem == "vector" {
                assert!(text.contains("dcs_e0 = "), "{n}: no vector walk");
                // Row 0 of the ROM holds the terminals' rows (its low words) and the first
                // links.
                let bad = with_rom_entry(&text, "dcs_tab0_rows[0] = ", |h| "0".repeat(h.len()))
                    .expect("row");
                fails(bad, "row 0 zeroed");
            }
        }
    }
    assert_eq!(mutants, 8, "corrupted ROMs tried");
}
