//! # dcs-cosim: generated C and Verilated RTL in the loop with the Rust plant
//!
//! * [`registry`](entries): with the `native` feature, `build.rs` synthesizes the axis and
//!   mission controllers of every `scenarios/*.toml` (and takes every `rtl/` design as checked
//!   in), lowers them with `hdl-gen` to Verilog and C, comb and seq, runs `verilator --cc`,
//!   compiles everything with the cc crate, and lists each design with the [`fingerprint`] of
//!   its generated files.
//! * [`controllers`]: at run time `dcs sim --controller c|verilator` lowers the controllers it
//!   just synthesized again, in memory ([`lower_all`]), and looks the fingerprints up. A design
//!   that is not built in is an error ([`CosimError::NotBuiltIn`]), never a silent fallback.
//! * [`NativeImpl`]: a built-in design as a [`sim::Evaluator`] (the FFI shim, the only
//!   `unsafe` code, is the private `ffi` module).
//! * [`Lockstep`]: every implementation side by side on the same inputs, bit-identical
//!   outputs and register state, first mismatch reported and the run halted.
//! * [`Vcd`] / [`Recorder`]: a waveform of every controller port, per tick.
//!
//! See docs/cosim.md.

#![deny(unsafe_code)]
#![warn(missing_docs)]

mod ffi;
mod lockstep;
mod native;
mod registry;
mod rtl;
mod vcd;

pub use ffi::Instance;
pub use lockstep::{BitDiff, Lanes, Lockstep, Log, Mismatch, SharedLog, SoftwareModel};
pub use native::{impl_name, NativeImpl};
pub use registry::{by_design, entries, lookup, mutants, native_built, Entry, Native, PortInfo};
pub use rtl::{
    fingerprint, lower_all, lower_variants, sweep_model, Rtl, COMPOSED_V, MUX_C, SWEEP, VARIANTS,
    WALK_C,
};
pub use vcd::{Recorder, SharedVcd, Vcd};

use hdl_gen::{CLowering, GenError, Style};
use sim::{Controllers, Evaluator, Scenario, SimError, SoftwareEvaluator};
use std::sync::{Arc, Mutex};

/// Errors of setting up a cosimulation.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum CosimError {
    /// Synthesis or the scenario.
    #[error(transparent)]
    #[diagnostic(transparent)]
    Sim(#[from] SimError),
    /// Lowering to RTL.
    #[error(transparent)]
    #[diagnostic(transparent)]
    Gen(#[from] GenError),
    /// This build has no native controllers at all.
    #[error("{what} needs the C and Verilated controllers, but this dcs was built without them")]
    #[diagnostic(help(
        "build with `make verilate` (cargo build --release -p dcs --features cosim; needs verilator, gcc and g++)"
    ))]
    NotBuilt {
        /// What was asked for.
        what: String,
    },
    /// The controller this run needs is not among the built-in designs.
    #[error(
        "the {backend} {style} design of the {controller} controller of {scenario} is not built into this dcs (fingerprint {fingerprint:032x})"
    )]
    #[diagnostic(help(
        "built-in designs are generated at build time from scenarios/*.toml and rtl/: put the scenario into scenarios/ (or change it back) and rebuild with `make verilate`"
    ))]
    NotBuiltIn {
        /// `axis` or `mission`.
        controller: String,
        /// `c` or `verilator`.
        backend: String,
        /// `comb` or `seq`.
        style: String,
        /// The scenario.
        scenario: String,
        /// The fingerprint of the RTL this run needs.
        fingerprint: u128,
    },
    /// A built-in design does not fit the game it was looked up for.
    #[error("the built-in design {design} does not fit its game: {why}")]
    Binding {
        /// Design name.
        design: String,
        /// What is wrong.
        why: String,
    },
    /// Writing an output file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
}

