//! `hdlgen`'s resource limits from the command line.

use std::path::Path;
use std::process::Command;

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
