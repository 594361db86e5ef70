//! The block-RAM table designs (`hdlgen --verilog-lowering table`) against the controller,
//! by the sequential check of `dcs equiv` (`equiv::check` on a design without controllable
//! outputs explores the product of the read-back circuit and the controlled model from
//! reset):
//!
//! * the checked-in `rtl/<model>/verilog-table` designs are equivalent;
//! * seeded random latched models (synth/tests/gen/latched.rs): every table design generated
//!   is equivalent, and its testbench passes under iverilog;
//! * mutants of the flight controller's table design (an address bit inverted, table words
//!   corrupted, a reset value changed, the latch select or the latch-dependent constant
//!   changed) are all caught: a check that cannot fail would pass them.
//!
//! A missing tool fails the test when `DCS_REQUIRE_TOOLS=1` (set by `make test`).

mod common;
#[path = "../../synth/tests/gen/mod.rs"]
mod gen;

use common::{have, root};
use hdl_gen::{
    generate_opts, ExtractionChoice, GenOptions, Limits, Style, Target, VerilogLowering,
};
use std::path::{Path, PathBuf};

fn limits() -> Limits {
    Limits {
        extraction: Some(ExtractionChoice::Lookahead.into()),
        ..Limits::default()
    }
}

fn options() -> GenOptions {
    GenOptions {
        verilog_lowering: VerilogLowering::Table,
        ..GenOptions::default()
    }
}

/// `equiv::check` of one file: (equivalent, explored states, reason).
fn check(design: &hdl_gen::Design, file: &Path) -> (bool, usize, String) {
    let back = equiv::read_back(&[file.to_path_buf()])
        .remove(0)
        .expect("yosys reads the design back");
    let r = equiv::check(design, &back).expect("the check runs");
    let reason = r
        .mismatch
        .as_ref()
        .map(|m| m.reason.clone())
        .unwrap_or_default();
    (
        r.equivalent(),
        r.explored.as_ref().map_or(0, |x| x.states),
        reason,
    )
}

#[test]
fn checked_in_table_designs_are_equivalent() {
    if !have("yosys") {
        return;
    }
    let mut n = 0;
    for m in ["uav_altitude", "uav_attitude"] {
        let d = hdl_gen::load(&root().join(format!("models/{m}.ctrln")), &limits()).expect("loads");
        let f = root().join(format!("rtl/{m}/verilog-table/dcs_{m}_seq.v"));
        let (ok, states, why) = check(&d, &f);
        assert!(ok, "{m}: {why}");
        assert!(states > 100, "{m}: only {states} product states explored");
        n += 1;
    }
    assert_eq!(n, 2);
}

#[test]
fn random_latched_table_designs_are_equivalent_and_pass_their_testbenches() {
    if !have("yosys") || !have("iverilog") {
        return;
    }
    let dir = common::fresh_dir("equiv-table", "random");
    let (mut checked, mut refused, mut affine, mut classes) = (0, 0, 0, 0);
    let mut seed = 0u64;
    while checked < 12 && seed < 400 {
        let c = gen::latched::case(seed);
        seed += 1;
        if c.shape != gen::latched::Shape::Latched {
            continue;
        }
        let model = dir.join(format!("l{seed}.ctrln"));
        std::fs::write(&model, &c.text).expect("write model");
        let Ok(d) = hdl_gen::load(&model, &limits()) else {
            // Unrealizable, or no lookahead controller: not this test's business.
            continue;
        };
        let out = match generate_opts(&d, Target::Verilog, Style::Seq, true, &options()) {
            Ok(o) => o,
            Err(e) => {
                refused += 1;
                eprintln!("seed {}: no table design: {e}", seed - 1);
                continue;
            }
        };
        let sub = dir.join(format!("d{seed}"));
        std::fs::create_dir_all(&sub).expect("dir");
        for f in out.files.iter().chain(&out.testbench) {
            std::fs::write(sub.join(&f.name), &f.text).expect("write");
        }
        let v = out
            .files
            .iter()
            .find(|f| f.name.ends_with(".v"))
            .expect("design");
        affine += usize::from(v.text.contains("dcs_s"));
        classes += usize::from(v.text.contains("dcs_b"));
        let (ok, states, why) = check(&d, &sub.join(&v.name));
        assert!(ok, "seed {}: {why}\n{}", seed - 1, c.text);
        assert!(states > 0);
        let name = v.name.trim_end_matches(".v");
        let sim = std::process::Command::new("sh")
            .arg("-c")
            .arg(format!(
                "iverilog -g2012 -o sim {name}_tb.v {name}.v && vvp -n sim"
            ))
            .current_dir(&sub)
            .output()
            .expect("iverilog runs");
        let log = String::from_utf8_lossy(&sim.stdout);
        assert!(log.contains("PASS"), "seed {}: testbench: {log}", seed - 1);
        checked += 1;
    }
    eprintln!("{checked} table designs checked, {refused} refused; {affine} with affine features, {classes} with cofactor classes");
    assert!(checked >= 12, "only {checked} random table designs");
    assert!(
        affine > 0 && classes > 0,
        "{affine} affine, {classes} class designs"
    );
}

