//! `dcs route` from the command line: the first line, the JSON report, reproducible
//! seeds, the fleet flag, bad files (`file:line:col`, exit 1) and the dcs error path.

use std::process::Output;

mod common;
use common::root;

fn dcs(args: &[&str]) -> Output {
    common::dcs()
        .arg("route")
        .args(args)
        .output()
        .expect("run dcs")
}

fn tmp(name: &str, text: &str) -> String {
    common::scratch("route-cli", name, text.as_bytes())
        .display()
        .to_string()
}

const SMALL: &str = "NAME : s-k2\nTYPE : CVRP\nDIMENSION : 5\nEDGE_WEIGHT_TYPE : EUC_2D\nCAPACITY : 10\nNODE_COORD_SECTION\n1 0 0\n2 3 4\n3 6 8\n4 0 5\n5 -3 -4\nDEMAND_SECTION\n1 0\n2 6\n3 3\n4 3\n5 4\nDEPOT_SECTION\n1\n-1\nEOF\n";

#[test]
fn first_line_routes_and_json() {
    let f = tmp("s.vrp", SMALL);
    for m in ["random", "left-to-right", "ga", "aco"] {
        let out = dcs(&[&f, "--method", m, "--seed", "4", "--json"]);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{m}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8(out.stdout).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        let len: i64 = lines[0].strip_prefix("length: ").unwrap().parse().unwrap();
        assert!(lines[1].starts_with("route 1: 1 "), "{m}: {text}");
        let v: serde_json::Value = serde_json::from_str(lines.last().unwrap()).unwrap();
        assert_eq!(v["length"].as_f64().unwrap() as i64, len);
        assert_eq!(v["method"], m);
        assert!(v["time_s"].as_f64().unwrap() >= 0.0);
        assert!(v["routes"].as_array().unwrap().len() <= 2);
    }
}

#[test]
fn scenarios_in_metres() {
    let f = root().join("scenarios/delivery5.toml");
    let out = dcs(&[f.to_str().unwrap(), "--method", "left-to-right"]);
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    let l = lines.next().unwrap();
    assert!(l.starts_with("length: ") && l.contains('.'), "{l}");
    assert_eq!(
        lines.next(),
        Some("route 1: H red blue yellow white black H")
    );
}

#[test]
fn seeded_runs_are_reproducible() {
    let f = root().join("scenarios/vrp10.toml");
    let f = f.to_str().unwrap();
    for m in ["ga", "aco", "random"] {
        let a = dcs(&[
            f,
            "--method",
            m,
            "--seed",
            "7",
            "--population",
            "10",
            "--iterations",
            "50",
        ]);
        let b = dcs(&[
            f,
            "--method",
            m,
            "--seed",
            "7",
            "--population",
            "10",
            "--iterations",
            "50",
        ]);
        assert_eq!(a.status.code(), Some(0));
        assert_eq!(a.stdout, b.stdout, "{m}");
    }
}

#[test]
fn vehicles_fix_the_fleet() {
    let f = tmp("v.vrp", SMALL);
    // Demands 16 on capacity 10: one vehicle cannot, two can.
    let out = dcs(&[&f, "--method", "ga", "--vehicles", "1"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no feasible routes"));
    let out = dcs(&[&f, "--method", "ga", "--vehicles", "3"]);
    assert_eq!(out.status.code(), Some(0));
    let out = dcs(&[&f, "--method", "ga", "--vehicles", "0"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn bad_files_have_locations() {
    let f = tmp("bad.tsp", "NAME: t\nTYPE: TSP\nDIMENSION: 3\nEDGE_WEIGHT_TYPE: EUC_2D\nNODE_COORD_SECTION\n1 0 0\n2 3 oops\n3 1 1\nEOF\n");
    let out = dcs(&[&f, "--method", "ga"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stdout.is_empty());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.tsp:7:5"), "{err}");
    let out = dcs(&["/nonexistent/x.tsp", "--method", "ga"]);
    assert_eq!(out.status.code(), Some(1));
}

#[test]
fn dcs_method_error_path() {
    let f = tmp("d.vrp", SMALL);
    let out = dcs(&[&f, "--method", "dcs", "--timeout", "60"]);
    match out.status.code() {
        // The stub (before the optimal-control merge).
        Some(1) => assert!(String::from_utf8_lossy(&out.stderr).contains("dcs")),
        Some(0) => {
            let text = String::from_utf8(out.stdout).unwrap();
            assert!(text.starts_with("length: "));
        }
        c => panic!("exit {c:?}"),
    }
}
