//! `dcs sim` and `dcs model` from the command line.

use std::path::PathBuf;

mod common;
use common::{dcs, root};

fn tmp(name: &str) -> PathBuf {
    common::tmp("sim-cli", name)
}

#[test]
fn sim_json_trace_and_plot() {
    let trace = tmp("d5.csv");
    let svg = tmp("d5.svg");
    let out = dcs()
        .arg("sim")
        .arg(root().join("scenarios/delivery5.toml"))
        .args(["--json", "--seed", "3", "--controller", "bdd", "--trace"])
        .arg(&trace)
        .arg("--plot")
        .arg(&svg)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let v: serde_json::Value = serde_json::from_str(text.trim()).unwrap();
    assert_eq!(v["mission_complete"], true);
    assert_eq!(v["safety_violations"], 0);
    assert!(v["path_length_m"]["total"].as_f64().unwrap() > 10.0);
    assert_eq!(v["path_length_m"]["per_uav"].as_array().unwrap().len(), 1);
    assert!(v["ticks"].as_u64().unwrap() > 0);
    assert_eq!(v["controller"], "bdd");
    assert!(v["ns_per_tick"].as_f64().unwrap() > 0.0);
    let csv = std::fs::read_to_string(&trace).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    for col in [
        "tick", "time", "uav", "x", "y", "z", "vx", "vy", "vz", "phi", "theta", "psi", "u1", "u2",
        "u3", "u4", "target", "carrying",
    ] {
        assert!(header.contains(&col), "missing column {col}");
    }
    assert!(csv.lines().count() > 10);
    let svg = std::fs::read_to_string(&svg).unwrap();
    assert!(svg.contains("<svg"));
}

#[test]
fn model_writes_a_parsable_mission_model() {
    let out_file = tmp("collab3.ctrln");
    let st = dcs()
        .arg("model")
        .arg(root().join("scenarios/collab3.toml"))
        .arg("-o")
        .arg(&out_file)
        .status()
        .unwrap();
    assert_eq!(st.code(), Some(0));
    let out = dcs().arg("synth").arg(&out_file).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("REALIZABLE"));
}

fn bad(name: &str, text: &str, expect: &str) {
    let f = tmp(name);
    std::fs::write(&f, text).unwrap();
    for cmd in ["sim", "model"] {
        let out = dcs().arg(cmd).arg(&f).output().unwrap();
        assert_eq!(out.status.code(), Some(1), "{cmd} {name}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(expect), "{cmd} {name}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn bad_scenarios_give_locations_and_exit_1() {
    let base = std::fs::read_to_string(root().join("scenarios/delivery5.toml")).unwrap();
    // Syntax error on line 3.
    bad(
        "syntax.toml",
        "name = \"x\"\n[arena]\nsize = [1.0, \n",
        "syntax.toml:",
    );
    // Unknown colour: the location of the colour string.
    let t = base.replacen(
        "color = \"blue\"\npos = [7.0, 2.0]",
        "color = \"purple\"\npos = [7.0, 2.0]",
        1,
    );
    let line = t.lines().position(|l| l.contains("purple")).unwrap() + 1;
    bad("colour.toml", &t, &format!("colour.toml:{line}:9"));
    // A box outside the arena.
    let t = base.replacen("pos = [14.0, 5.0]", "pos = [44.0, 5.0]", 1);
    let line = t.lines().position(|l| l.contains("44.0")).unwrap() + 1;
    bad("outside.toml", &t, &format!("outside.toml:{line}:7"));
    // Unknown key.
    bad(
        "key.toml",
        &base.replacen("levels = 2", "levls = 2", 1),
        "unknown field",
    );
    // Not UTF-8.
    bad("empty.toml", "", "empty.toml:1:1");
}

#[test]
fn a_mission_that_runs_but_fails_exits_4() {
    // Too little time to deliver anything: the run completes, the mission does not.
    let base = std::fs::read_to_string(root().join("scenarios/delivery5.toml")).unwrap();
    let t = base.replacen("max_time = 1500.0", "max_time = 20.0", 1);
    assert_ne!(t, base);
    let f = tmp("short.toml");
    std::fs::write(&f, t).unwrap();
    let out = dcs().arg("sim").arg(&f).arg("--json").output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(4),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_str(String::from_utf8_lossy(&out.stdout).trim()).unwrap();
    assert_eq!(v["mission_complete"], false);
    assert_eq!(v["safety_violations"], 0);
    assert_eq!(v["ticks"], 40);
}

#[test]
fn a_location_too_close_to_the_edge_exits_1() {
    let base = std::fs::read_to_string(root().join("scenarios/delivery5.toml")).unwrap();
    let t = base.replacen("pos = [4.0, 3.0]", "pos = [0.5, 3.0]", 1);
    let line = t.lines().position(|l| l.contains("[0.5, 3.0]")).unwrap() + 1;
    bad("edge.toml", &t, &format!("edge.toml:{line}:7"));
}