impl CosimError {
    /// Exit status for `dcs`: that of the synthesis error, else 1.
    pub fn exit_code(&self) -> i32 {
        match self {
            CosimError::Sim(e) => e.exit_code(),
            CosimError::Gen(e) => i32::from(e.exit_code()),
            _ => 1,
        }
    }
}

/// Which implementation drives the loop.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Choice {
    /// The software BDD controllers.
    Bdd,
    /// Generated C: comb for the axis controller, seq for the manager.
    C,
    /// Verilated RTL: comb for the axis controller, seq for the manager.
    Verilator,
}

impl Choice {
    /// `bdd`, `c` or `verilator`.
    pub fn as_str(self) -> &'static str {
        match self {
            Choice::Bdd => "bdd",
            Choice::C => "c",
            Choice::Verilator => "verilator",
        }
    }
}

/// The implementation name the loop reports (`controller` in the JSON) for a choice: the
/// axis controller's, which is combinational.
pub fn impl_name_for(choice: Choice) -> String {
    match choice {
        Choice::Bdd => "bdd".into(),
        Choice::C => "c-comb".into(),
        Choice::Verilator => "verilator-comb".into(),
    }
}

/// How to set up a cosimulation.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Setup {
    /// The implementation in the loop.
    pub controller: Choice,
    /// Run every implementation in lockstep.
    pub lockstep: bool,
    /// Record a waveform.
    pub vcd: bool,
}

/// A set-up cosimulation's shared results.
#[derive(Debug)]
pub struct Session {
    /// Lockstep results (empty without lockstep).
    pub log: SharedLog,
    /// The waveform, when recording.
    pub vcd: Option<SharedVcd>,
    /// The setup.
    pub setup: Setup,
    /// Every implementation that runs (the primary first).
    pub implementations: Vec<String>,
}

impl Session {
    /// A copy of the lockstep log.
    pub fn log(&self) -> Log {
        self.log.lock().map(|l| l.clone()).unwrap_or_default()
    }

    /// The VCD text, when recording.
    pub fn vcd_text(&self) -> Option<String> {
        self.vcd
            .as_ref()
            .and_then(|v| v.lock().ok().map(|v| v.render()))
    }
}

