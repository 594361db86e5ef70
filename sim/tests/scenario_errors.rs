//! Snapshot tests of the scenario checks' messages: each case edits a shipped scenario so
//! that one geometric rule breaks, and the rendered diagnostic must equal
//! `tests/snapshots/<case>.txt` (run with `UPDATE_SNAPSHOTS=1` to rewrite them).

use std::path::Path;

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

fn base(name: &str) -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../scenarios/{name}.toml"));
    std::fs::read_to_string(p).expect("shipped scenario")
}

/// `(case, scenario, from, to, expected line of the error)`.
const CASES: &[(&str, &str, &str, &str, &str)] = &[
    (
        "edge_margin",
        "delivery5",
        "pos = [4.0, 3.0]",
        "pos = [0.5, 3.0]",
        "[0.5, 3.0]",
    ),
    (
        "layers_too_close",
        "collab3",
        "altitude = 5.75",
        "altitude = 4.0",
        "altitude = 4.0",
    ),
    (
        "too_many_uavs",
        "collab3",
        "ceiling = 12.0",
        "ceiling = 9.6",
        "",
    ),
    (
        "layer_near_ceiling",
        "delivery5",
        "altitude = 4.0",
        "altitude = 9.5",
        "altitude = 9.5",
    ),
    (
        "layer_near_ground",
        "delivery5",
        "altitude = 4.0",
        "altitude = 1.0",
        "altitude = 1.0",
    ),
    (
        "pads_too_close",
        "collab3",
        "start = [8.0, 2.5]",
        "start = [7.5, 2.5]",
        "[7.5, 2.5]",
    ),
    (
        "waypoint_edge",
        "vrp10",
        "[37.0, 22.0]",
        "[39.5, 22.0]",
        "[39.5, 22.0]",
    ),
    (
        "no_separation",
        "collab3",
        "separation = 1.0",
        "separation = 0.0",
        "",
    ),
];

#[test]
fn scenario_checks_have_stable_diagnostics() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/snapshots");
    let update = std::env::var_os("UPDATE_SNAPSHOTS").is_some_and(|v| v == "1");
    let mut failures = Vec::new();
    for (case, scenario, from, to, at) in CASES {
        let text = base(scenario);
        assert!(text.contains(from), "{case}: `{from}` not in {scenario}");
        let text = text.replacen(from, to, 1);
        let file = format!("{case}.toml");
        let err = match sim::parse_scenario(&file, &text) {
            Ok(_) => {
                failures.push(format!("{case}: accepted"));
                continue;
            }
            Err(e) => e,
        };
        let first = err.to_string();
        // The error points at the edited line.
        if !at.is_empty() {
            let line = text.lines().position(|l| l.contains(at)).map(|i| i + 1);
            let want = line.map(|l| format!("{file}:{l}:"));
            if !want.as_ref().is_some_and(|w| first.starts_with(w.as_str())) {
                failures.push(format!("{case}: expected {want:?}, got {first}"));
            }
        }
        let got = format!("{first}\n\n{}", render(&err));
        let snap = dir.join(format!("{case}.txt"));
        if update {
            if let Err(e) = std::fs::write(&snap, &got) {
                failures.push(format!("{}: {e}", snap.display()));
            }
            continue;
        }
        match std::fs::read_to_string(&snap) {
            Ok(want) if want == got => {}
            Ok(want) => failures.push(format!(
                "{case}: snapshot differs\n--- want\n{want}\n--- got\n{got}"
            )),
            Err(_) => failures.push(format!(
                "{case}: no snapshot (run with UPDATE_SNAPSHOTS=1)\n{got}"
            )),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

#[test]
fn shipped_scenarios_pass_the_checks() {
    for name in ["delivery5", "collab3", "vrp10"] {
        let text = base(name);
        if let Err(e) = sim::parse_scenario(name, &text) {
            panic!("{name}: {}", render(&e));
        }
    }
}
