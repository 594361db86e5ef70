//! `dcs sim --controller c|verilator`, `--lockstep` and `--vcd` from the command line.

#[cfg(feature = "cosim")]
use std::path::PathBuf;

mod common;
use common::{dcs, root};

#[cfg(feature = "cosim")]
fn tmp(name: &str) -> PathBuf {
    common::tmp("cosim-cli", name)
}

#[cfg(not(feature = "cosim"))]
#[test]
fn native_controllers_need_the_cosim_build() {
    for args in [
        &["--controller", "c"][..],
        &["--controller", "verilator"],
        &["--lockstep"],
    ] {
        let out = dcs()
            .arg("sim")
            .arg(root().join("scenarios/delivery5.toml"))
            .args(args)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        // miette wraps long messages (with a `│` gutter): compare the words only.
        let err = String::from_utf8_lossy(&out.stderr).replace('│', " ");
        let err = err.split_whitespace().collect::<Vec<_>>().join(" ");
        assert!(err.contains("built without"), "{err}");
        assert!(err.contains("make verilate"), "{err}");
    }
}

#[cfg(feature = "cosim")]
#[test]
fn verilator_in_the_loop_with_lockstep_and_a_waveform() {
    let vcd = tmp("d5.vcd");
    let out = dcs()
        .arg("sim")
        .arg(root().join("scenarios/delivery5.toml"))
        .args([
            "--json",
            "--seed",
            "2",
            "--controller",
            "verilator",
            "--lockstep",
            "--vcd",
        ])
        .arg(&vcd)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_str(String::from_utf8(out.stdout).unwrap().trim()).unwrap();
    assert_eq!(v["controller"], "verilator");
    assert_eq!(v["lockstep"], true);
    assert_eq!(v["lockstep_mismatches"], 0);
    assert!(v["lockstep_first_mismatch"].is_null());
    let per = v["ns_per_tick_by_implementation"].as_object().unwrap();
    for k in ["bdd", "c-comb", "c-seq", "verilator-comb", "verilator-seq"] {
        assert!(per[k].as_f64().unwrap() > 0.0, "{k}");
    }
    let text = std::fs::read_to_string(&vcd).unwrap();
    assert!(text.contains("$enddefinitions $end"));
    assert!(text.contains("$scope module mission $end"));
}

#[cfg(feature = "cosim")]
#[test]
fn a_scenario_that_is_not_built_in_is_refused_with_a_hint() {
    let text = std::fs::read_to_string(root().join("scenarios/delivery5.toml")).unwrap();
    let changed = text.replacen(
        "[[box]]",
        "[[box]]\ncolor = \"red\"\npos = [3.0, 3.0]\n\n[[box]]",
        1,
    );
    let f = tmp("changed.toml");
    std::fs::write(&f, changed).unwrap();
    let out = dcs()
        .arg("sim")
        .arg(&f)
        .args(["--controller", "c"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("is not built into this dcs"), "{err}");
    assert!(err.contains("make verilate"), "{err}");
}
