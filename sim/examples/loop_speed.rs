//! Closed-loop speed without criterion, for profiling (`valgrind --tool=callgrind
//! --toggle-collect='*simulate*'`) and CPU-time measurements on a loaded machine
//! (CPU time from /proc/thread-self/schedstat): `loop_speed SCENARIO [small-angle|nonlinear] [RUNS]`
//! synthesizes once, flies the mission RUNS times and prints ticks and wall ns per tick.

use sim::{parse_scenario, simulate, Controllers, Dynamics, SimOptions};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map(String::as_str).unwrap_or("delivery5");
    let path = format!("{}/../scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path)?;
    let mut sc = parse_scenario(&path, &text)?;
    if let Some(d) = args.get(2) {
        sc.dynamics = if d == "small-angle" {
            Dynamics::SmallAngle
        } else {
            Dynamics::Nonlinear
        };
    }
    let runs: u64 = args.get(3).and_then(|r| r.parse().ok()).unwrap_or(20);
    let mut ctl = Controllers::new(&sc)?;
    let cpu0 = cpu_ns();
    let t = Instant::now();
    let mut ticks = 0;
    let mut ctl_ns = 0.0;
    for seed in 0..runs {
        let opt = SimOptions {
            seed,
            ..SimOptions::default()
        };
        let r = simulate(&sc, &mut ctl, &opt, &mut |_| {});
        ticks += r.ticks;
        ctl_ns += r.ns_per_tick * r.ticks as f64;
    }
    let wall = t.elapsed().as_nanos() as f64;
    let cpu = cpu_ns()
        .zip(cpu0)
        .map(|(a, b)| (a - b) as f64 / ticks as f64);
    println!(
        "{name} {:?}: {ticks} ticks, {:.0} ns/tick on the CPU ({:.0} wall), controller {:.0} ns/tick (wall), synthesis {:.2} s",
        sc.dynamics,
        cpu.unwrap_or(f64::NAN),
        wall / ticks as f64,
        ctl_ns / ticks as f64,
        ctl.synthesis_s
    );
    Ok(())
}

/// This thread's time on the CPU (ns), from Linux's schedstat; `None` elsewhere.
fn cpu_ns() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    text.split_whitespace().next()?.parse().ok()
}
