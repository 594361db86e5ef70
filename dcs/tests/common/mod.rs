//! Helpers shared by the `dcs` integration tests: the binary, the repository root, scratch
//! files and the external-tool check. Each test file uses a subset of them.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// The `dcs` binary under test.
pub fn dcs() -> Command {
    Command::new(env!("CARGO_BIN_EXE_dcs"))
}

/// Run `dcs ARGS` to completion.
pub fn run(args: &[&str]) -> Output {
    dcs().args(args).output().expect("run dcs")
}

/// Standard output as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A path named `name` in this test binary's scratch directory (`dcs-TAG-PID`, created).
pub fn tmp(tag: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dcs-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("scratch dir");
    d.join(name)
}

/// A scratch file with the given contents (see [`tmp`]). The file is written under a
/// name of its own and renamed into place, so a test reading it never sees the half-written
/// file another test thread is writing with the same contents.
pub fn scratch(tag: &str, name: &str, contents: &[u8]) -> PathBuf {
    let p = tmp(tag, name);
    write_atomically(&p, contents);
    p
}

/// Writes `contents` to `path` through a temporary file and a rename.
pub fn write_atomically(path: &std::path::Path, contents: &[u8]) {
    static WRITES: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = WRITES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let part = path.with_extension(format!("part{n}"));
    std::fs::write(&part, contents).expect("write scratch file");
    std::fs::rename(&part, path).expect("rename scratch file");
}

/// A fresh, empty scratch directory `dcs-TAG-PID-NAME` (removed first if it exists).
pub fn fresh_dir(tag: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dcs-{tag}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch dir");
    d
}

/// Whether an external tool is on the PATH. With `DCS_REQUIRE_TOOLS` set (as `make test`
/// does) a missing tool fails the test; otherwise the caller skips.
pub fn have(tool: &str) -> bool {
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
