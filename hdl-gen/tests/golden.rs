//! Golden-file tests: every backend's output for two small models (HDL `comb` also with
//! registered outputs, in `<target>-registered/`) and the AIGER controlled system of a model
//! with several initial states are compared with `tests/golden/`; the C also with
//! `--c-lowering table`, in `c-table/`, and `--c-lowering composed`, in `c-composed/`, and the
//! Verilog with `--verilog-lowering composed`, in `verilog-composed/`. Regenerate with
//! `UPDATE_SNAPSHOTS=1 cargo test -p dcs-hdl-gen --test golden`.

use hdl_gen::{generate_opts, load, CLowering, GenOptions, Limits, Style, Target, VerilogLowering};
use std::path::Path;

fn check(model: &str, only_aiger: bool) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let path = root.join(model);
    let design = load(&path, &Limits::default()).expect("model loads");
    let update = std::env::var_os("UPDATE_SNAPSHOTS").is_some();
    let mut failures = Vec::new();
    for target in [
        Target::Verilog,
        Target::Vhdl,
        Target::C,
        Target::Rust,
        Target::Aiger,
    ] {
        // (style, registered outputs, C lowering, Verilog lowering, folder suffix)
        let (cm, vm, vc) = (
            CLowering::Muxes,
            VerilogLowering::Muxes,
            VerilogLowering::Composed,
        );
        for (style, registered, c_lowering, verilog_lowering, suffix) in [
            (Style::Comb, false, cm, vm, ""),
            (Style::Seq, false, cm, vm, ""),
            (Style::Comb, true, cm, vm, "-registered"),
            (Style::Comb, false, CLowering::Table, vm, "-table"),
            (Style::Seq, false, CLowering::Table, vm, "-table"),
            (Style::Comb, false, CLowering::Composed, vm, "-composed"),
            (Style::Seq, false, CLowering::Composed, vm, "-composed"),
            (Style::Comb, false, cm, vc, "-composed"),
            (Style::Seq, false, cm, vc, "-composed"),
        ] {
            let hdl = matches!(target, Target::Verilog | Target::Vhdl);
            if (target == Target::Aiger && style == Style::Comb)
                || (registered && !hdl)
                || (only_aiger && target != Target::Aiger)
                || (c_lowering != CLowering::Muxes && target != Target::C)
                || (verilog_lowering != vm && target != Target::Verilog)
            {
                continue;
            }
            let opts = GenOptions {
                register_outputs: registered,
                c_lowering,
                verilog_lowering,
                ..GenOptions::default()
            };
            let out = generate_opts(&design, target, style, false, &opts).expect("generates");
            for f in &out.files {
                // The AIGER comment names the input path, which differs between machines.
                let text = f.text.replace(&path.display().to_string(), model);
                // One folder per target: the port maps of different targets share a name.
                let dir = root
                    .join("tests/golden")
                    .join(format!("{target:?}{suffix}").to_lowercase());
                let golden = dir.join(&f.name);
                if update {
                    std::fs::create_dir_all(&dir).expect("golden dir");
                    std::fs::write(&golden, &text).expect("write golden");
                    continue;
                }
                match std::fs::read_to_string(&golden) {
                    Ok(g) if g == text => {}
                    Ok(_) => failures.push(format!("{} differs", golden.display())),
                    Err(_) => failures.push(format!("{} is missing", golden.display())),
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{}\n(regenerate with UPDATE_SNAPSHOTS=1 after a deliberate change)",
        failures.join("\n")
    );
}

#[test]
fn golden_counter() {
    check("../models/counter.ctrln", false);
}

#[test]
fn golden_multi_init_aiger() {
    check("tests/models/multi_init.ctrln", true);
}

#[test]
fn golden_reserved_names() {
    check("tests/models/reserved.ctrln", false);
}
