//! Snapshot tests of `.ctrln` error messages: every file in `tests/bad/` must be rejected
//! with exactly the diagnostic stored in `tests/snapshots/errors/<name>.txt`.
//! Run with `UPDATE_SNAPSHOTS=1` to (re)write the snapshots.

use std::path::{Path, PathBuf};

fn render(e: &synth::Error) -> String {
    let mut out = String::new();
    let handler =
        miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
            .with_width(100);
    if let Err(err) = handler.render_report(&mut out, e) {
        out = format!("<render failed: {err}>");
    }
    out
}

#[test]
fn bad_models_have_stable_diagnostics() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests");
    let update = std::env::var_os("UPDATE_SNAPSHOTS").is_some_and(|v| v == "1");
    let mut files: Vec<PathBuf> = std::fs::read_dir(root.join("bad"))
        .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    files.retain(|p| p.extension().is_some_and(|x| x == "ctrln"));
    files.sort();
    assert!(files.len() >= 20, "expected the bad/*.ctrln corpus");
    let mut failures = Vec::new();
    for path in &files {
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let name = format!("{stem}.ctrln");
        let bytes = std::fs::read(path).unwrap_or_default();
        let err = match synth::parse_model_bytes(&name, &bytes) {
            Ok(_) => {
                failures.push(format!("{name}: accepted"));
                continue;
            }
            Err(e) => e,
        };
        let first = err.to_string();
        let loc_ok = first
            .strip_prefix(&format!("{name}:"))
            .and_then(|rest| rest.split_once(':'))
            .is_some_and(|(line, rest)| {
                line.parse::<usize>().is_ok()
                    && rest
                        .split_once(':')
                        .is_some_and(|(col, _)| col.parse::<usize>().is_ok())
            });
        if !loc_ok {
            failures.push(format!("{name}: message lacks file:line:col: {first}"));
        }
        let text = format!("{first}\n\n{}", render(&err));
        let snap = root.join("snapshots/errors").join(format!("{stem}.txt"));
        if update {
            if let Err(e) = std::fs::write(&snap, &text) {
                failures.push(format!("{}: {e}", snap.display()));
            }
            continue;
        }
        match std::fs::read_to_string(&snap) {
            Ok(want) if want == text => {}
            Ok(want) => failures.push(format!(
                "{name}: diagnostic changed\n--- want\n{want}\n--- got\n{text}"
            )),
            Err(_) => failures.push(format!("{name}: no snapshot (run with UPDATE_SNAPSHOTS=1)")),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
