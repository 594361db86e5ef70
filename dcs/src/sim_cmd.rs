//! `dcs sim` (closed-loop simulation of a scenario) and `dcs model` (the generated
//! mission model of a scenario).

use crate::input;
use cosim::{Choice, CosimError, Setup};
use indicatif::{ProgressBar, ProgressStyle};
use sim::{parse_scenario, plot, simulate, Scenario, SimError, SimOptions};
use std::io::{IsTerminal, Write};
use std::path::Path;

/// Exit status when the run finished but the mission failed or safety was violated.
pub const EXIT_SIM_FAILED: u8 = 4;

fn load(path: &Path) -> Result<Scenario, SimError> {
    let bytes = input::read(path)?;
    let name = path.display().to_string();
    let text = match String::from_utf8(bytes) {
        Ok(t) => t,
        Err(e) => {
            let at = e.utf8_error().valid_up_to();
            let text = String::from_utf8_lossy(e.as_bytes()).into_owned();
            let src = synth::Source::new(name, text);
            return Err(src
                .error(synth::Span::new(at, 1), "the scenario is not UTF-8", "here")
                .into());
        }
    };
    Ok(parse_scenario(&name, &text)?)
}

fn io_err(path: &Path, source: std::io::Error) -> SimError {
    SimError::Synth(synth::Error::Io {
        path: path.display().to_string(),
        source,
    })
}

/// Run `dcs model SCENARIO [-o out.ctrln]`.
pub fn model(file: &Path, output: Option<&Path>, axis: bool) -> Result<u8, SimError> {
    let sc = load(file)?;
    let text = if axis {
        sim::axis_spec(&sc).model_text()
    } else {
        sim::mission_model(&sc)
    };
    match output {
        Some(p) => std::fs::write(p, text).map_err(|e| io_err(p, e))?,
        None => print!("{text}"),
    }
    Ok(0)
}

/// The options of `dcs sim`.
pub struct SimArgs<'a> {
    /// Scenario file.
    pub file: &'a Path,
    /// Trace CSV output.
    pub trace: Option<&'a Path>,
    /// Plot output (SVG, or PNG by extension).
    pub plot: Option<&'a Path>,
    /// Print one JSON object.
    pub json: bool,
    /// Wind seed.
    pub seed: u64,
    /// The implementation in the loop.
    pub controller: Choice,
    /// Run every implementation in lockstep.
    pub lockstep: bool,
    /// Waveform output.
    pub vcd: Option<&'a Path>,
}

/// Run `dcs sim`.
pub fn run(a: &SimArgs<'_>) -> Result<u8, CosimError> {
    let sc = load(a.file)?;
    let setup = Setup {
        controller: a.controller,
        lockstep: a.lockstep,
        vcd: a.vcd.is_some(),
    };
    let (mut ctl, session) = cosim::controllers(&sc, &a.file.display().to_string(), &setup)?;
    let bar = if std::io::stderr().is_terminal() {
        let b = ProgressBar::new(sc.max_time.ceil() as u64);
        if let Ok(style) =
            ProgressStyle::with_template("{spinner} simulated {pos}/{len} s {wide_bar} {elapsed}")
        {
            b.set_style(style);
        }
        Some(b)
    } else {
        None
    };
    let opt = SimOptions {
        seed: a.seed,
        trace: a.trace.is_some() || a.plot.is_some(),
        ..SimOptions::default()
    };
    let res = simulate(&sc, &mut ctl, &opt, &mut |t| {
        if let Some(b) = &bar {
            b.set_position(t as u64);
        }
    });
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if let Some(p) = a.trace {
        let mut out = String::from(
            "tick,time,uav,x,y,z,vx,vy,vz,phi,theta,psi,u1,u2,u3,u4,target,carrying,kx,ky,kz,ref_x,ref_y,ref_z\n",
        );
        for r in &res.trace {
            out.push_str(&format!(
                "{},{:.3},{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{},{},{},{},{},{:.4},{:.4},{:.4}\n",
                r.tick, r.time, r.uav, r.x, r.y, r.z, r.vx, r.vy, r.vz, r.phi, r.theta, r.psi,
                r.u1, r.u2, r.u3, r.u4, r.target, r.carrying, r.k[0], r.k[1], r.k[2],
                r.reference[0], r.reference[1], r.reference[2]
            ));
        }
        std::fs::write(p, out).map_err(|e| io_err(p, e))?;
    }
    if let Some(p) = a.plot {
        plot(&sc, &res, p)?;
    }
    if let (Some(p), Some(text)) = (a.vcd, session.vcd_text()) {
        std::fs::write(p, text).map_err(|e| io_err(p, e))?;
    }
    let log = session.log();
    let ticks = res.ticks.max(1) as f64;
    let mut per_impl = serde_json::Map::new();
    if a.lockstep {
        for (k, ns) in &log.ns {
            per_impl.insert(k.clone(), serde_json::json!(ns / ticks));
        }
    } else {
        per_impl.insert(
            a.controller.as_str().to_string(),
            serde_json::json!(res.ns_per_tick),
        );
    }
    if let Some(m) = &log.first {
        eprintln!("{m}");
    }
    let mut stdout = std::io::stdout().lock();
    let w = if a.json {
        let v = serde_json::json!({
            "scenario": res.scenario,
            "mission_complete": res.mission_complete,
            "safety_violations": res.safety_violations,
            "violations": res.violations,
            "abstraction_misses": res.abstraction_misses,
            "retarget_refusals": res.retarget_refusals,
            "path_length_m": { "total": res.path_length_m, "per_uav": res.path_length_per_uav_m },
            "ticks": res.ticks,
            "sim_time_s": res.sim_time_s,
            "controller": a.controller.as_str(),
            "implementations": session.implementations,
            "ns_per_tick": res.ns_per_tick,
            "lockstep": a.lockstep,
            "lockstep_mismatches": log.mismatches,
            "lockstep_first_mismatch": log.first,
            "ns_per_tick_by_implementation": per_impl,
            "synthesis_s": ctl.synthesis_s,
            "deliveries": res.deliveries,
            "seed": res.seed,
        });
        writeln!(stdout, "{v}")
    } else {
        writeln!(
            stdout,
            "scenario {}: mission {}, {} safety violations, path {:.1} m ({}), {} ticks ({:.1} s), controller {} at {:.0} ns/tick, synthesis {:.2} s",
            res.scenario,
            if res.mission_complete { "complete" } else { "NOT complete" },
            res.safety_violations,
            res.path_length_m,
            res.path_length_per_uav_m
                .iter()
                .map(|x| format!("{x:.1}"))
                .collect::<Vec<_>>()
                .join(" + "),
            res.ticks,
            res.sim_time_s,
            a.controller.as_str(),
            res.ns_per_tick,
            ctl.synthesis_s
        )
    };
    w.map_err(|e| io_err(Path::new("<stdout>"), e))?;
    Ok(
        if res.mission_complete && res.safety_violations == 0 && log.mismatches == 0 {
            0
        } else {
            EXIT_SIM_FAILED
        },
    )
}
