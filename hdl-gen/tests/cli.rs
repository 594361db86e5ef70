//! `hdlgen`'s resource limits from the command line.

use std::path::Path;
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};

fn hdlgen(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_hdlgen"))
        .args(args)
        .output()
        .expect("hdlgen runs")
}

#[test]
fn memory_budget_ends_the_run_with_exit_3() {
    if !Path::new("/proc/self/status").exists() {
        return; // the watchdog reads the resident set from /proc
    }
    let model = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/counter.ctrln");
    let out = std::env::temp_dir().join(format!("hdlgen-cli-{}", std::process::id()));
    let out = out.to_str().unwrap_or("hdlgen-cli");
    // Every process is larger than 1 MB: the watchdog fires at once.
    let o = hdlgen(&["--target", "c", model, "-o", out, "--max-memory", "1"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(err.contains("memory budget of 1 MB"), "{err}");
    // Off: the same run succeeds.
    let o = hdlgen(&["--target", "c", model, "-o", out, "--max-memory", "0"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let _ = std::fs::remove_dir_all(out);
}

/// The mux count `hdlgen` reports for `uav_mutex`'s comb Verilog with these extra options.
/// Each call writes into a folder of its own: the tests run in parallel threads of one
/// process, and a shared folder removed by one call under another made CI fail once.
fn mutex_muxes(extra: &[&str]) -> u64 {
    static CALLS: AtomicUsize = AtomicUsize::new(0);
    let model = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/uav_mutex.ctrln");
    let call = CALLS.fetch_add(1, Ordering::Relaxed);
    let out = std::env::temp_dir().join(format!("hdlgen-care-{}-{call}", std::process::id()));
    let mut args = vec!["--target", "verilog", model, "-o", out.to_str().unwrap()];
    args.extend(extra);
    let o = hdlgen(&args);
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let _ = std::fs::remove_dir_all(&out);
    let line = text
        .lines()
        .find(|l| l.contains(" muxes,"))
        .expect("summary line");
    line.split(": ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|n| n.parse().ok())
        .expect("mux count")
}

/// `--controller-care reachable` lowers the confined controller (fewer muxes than `total`,
/// the default); a value it does not know is a usage error (exit 2) naming the choices.
#[test]
fn controller_care_option_confines_the_controller() {
    let total = mutex_muxes(&[]);
    assert_eq!(mutex_muxes(&["--controller-care", "total"]), total);
    let reachable = mutex_muxes(&["--controller-care", "reachable"]);
    assert!(reachable < total, "{reachable} muxes, total {total}");
    let model = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/uav_mutex.ctrln");
    let o = hdlgen(&[
        "--target",
        "c",
        model,
        "-o",
        "x",
        "--controller-care",
        "some",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("total") && err.contains("reachable"), "{err}");
}

/// `--extraction`: `preferred` and `auto` (under its 50,000-node threshold) lower the
/// default controller of a model, `minimal` the care-set minimized one (fewer muxes); a
/// value it does not know is a usage error (exit 2) naming the choices.
#[test]
fn extraction_option_picks_the_controller() {
    let preferred = mutex_muxes(&[]);
    assert_eq!(mutex_muxes(&["--extraction", "preferred"]), preferred);
    assert_eq!(mutex_muxes(&["--extraction", "auto"]), preferred);
    let minimal = mutex_muxes(&["--extraction", "minimal"]);
    assert!(
        minimal < preferred,
        "{minimal} muxes, preferred {preferred}"
    );
    let model = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/uav_mutex.ctrln");
    let o = hdlgen(&["--target", "c", model, "-o", "x", "--extraction", "least"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("preferred") && err.contains("minimal") && err.contains("auto"),
        "{err}"
    );
}

/// `hdlgen … | head -0`: the reader is gone before hdlgen reports anything; the design is
/// still written and the exit status is 0, without a panic.
#[test]
fn closed_stdout_is_not_a_crash() {
    let model = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/counter.ctrln");
    let out = std::env::temp_dir().join(format!("hdlgen-pipe-{}", std::process::id()));
    let mut child = Command::new(env!("CARGO_BIN_EXE_hdlgen"))
        .args(["--target", "c", model, "-o", out.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn hdlgen");
    drop(child.stdout.take());
    let o = child.wait_with_output().expect("wait");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(out.join("dcs_counter_comb.c").exists());
    let _ = std::fs::remove_dir_all(&out);
}

/// `--verilog-lowering table`: written for a latched model with its lookahead controller;
/// exit status 1 and a message for a comb design, for a model whose state reads a control
/// (`counter`), and for a controller that is not a function of the prediction.
#[test]
fn table_lowering_contract() {
    let models = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/");
    let out = std::env::temp_dir().join(format!("hdlgen-cli-table-{}", std::process::id()));
    let out = out.to_str().unwrap_or("hdlgen-cli-table");
    let alt = format!("{models}uav_altitude.ctrln");
    let table = ["--target", "verilog", "--verilog-lowering", "table"];
    let run = |extra: &[&str], model: &str| {
        let mut args: Vec<&str> = table.to_vec();
        args.extend_from_slice(extra);
        args.extend_from_slice(&[model, "-o", out]);
        let o = hdlgen(&args);
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
        // miette wraps long messages behind `│`: compare them as one line.
        let flat: Vec<&str> = text
            .split(|c: char| c.is_whitespace() || c == '│')
            .filter(|w| !w.is_empty())
            .collect();
        (o.status.code(), flat.join(" "))
    };
    let (code, log) = run(&["--style", "seq", "--extraction", "lookahead"], &alt);
    assert_eq!(code, Some(0), "{log}");
    assert!(
        log.contains("table: 1 components, 12 address bits"),
        "{log}"
    );
    let (code, log) = run(&["--style", "comb", "--extraction", "lookahead"], &alt);
    assert_eq!(code, Some(1), "{log}");
    assert!(log.contains("needs --style seq"), "{log}");
    let (code, log) = run(&["--style", "seq"], &format!("{models}counter.ctrln"));
    assert_eq!(code, Some(1), "{log}");
    assert!(log.contains("reads controllable `flip`"), "{log}");
    // The preferred-value controller reads the current state, not only the prediction.
    let (code, log) = run(&["--style", "seq"], &alt);
    assert_eq!(code, Some(1), "{log}");
    assert!(
        log.contains("not a function of the predicted state")
            && log.contains("--extraction lookahead"),
        "{log}"
    );
    let _ = std::fs::remove_dir_all(out);
}
