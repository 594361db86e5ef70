//! `make tables`: write the routing tables of the paper's Section 5 into the README.
//!
//! Usage: `route_tables [--readme README.md] [--shared ../shared/benchmarks] [--quick]
//! [--dcs-timeout SECONDS] [--only KEY,KEY]` (run from the repository root; `--only` writes
//! just those tables, e.g. `--only contested,contested_scaling`). `--quick` uses small settings and
//! does not fly; `--dcs-timeout` bounds each symbolic solve (default 120 s); `--root` is the
//! repository root (default: the README's folder), for writing a copy of the README elsewhere.

use sim::route::tables::{generate, TableConfig};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

fn main() -> ExitCode {
    let mut readme = PathBuf::from("README.md");
    let mut shared = Some(PathBuf::from("../shared/benchmarks"));
    let mut quick = false;
    let mut dcs_timeout: Option<u64> = None;
    let mut root_arg: Option<PathBuf> = None;
    let mut only: Option<Vec<String>> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--readme" => readme = args.next().map(PathBuf::from).unwrap_or(readme),
            "--shared" => shared = args.next().map(PathBuf::from),
            "--quick" => quick = true,
            "--dcs-timeout" => dcs_timeout = args.next().and_then(|t| t.parse().ok()),
            "--root" => root_arg = args.next().map(PathBuf::from),
            "--only" => {
                only = args
                    .next()
                    .map(|k| k.split(',').map(String::from).collect())
            }
            _ => {
                eprintln!("usage: route_tables [--readme README.md] [--shared DIR] [--quick]");
                return ExitCode::from(2);
            }
        }
    }
    let root = root_arg.unwrap_or_else(|| readme_root(&readme));
    let shared = shared.filter(|p| p.is_dir());
    if shared.is_none() {
        eprintln!("note: shared benchmarks not found; the optimality report stays empty");
    }
    let mut cfg = TableConfig::full(&root, shared);
    cfg.only = only;
    // A README copy outside the repository root (CI: out/) gets its plot beside it, so the
    // checked-in docs/img/ is only rewritten by a plain `make tables`.
    let beside = readme_root(&readme);
    if beside != root {
        cfg.plot = Some(beside.join("route_scaling.svg"));
    }
    if let Some(t) = dcs_timeout {
        cfg.dcs_timeout = Duration::from_secs(t);
    }
    if quick {
        cfg.runs = 3;
        cfg.grid = vec![(10, 5)];
        cfg.max_waypoints = 4;
        cfg.dcs_timeout = Duration::from_secs(5);
        cfg.fly = false;
        cfg.plot = None;
    }
    let run = || -> Result<(), Box<dyn std::error::Error>> {
        let tables = generate(&cfg)?;
        let text = std::fs::read_to_string(&readme)?;
        let out = tables.apply(&text)?;
        std::fs::write(&readme, out)?;
        for (k, body) in &tables.sections {
            println!("== {k}\n{body}");
        }
        Ok(())
    };
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}

/// The folder of the README (the repository root when it is `README.md`).
fn readme_root(readme: &std::path::Path) -> PathBuf {
    match readme.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}