/// Textual mutants of a table design: (what, text).
fn mutants(text: &str) -> Vec<(&'static str, String)> {
    let mut out = Vec::new();
    let mut push = |what: &'static str, from: &str, to: &str| {
        if let Some(i) = text.find(from) {
            let mut t = text.to_string();
            t.replace_range(i..i + from.len(), to);
            out.push((what, t));
        }
    };
    push(
        "an address bit inverted",
        "assign dcs_a0[3] = dcs_g0[3];",
        "assign dcs_a0[3] = ~dcs_g0[3];",
    );
    push("a reset value changed", "dcs_f0 <= ", "dcs_f0 <= 9'sd1 + ");
    push("the latch slots swapped", "dcs_w0[2:0]", "dcs_w0[5:3]");
    push(
        "the constant register's next value",
        "dcs_d0 <= ",
        "dcs_d0 <= 5'sd1 ^ ",
    );
    // Every 40th table word with its low bits flipped.
    let mut t = String::with_capacity(text.len());
    let mut n = 0;
    for line in text.lines() {
        if let Some((head, word)) = line.trim().strip_prefix("dcs_rom0[").and_then(|r| {
            let (a, w) = r.split_once("] = 15'h")?;
            Some((a.to_string(), w.trim_end_matches(';').to_string()))
        }) {
            n += 1;
            if n % 40 == 0 {
                let w = u32::from_str_radix(&word, 16).unwrap_or(0) ^ 0x1ff;
                t.push_str(&format!("        dcs_rom0[{head}] = 15'h{w:x};\n"));
                continue;
            }
        }
        t.push_str(line);
        t.push('\n');
    }
    out.push(("table words corrupted", t));
    out
}

#[test]
fn mutants_of_the_altitude_table_design_are_caught() {
    if !have("yosys") {
        return;
    }
    let d = hdl_gen::load(&root().join("models/uav_altitude.ctrln"), &limits()).expect("loads");
    let src = root().join("rtl/uav_altitude/verilog-table/dcs_uav_altitude_seq.v");
    let text = std::fs::read_to_string(&src).expect("rtl/ design");
    let dir = common::fresh_dir("equiv-table", "mutants");
    let ms = mutants(&text);
    assert_eq!(
        ms.len(),
        5,
        "every mutation applies to the checked-in design"
    );
    let files: Vec<PathBuf> = ms
        .iter()
        .enumerate()
        .map(|(i, (_, t))| {
            let sub = dir.join(format!("m{i}"));
            std::fs::create_dir_all(&sub).expect("dir");
            let f = sub.join("dcs_uav_altitude_seq.v");
            std::fs::write(&f, t).expect("write");
            f
        })
        .collect();
    let backs = equiv::read_back(&files);
    for ((what, _), back) in ms.iter().zip(backs) {
        let back = back.expect("yosys reads the mutant back");
        let r = equiv::check(&d, &back).expect("the check runs");
        assert!(
            !r.equivalent(),
            "mutant ({what}) passes the sequential check"
        );
    }
}
