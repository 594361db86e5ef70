//! Writes the latency size sweep's models (`cosim::sweep_model(k)` for every k of
//! `cosim::SWEEP`) as `DIR/counters{k}.ctrln`, the names the latency bench gives them, so that
//! `scripts/bench_c.py` can time their generated C directly (`make bench-cosim`).
//!
//! ```text
//! target/release/examples/sweep_models out/bench-c-models
//! ```

use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let Some(dir) = std::env::args_os().nth(1).map(PathBuf::from) else {
        eprintln!("usage: sweep_models DIR");
        return ExitCode::FAILURE;
    };
    let write = || -> std::io::Result<()> {
        std::fs::create_dir_all(&dir)?;
        for k in cosim::SWEEP {
            let path = dir.join(format!("counters{k}.ctrln"));
            std::fs::write(&path, cosim::sweep_model(k))?;
            // A closed stdout is not an error: the files are written.
            let _ = writeln!(std::io::stdout().lock(), "wrote {}", path.display());
        }
        Ok(())
    };
    match write() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("sweep_models: {}: {e}", dir.display());
            ExitCode::FAILURE
        }
    }
}
