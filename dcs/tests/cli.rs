//! The command-line contract of `dcs` (scripts depend on it): first line of `synth`, exit
//! statuses, JSON report, controller file round trip, errors with `file:line:col`.

use std::path::PathBuf;

mod common;
use common::{run as dcs, stderr, stdout};

/// A scratch file with the given name and contents.
fn scratch(name: &str, contents: &[u8]) -> PathBuf {
    common::scratch("cli", name, contents)
}

/// `x' = controllable_c AND u`, error = x: the controller keeps x low.
const GOOD_AAG: &str =
    "aag 4 2 1 1 1\n2\n4\n6 8\n6\n8 2 4\ni0 u\ni1 controllable_c\nl0 x\no0 err\n";
/// `x' = u`, error = x: the environment raises x.
const BAD_AAG: &str = "aag 3 2 1 1 0\n2\n4\n6 2\n6\ni0 u\ni1 controllable_c\nl0 x\no0 err\n";

#[test]
fn synth_first_line_and_exit_status() {
    let good = scratch("good.aag", GOOD_AAG.as_bytes());
    let o = dcs(&["synth", good.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(stdout(&o).lines().next(), Some("REALIZABLE"));

    let bad = scratch("bad.aag", BAD_AAG.as_bytes());
    let o = dcs(&["synth", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(20));
    let out = stdout(&o);
    assert_eq!(out.lines().next(), Some("UNREALIZABLE"));
    assert!(out.contains("counter-strategy"), "{out}");
}

#[test]
fn synth_json_report() {
    let good = scratch("good2.aag", GOOD_AAG.as_bytes());
    let o = dcs(&["synth", good.to_str().unwrap(), "--json"]);
    let out = stdout(&o);
    let mut lines = out.lines();
    assert_eq!(lines.next(), Some("REALIZABLE"));
    let v: serde_json::Value = serde_json::from_str(lines.next().unwrap()).expect("json");
    assert_eq!(v["verdict"], "realizable");
    assert_eq!(v["winning_states"], 1.0);
    assert!(v["seconds"]["total"].as_f64().is_some());
    assert!(v["bdd"]["peak_nodes"].as_u64().is_some());
}

#[test]
fn controller_file_round_trip_verify_and_run() {
    let good = scratch("good3.aag", GOOD_AAG.as_bytes());
    let json = scratch("good3.json", b"");
    let o = dcs(&[
        "synth",
        good.to_str().unwrap(),
        "-o",
        json.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0));
    let o = dcs(&["verify", json.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
    let o = dcs(&[
        "verify",
        good.to_str().unwrap(),
        "--controller",
        json.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
    // A controller made for another model is refused with a location.
    let bad = scratch("bad3.aag", BAD_AAG.as_bytes());
    let o = dcs(&[
        "verify",
        bad.to_str().unwrap(),
        "--controller",
        json.to_str().unwrap(),
    ]);
    assert_ne!(o.status.code(), Some(0));
    // Run: three ticks of inputs.
    let csv = scratch("in.csv", b"u\n1\n0\n1\n");
    let o = dcs(&[
        "run",
        good.to_str().unwrap(),
        "--inputs",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    let rows: Vec<&str> = out.lines().collect();
    assert_eq!(rows[0], "tick,x,u,controllable_c,safe");
    assert_eq!(rows.len(), 4);
    assert!(rows[1..].iter().all(|r| r.ends_with(",true")), "{out}");
}

#[test]
fn verify_fails_on_a_corrupted_controller() {
    let good = scratch("good4.aag", GOOD_AAG.as_bytes());
    let json = scratch("good4.json", b"");
    dcs(&[
        "synth",
        good.to_str().unwrap(),
        "-o",
        json.to_str().unwrap(),
    ]);
    // Replace the controller function by the constant true: c = 1 lets u raise x.
    let text = std::fs::read_to_string(&json).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["controls"][0]["func"] = serde_json::json!("True");
    let mutant = scratch("mutant4.json", v.to_string().as_bytes());
    let o = dcs(&["verify", mutant.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stdout(&o));
    assert!(stdout(&o).contains("violated: invariant"), "{}", stdout(&o));
}

#[test]
fn bad_input_has_location_and_exit_1() {
    let trunc = scratch("trunc.aag", b"aag 4 2 1 1 1\n2\n4\n");
    let o = dcs(&["synth", trunc.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(err.contains("trunc.aag:"), "{err}");
    let csv = scratch("bad.csv", b"u\n7\n");
    let good = scratch("good5.aag", GOOD_AAG.as_bytes());
    let o = dcs(&[
        "run",
        good.to_str().unwrap(),
        "--inputs",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("bad.csv:2:1"), "{}", stderr(&o));
    let o = dcs(&["synth", "/nonexistent/x.aag"]);
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn usage_errors_exit_2_and_limits_exit_3() {
    let o = dcs(&["synth"]);
    assert_eq!(o.status.code(), Some(2));
    let good = scratch("good6.aag", GOOD_AAG.as_bytes());
    let o = dcs(&["synth", good.to_str().unwrap(), "--max-nodes", "1"]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("node limit"), "{}", stderr(&o));
    if std::path::Path::new("/proc/self/status").exists() {
        // Every process is larger than 1 MB: the memory watchdog fires at once.
        let o = dcs(&["synth", good.to_str().unwrap(), "--max-memory", "1"]);
        assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
        assert!(
            stderr(&o).contains("memory budget of 1 MB"),
            "{}",
            stderr(&o)
        );
        let o = dcs(&["synth", good.to_str().unwrap(), "--max-memory", "0"]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    }
}

#[test]
fn stats_trace_and_early_stop() {
    let bad = scratch("bad-early.aag", BAD_AAG.as_bytes());
    let bad = bad.to_str().unwrap();
    for engine in ["biodivine", "oxidd"] {
        let o = dcs(&["synth", bad, "--json", "--stats", "--engine", engine]);
        assert_eq!(o.status.code(), Some(20), "{}", stderr(&o));
        let err = stderr(&o);
        assert!(err.contains("stats:") && err.contains(" game: "), "{err}");
        assert!(err.contains(" safety 1: "), "{err}");
        let out = stdout(&o);
        assert_eq!(out.lines().next(), Some("UNREALIZABLE"));
        let v: serde_json::Value =
            serde_json::from_str(out.lines().nth(1).unwrap_or("")).expect("json");
        assert_eq!(v["stopped_early"], true, "{out}");
        assert!(v["counter_trace"]["steps"].as_array().is_some(), "{out}");
        // The full fixpoint gives the same verdict.
        let o = dcs(&[
            "synth",
            bad,
            "--json",
            "--full-fixpoint",
            "--engine",
            engine,
        ]);
        assert_eq!(o.status.code(), Some(20), "{}", stderr(&o));
        let out = stdout(&o);
        let v: serde_json::Value =
            serde_json::from_str(out.lines().nth(1).unwrap_or("")).expect("json");
        assert_eq!(v["stopped_early"], false, "{out}");
    }
}

#[test]
fn closed_stdout_is_not_a_crash() {
    // `dcs synth x | head -0`: the reader is gone before dcs writes anything.
    let good = scratch("good7.aag", GOOD_AAG.as_bytes());
    let mut child = common::dcs()
        .args(["synth", good.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn dcs");
    drop(child.stdout.take());
    let out = child.wait_with_output().expect("wait");
    assert_eq!(out.status.code(), Some(0));
    assert!(!stderr(&out).contains("panicked"), "{}", stderr(&out));
}

#[test]
fn both_engines_agree_and_exchange_controllers() {
    let root = common::root();
    let models = [
        root.join("models/counter.ctrln"),
        root.join("models/uav_mutex.ctrln"),
        scratch("good4.aag", GOOD_AAG.as_bytes()),
        scratch("bad4.aag", BAD_AAG.as_bytes()),
    ];
    for m in &models {
        let m = m.to_str().unwrap();
        let mut reports = Vec::new();
        for engine in ["biodivine", "oxidd"] {
            let o = dcs(&["synth", m, "--json", "--engine", engine]);
            let out = stdout(&o);
            let v: serde_json::Value =
                serde_json::from_str(out.lines().nth(1).unwrap_or("")).expect("json");
            assert_eq!(v["engine"], engine);
            reports.push((o.status.code(), v));
        }
        assert_eq!(reports[0].0, reports[1].0, "{m}: exit statuses differ");
        for key in ["verdict", "winning_states"] {
            assert_eq!(reports[0].1[key], reports[1].1[key], "{m}: {key} differs");
        }
        if reports[0].0 != Some(0) {
            continue;
        }
        // A controller written by one engine verifies under the other.
        for (a, b) in [("oxidd", "biodivine"), ("biodivine", "oxidd")] {
            let json = scratch(&format!("x-{a}.json"), b"");
            let o = dcs(&["synth", m, "--engine", a, "-o", json.to_str().unwrap()]);
            assert_eq!(o.status.code(), Some(0));
            let o = dcs(&[
                "verify",
                m,
                "--engine",
                b,
                "--controller",
                json.to_str().unwrap(),
            ]);
            assert_eq!(o.status.code(), Some(0), "{m} {a}->{b}: {}", stdout(&o));
        }
    }
}

/// `--extraction lookahead`: a latched model gets a controller that verifies; a model whose
/// state reads a control, and one whose predictions leave no common move, get exit status 1
/// and a message naming the bit or the prediction.
#[test]
fn lookahead_extraction_contract() {
    let ok = scratch(
        "latched.ctrln",
        b"!state x : int[0..3]; q : int[0..1];\n!input e : bool;\n\
          !controllable k : int[0..1] = 0;\n\
          !transition x := min(max(x + q - (if e and x = 2 then 1 else 0), 0), 3); q := k;\n\
          !initial x = 0; q = 0;\n!invariant x != 3;\n!attractive x = 2;\n",
    );
    let json = scratch("latched.json", b"");
    let o = dcs(&[
        "synth",
        ok.to_str().unwrap(),
        "--extraction",
        "lookahead",
        "-o",
        json.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = dcs(&[
        "verify",
        ok.to_str().unwrap(),
        "--controller",
        json.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));

    let counter = common::root().join("models/counter.ctrln");
    let o = dcs(&[
        "synth",
        counter.to_str().unwrap(),
        "--extraction",
        "lookahead",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("reads controllable bit") && err.contains("`flip`"),
        "{err}"
    );

    let stuck = scratch(
        "stuck.ctrln",
        b"!state x : int[0..2]; q : int[0..1];\n!input e : int[0..1];\n\
          !controllable k : int[0..1] = 0;\n!transition x := 0; q := k;\n\
          !initial x = 1; q = 0;\n!invariant x != 1 or k = 0; x != 2 or k = 1;\n",
    );
    let o = dcs(&[
        "synth",
        stuck.to_str().unwrap(),
        "--extraction",
        "lookahead",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("no move is allowed from every state predicting") && err.contains("x' ="),
        "{err}"
    );
}