/// Synthesize a scenario's controllers and put the chosen implementations in (see the crate
/// documentation). `scenario` names it in errors.
pub fn controllers(
    sc: &Scenario,
    scenario: &str,
    setup: &Setup,
) -> Result<(Controllers, Session), CosimError> {
    let native = setup.controller != Choice::Bdd || setup.lockstep;
    if native && !native_built() {
        let what = if setup.lockstep {
            "--lockstep".to_string()
        } else {
            format!("--controller {}", setup.controller.as_str())
        };
        return Err(CosimError::NotBuilt { what });
    }
    let mut lowered: Vec<(String, Vec<Rtl>)> = Vec::new();
    let mut gen_err: Option<GenError> = None;
    let mut ctl = Controllers::new_with(sc, &mut |which, syn| {
        if !native {
            return Ok(syn);
        }
        let (syn, r) = lower_all(which, syn);
        match r {
            Ok(r) => lowered.push((which.to_string(), r)),
            Err(e) => gen_err = Some(e),
        }
        Ok(syn)
    })?;
    if let Some(e) = gen_err {
        return Err(e.into());
    }
    let log: SharedLog = Arc::new(Mutex::new(Log::default()));
    let vcd: Option<SharedVcd> = setup.vcd.then(|| Arc::new(Mutex::new(Vcd::default())));
    let n = sc.uavs.len() as u64;
    let dt_ms = sc.control.dt * 1000.0;
    let mut implementations = Vec::new();
    for which in ["axis", "mission"] {
        let syn = match which {
            "axis" => ctl.axis.synthesized(),
            _ => ctl.mission.synthesized(),
        };
        let rtls: &[Rtl] = lowered
            .iter()
            .find(|(w, _)| w == which)
            .map(|(_, r)| r.as_slice())
            .unwrap_or(&[]);
        // The C is the composed form; the Verilog the muxes unless `composed`.
        let find_as = |backend: Native,
                       style: Style,
                       composed: bool|
         -> Result<Box<dyn Evaluator>, CosimError> {
            let lowering = |r: &Rtl| match backend {
                Native::C => true,
                Native::Verilator => (r.lowering == CLowering::Composed) == composed,
            };
            let r = rtls
                .iter()
                .find(|r| r.target == backend.target() && r.style == style && lowering(r));
            let fp = r.map(|r| r.fingerprint).unwrap_or(0);
            let entry = lookup(fp, backend).ok_or_else(|| CosimError::NotBuiltIn {
                controller: which.to_string(),
                backend: backend.as_str().to_string(),
                style: style.as_str().to_string(),
                scenario: scenario.to_string(),
                fingerprint: fp,
            })?;
            Ok(Box::new(NativeImpl::bind(entry, syn)?))
        };
        let find = |backend: Native, style: Style| find_as(backend, style, false);
        // The loop's style: comb for the axis controller (its state is measured), seq for
        // the manager (its state is the model's).
        let loop_style = if which == "axis" {
            Style::Comb
        } else {
            Style::Seq
        };
        let software =
            || -> Box<dyn Evaluator> { Box::new(SoftwareEvaluator(syn.compiled.clone())) };
        let primary: Box<dyn Evaluator> = match setup.controller {
            Choice::Bdd => software(),
            Choice::C => find(Native::C, loop_style)?,
            Choice::Verilator => find(Native::Verilator, loop_style)?,
        };
        let primary_seq = setup.controller != Choice::Bdd && loop_style == Style::Seq;
        let per_tick = if which == "axis" { 3 * n } else { 1 };
        let mut imp: Box<dyn Evaluator> = if setup.lockstep {
            let mut comb: Vec<Box<dyn Evaluator>> = Vec::new();
            let mut seq: Vec<Box<dyn Evaluator>> = Vec::new();
            if setup.controller != Choice::Bdd {
                comb.push(software());
            }
            for backend in [Native::C, Native::Verilator] {
                for style in [Style::Comb, Style::Seq] {
                    let is_primary =
                        setup.controller.as_str() == backend.as_str() && style == loop_style;
                    if is_primary {
                        continue;
                    }
                    let lane = find(backend, style)?;
                    match style {
                        Style::Comb => comb.push(lane),
                        Style::Seq => seq.push(lane),
                    }
                }
            }
            // The composed Verilog (`hdlgen --verilog-lowering composed`).
            comb.push(find_as(Native::Verilator, Style::Comb, true)?);
            seq.push(find_as(Native::Verilator, Style::Seq, true)?);
            if which == "axis" {
                implementations.push(primary.name().to_string());
                implementations.extend(comb.iter().chain(&seq).map(|l| l.name().to_string()));
            }
            let lanes = Lanes {
                primary,
                primary_seq,
                comb,
                seq,
            };
            Box::new(Lockstep::new(which, syn, per_tick, lanes, log.clone()))
        } else {
            if which == "axis" {
                implementations.push(primary.name().to_string());
            }
            primary
        };
        if let Some(v) = &vcd {
            let scopes: Vec<usize> = match v.lock() {
                Ok(mut w) => {
                    if which == "axis" {
                        (0..n)
                            .flat_map(|u| ["x", "y", "z"].map(|a| format!("uav{u}_{a}")))
                            .map(|s| w.scope(&s, syn))
                            .collect()
                    } else {
                        vec![w.scope("mission", syn)]
                    }
                }
                Err(_) => Vec::new(),
            };
            imp = Box::new(Recorder::new(imp, syn, v.clone(), scopes, dt_ms));
        }
        match which {
            "axis" => ctl.axis.set_evaluator(imp),
            _ => ctl.mission.set_evaluator(imp),
        }
    }
    Ok((
        ctl,
        Session {
            log,
            vcd,
            setup: setup.clone(),
            implementations,
        },
    ))
}
