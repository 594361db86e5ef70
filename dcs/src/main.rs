//! `dcs`: discrete controller synthesis from the command line.
//!
//! Exit status (scripts depend on it): 0 realizable / holds, 20 unrealizable, 1 bad input
//! (or, for `verify`, an objective that does not hold), 2 usage, 3 resource limit;
//! `sim`: 4 when the run finished but the mission failed or safety was violated.

#![forbid(unsafe_code)]

/// `println!` that never panics: when stdout is closed early (`dcs synth x | head -1`) the
/// rest of the output is dropped and the exit status stays the one the command computed.
macro_rules! say {
    () => { $crate::emit(format_args!(""), true) };
    ($($t:tt)*) => { $crate::emit(format_args!($($t)*), true) };
}

/// `print!` counterpart of [`say!`].
macro_rules! say_part {
    ($($t:tt)*) => { $crate::emit(format_args!($($t)*), false) };
}

/// Write to stdout, ignoring errors (a closed pipe must not crash the command).
pub fn emit(args: std::fmt::Arguments<'_>, newline: bool) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let _ = out.write_fmt(args);
    if newline {
        let _ = out.write_all(b"\n");
    }
}

mod equiv_cmd;
mod input;
mod route_cmd;
mod run;
mod sim_cmd;
mod synth_cmd;
mod verify_cmd;

use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;

/// Exit status for an unrealizable specification.
pub const EXIT_UNREALIZABLE: u8 = 20;

#[derive(Parser, Debug)]
#[command(name = "dcs", version, about = "Discrete controller synthesis on BDDs")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The BDD engine to build diagrams with.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum EngineChoice {
    /// biodivine-lib-bdd: array-based BDDs, one fresh node array per operation.
    #[default]
    Biodivine,
    /// oxidd: complement-edge BDDs in one shared manager with an apply cache.
    Oxidd,
    /// Our own BDD package: shared unique tables and computed table, dynamic variable
    /// reordering by sifting.
    Sifting,
}

/// Run `$go::<E>($args)` with the engine type `E` that `$choice` names: the one place a
/// command-line engine choice turns into a type.
#[macro_export]
macro_rules! with_engine {
    ($choice:expr, $go:ident ( $($arg:expr),* $(,)? )) => {
        match $choice {
            $crate::EngineChoice::Biodivine => $go::<synth::Biodivine>($($arg),*),
            $crate::EngineChoice::Oxidd => $go::<synth::Oxidd>($($arg),*),
            $crate::EngineChoice::Sifting => $go::<synth::Sifting>($($arg),*),
        }
    };
}

/// The static variable order of AIGER games.
#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum OrderChoice {
    /// Build under the structural and deep orders and keep the smaller game.
    Auto,
    /// Depth-first from the error output, the constraints, then next-state functions.
    Structural,
    /// Depth-first, following a latch's next-state function as soon as it is reached.
    Deep,
    /// FORCE placement started from the structural order.
    Force,
    /// Inputs, then latches, in file order.
    File,
}

impl From<OrderChoice> for synth::AigOrder {
    fn from(o: OrderChoice) -> Self {
        match o {
            OrderChoice::Auto => synth::AigOrder::Auto,
            OrderChoice::Structural => synth::AigOrder::Structural,
            OrderChoice::Deep => synth::AigOrder::Deep,
            OrderChoice::Force => synth::AigOrder::Force,
            OrderChoice::File => synth::AigOrder::File,
        }
    }
}

/// How the controllable pre-image is computed.
#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum PreimageChoice {
    /// Partitioned relation with early quantification.
    Partitioned,
    /// Substituted (monolithic) pre-image.
    Substituted,
}

/// Whether the safety fixpoint works inside the reachable states (`synth::ReachCare`).
#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum ReachCareChoice {
    /// The whole state space (exact winning regions).
    Off,
    /// Compute the reachable states first.
    On,
    /// Try the reachable states once the safety fixpoint has run for a second.
    Auto,
}

/// Default node limit of biodivine (largest result). Its fused quantifying operations keep
/// every intermediate node, so memory is bounded by `--max-memory`, not by this limit
/// (docs/engines.md: 750 MB with no result above 1 M nodes on `genbuf8b14y`).
pub const BIODIVINE_DEFAULT_NODES: usize = 3_000_000;
/// Default node limit of oxidd: live nodes of the shared manager, measured at 37–78 bytes
/// per live node above a 48 MB floor (docs/engines.md), so 5 M nodes stays near 450 MB.
pub const OXIDD_DEFAULT_NODES: usize = 5_000_000;
/// Default node limit of the sifting engine: live nodes of its store, 16 bytes each plus
/// about 8 bytes of unique table and up to 80 MB of computed table (docs/engines.md).
pub const SIFTING_DEFAULT_NODES: usize = 12_000_000;

impl Limits {
    /// Fix the engine for this input: `--engine`, else the default for its kind.
    pub fn resolve(mut self, file: &std::path::Path) -> Self {
        let aiger = matches!(
            file.extension().and_then(|e| e.to_str()),
            Some("aag" | "aig")
        );
        self.engine = self.engine_arg.unwrap_or(if aiger {
            EngineChoice::Sifting
        } else {
            EngineChoice::Biodivine
        });
        self
    }

    /// The node limit: `--max-nodes`, or the engine's memory-safe default.
    pub fn node_limit(&self) -> usize {
        self.max_nodes.unwrap_or(match self.engine {
            EngineChoice::Biodivine => BIODIVINE_DEFAULT_NODES,
            EngineChoice::Oxidd => OXIDD_DEFAULT_NODES,
            EngineChoice::Sifting => SIFTING_DEFAULT_NODES,
        })
    }

    /// `--preimage`, or the engine's default: substituted for sifting (under a good dynamic
    /// order the vector compose is faster than the partitioned relation: docs/engines.md),
    /// partitioned for the static-order engines.
    pub fn preimage_choice(&self) -> PreimageChoice {
        self.preimage.unwrap_or(match self.engine {
            EngineChoice::Sifting => PreimageChoice::Substituted,
            EngineChoice::Biodivine | EngineChoice::Oxidd => PreimageChoice::Partitioned,
        })
    }

    /// `--reach-care`, off by default: on the SYNTCOMP games it pays only on
    /// `factory_assembly_5x5_2_1errors`, and not within 20 s (docs/engines.md, "Round 6").
    pub fn reach_care_choice(&self) -> ReachCareChoice {
        self.reach_care.unwrap_or(ReachCareChoice::Off)
    }

    /// `--controller-care`.
    pub fn controller_care(&self) -> synth::ControllerCare {
        self.controller_care.into()
    }

    /// `--extraction`, or `default` (the input's own rule) without it.
    pub fn extraction(&self, default: synth::Extraction) -> synth::Extraction {
        self.extraction.map_or(default, Into::into)
    }

    /// Triangulate `sol` as `extraction` says, then confine the controller to its closed
    /// loop's reachable states when `--controller-care reachable` asks.
    pub fn controller<E: synth::Engine>(
        &self,
        game: &synth::Game<E>,
        sol: &synth::Solution<E>,
        extraction: synth::Extraction,
    ) -> Result<synth::Controller<E>, synth::Error> {
        let ctl = synth::triangulate_with(game, sol, extraction)?;
        Ok(self.controller_care().apply(game, ctl, &sol.winning)?)
    }

    /// Synthesis options for these command-line settings.
    pub fn synth_options(&self) -> synth::SynthOptions {
        synth::SynthOptions {
            preimage: match self.preimage_choice() {
                PreimageChoice::Partitioned => synth::Preimage::Partitioned,
                PreimageChoice::Substituted => synth::Preimage::Substituted,
            },
            decompose: !self.no_decompose,
            sinks: match self.sinks {
                SinkChoice::Off => synth::SinkUse::Off,
                SinkChoice::Auto => synth::SinkUse::Auto,
                SinkChoice::Always => synth::SinkUse::Always,
            },
            reach_care: match self.reach_care_choice() {
                ReachCareChoice::Off => synth::ReachCare::Off,
                ReachCareChoice::On => synth::ReachCare::On,
                ReachCareChoice::Auto => synth::ReachCare::AUTO,
            },
            ..synth::SynthOptions::default()
        }
    }
}

/// `--sinks`: [`synth::SinkUse`].
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SinkChoice {
    /// The plain pre-image and permissive controller.
    Off,
    /// Sinks in the safety fixpoint; the simplified moves and the permissive controller in
    /// pieces only when the sinks are most of the moves.
    #[default]
    Auto,
    /// Always the simplified moves and the pieces (measurements).
    Always,
}

/// Options shared by every command that builds BDDs.
#[derive(clap::Args, Debug, Clone)]
pub struct Limits {
    /// BDD engine. Default: sifting for AIGER games (it solves the most SYNTCOMP games:
    /// README), biodivine for `.ctrln` models (whose reference controllers in `rtl/` it made).
    #[arg(long = "engine", value_enum)]
    pub engine_arg: Option<EngineChoice>,
    /// The engine in force, set by [`Limits::resolve`].
    #[arg(skip)]
    pub engine: EngineChoice,
    /// Largest BDD (in nodes) any single operation may build (biodivine), or live nodes in
    /// the manager (oxidd, sifting); exceeding it exits with 3. The default depends on the engine and
    /// keeps a run under about 500 MB of memory (docs/engines.md).
    #[arg(long, value_name = "N")]
    pub max_nodes: Option<usize>,
    /// Time budget in seconds; exceeding it exits with 3.
    #[arg(long, value_name = "SECONDS")]
    pub timeout: Option<f64>,
    /// Memory budget in MB (resident set, polled every 10 ms on Linux); exceeding it exits
    /// with 3. 0 turns the check off.
    #[arg(long, value_name = "MB", default_value_t = DEFAULT_MAX_MEMORY_MB)]
    pub max_memory: u64,
    /// Worker threads for one BDD operation (oxidd's parallel apply; biodivine ignores it).
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub threads: usize,
    /// Static variable order of AIGER games (current and next bits are always adjacent).
    #[arg(long, value_enum, default_value = "auto")]
    pub order: OrderChoice,
    /// Pre-image computation (both are exact; they differ in speed). Default: substituted
    /// for `--engine sifting`, partitioned for the others.
    #[arg(long, value_enum)]
    pub preimage: Option<PreimageChoice>,
    /// Solve the game as one even when it splits into independent sub-games (by default
    /// each is solved and triangulated on its own; docs/semantics.md, "Decomposition").
    #[arg(long)]
    pub no_decompose: bool,
    /// Winning sinks (latches that, once set, stay set and keep every safety condition
    /// true, like an "assumptions violated" flag): the same results every way, computed
    /// with or without the shortcut (docs/engines.md, "Winning sinks").
    #[arg(long, value_enum, default_value = "auto")]
    pub sinks: SinkChoice,
    /// Solve the safety part inside the states reachable from the initial ones (same
    /// verdicts; the winning region is then its reachable part). Default: off.
    #[arg(long, value_enum)]
    pub reach_care: Option<ReachCareChoice>,
    /// Where the triangulated controller must follow its rule. total (default): every state
    /// and input; reachable: only the states its closed loop reaches from the initial
    /// states, a don't-care elsewhere (smaller functions, the same runs; `hdlgen` takes the
    /// same option; docs/semantics.md, "Controller care set"). Used by synth, verify, run and
    /// equiv; sim and route always run the total controllers.
    #[arg(long, value_enum, default_value = "total")]
    pub controller_care: hdl_gen::CareChoice,
    /// How the controller picks a free controllable bit. Default: preferred for `.ctrln`
    /// models, minimal (care-set minimized) for AIGER games; auto: preferred unless that
    /// controller has more than 50,000 BDD nodes, then minimal (what `dcs sim` flies).
    /// `hdlgen` takes the same option. Used by synth, verify, run and equiv.
    #[arg(long, value_enum)]
    pub extraction: Option<hdl_gen::ExtractionChoice>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Synthesize a controller for a `.ctrln` model or an AIGER safety game.
    Synth {
        /// Model: `.ctrln`, `.aag` or `.aig`.
        file: PathBuf,
        /// Print one JSON report after the verdict line.
        #[arg(long)]
        json: bool,
        /// Write the controller file (JSON) here.
        #[arg(short = 'o', long = "output", value_name = "controller.json")]
        output: Option<PathBuf>,
        /// Print statistics on stderr as synthesis runs: the game's and the relation's sizes,
        /// then one line per fixpoint iteration (iterate nodes, peak nodes, seconds).
        #[arg(long)]
        stats: bool,
        /// Compute the exact winning region also on unrealizable games (by default the safety
        /// fixpoint stops as soon as an initial state leaves it).
        #[arg(long)]
        full_fixpoint: bool,
        #[command(flatten)]
        limits: Limits,
    },
    /// Re-check the closed loop (model plus triangulated controller) independently.
    Verify {
        /// Model (`.ctrln`, `.aag`, `.aig`) or controller file (`.json`).
        file: PathBuf,
        /// Check this controller file against the model instead of synthesizing one.
        #[arg(long, value_name = "controller.json")]
        controller: Option<PathBuf>,
        /// Print one JSON report.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        limits: Limits,
    },
    /// Simulate the closed loop on input values from a CSV file and print the trace.
    Run {
        /// Model (`.ctrln`, `.aag`, `.aig`) or controller file (`.json`).
        file: PathBuf,
        /// CSV: a header naming the uncontrollable inputs, then one row per tick.
        #[arg(long, value_name = "FILE.csv")]
        inputs: PathBuf,
        #[command(flatten)]
        limits: Limits,
    },
    /// Simulate a scenario in closed loop: quadcopter plant, synthesized controllers, wind.
    Sim {
        /// Scenario file (`scenario.toml`).
        file: PathBuf,
        /// Controller implementation in the loop (`c` and `verilator` need `make verilate`).
        #[arg(long, value_enum, default_value = "bdd")]
        controller: ControllerChoice,
        /// Run the software, C and Verilated controllers side by side; stop at the first
        /// output or state mismatch.
        #[arg(long)]
        lockstep: bool,
        /// Write a waveform of every controller port (VCD).
        #[arg(long, value_name = "out.vcd")]
        vcd: Option<PathBuf>,
        /// Write one CSV row per tick and UAV here.
        #[arg(long, value_name = "out.csv")]
        trace: Option<PathBuf>,
        /// Draw the run (SVG, or PNG when the name ends in .png).
        #[arg(long, value_name = "out.svg")]
        plot: Option<PathBuf>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// Wind seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
    },
    /// Plan routes on a TSPLIB `.tsp`, CVRPLIB `.vrp` or `scenario.toml` instance.
    Route(route_cmd::RouteArgs),
    /// Prove that generated RTL (`.v` or `.vhd` from hdlgen) computes the controller: exit 0
    /// equivalent, 1 not equivalent (with a distinguishing input), 2 the tools failed.
    Equiv {
        /// Model (`.ctrln`, `.aag`, `.aig`) or controller file (`.json`).
        model: PathBuf,
        /// The design: Verilog (`.v`) or VHDL (`.vhd`) written by hdlgen, comb or seq.
        rtl: PathBuf,
        /// Print one JSON report after the text.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        limits: Limits,
    },
    /// Write the mission model a scenario generates (`.ctrln`).
    Model {
        /// Scenario file (`scenario.toml`).
        file: PathBuf,
        /// Write the model here instead of stdout.
        #[arg(short = 'o', long = "output", value_name = "out.ctrln")]
        output: Option<PathBuf>,
        /// Write the per-axis flight controller model instead of the mission model.
        #[arg(long)]
        axis: bool,
    },
}

/// Controller implementations `dcs sim` can run.
#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum ControllerChoice {
    /// The triangulated BDDs, evaluated by the software step function.
    Bdd,
    /// The generated C, compiled in (`make verilate`).
    C,
    /// The Verilated RTL, compiled in (`make verilate`).
    Verilator,
}

/// Default `--max-memory`: keeps every run under 500 MB with room for the 10 ms between polls.
pub const DEFAULT_MAX_MEMORY_MB: u64 = 450;

/// Resident set size of this process in MB, from `/proc/self/status` (`None` where there is
/// no procfs).
/// A BDD operation cannot be interrupted from inside, so the time and memory budgets are also
/// enforced from outside: watchdogs end the process with status 3 shortly after the deadline,
/// or as soon as the resident set passes `--max-memory` (a single biodivine operation keeps
/// all its intermediate nodes, so no node limit bounds its memory). `dcs route` takes only
/// the time watchdog (`memory` false).
fn watchdog(limits: &Limits, memory: bool) {
    if let Some(secs) = limits.timeout {
        synth::watch_time(secs);
    }
    if memory {
        synth::watch_memory(
            limits.max_memory,
            "raise --max-memory, or simplify the model",
        );
    }
}

fn cosim_exit(result: Result<u8, cosim::CosimError>) -> ExitCode {
    match result {
        Ok(code) => ExitCode::from(code),
        Err(err) => {
            let code = err.exit_code() as u8;
            eprintln!("{:?}", miette::Report::new(err));
            ExitCode::from(code)
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match &cli.command {
        Command::Synth { limits, .. }
        | Command::Verify { limits, .. }
        | Command::Run { limits, .. }
        | Command::Equiv { limits, .. } => watchdog(limits, true),
        Command::Route(a) => watchdog(&a.limits, false),
        Command::Sim { .. } | Command::Model { .. } => {}
    }
    let result = match cli.command {
        Command::Synth {
            file,
            json,
            output,
            stats,
            full_fixpoint,
            limits,
        } => synth_cmd::run(
            &file,
            &synth_cmd::SynthArgs {
                json,
                output: output.as_deref(),
                stats,
                full_fixpoint,
            },
            &limits.resolve(&file),
        ),
        Command::Verify {
            file,
            controller,
            json,
            limits,
        } => verify_cmd::run(&file, controller.as_deref(), json, &limits.resolve(&file)),
        Command::Run {
            file,
            inputs,
            limits,
        } => run::run(&file, &inputs, &limits.resolve(&file)),
        Command::Sim {
            file,
            controller,
            lockstep,
            vcd,
            trace,
            plot,
            json,
            seed,
        } => {
            let controller = match controller {
                ControllerChoice::Bdd => cosim::Choice::Bdd,
                ControllerChoice::C => cosim::Choice::C,
                ControllerChoice::Verilator => cosim::Choice::Verilator,
            };
            return cosim_exit(sim_cmd::run(&sim_cmd::SimArgs {
                file: &file,
                trace: trace.as_deref(),
                plot: plot.as_deref(),
                json,
                seed,
                controller,
                lockstep,
                vcd: vcd.as_deref(),
            }));
        }
        Command::Route(a) => return route_cmd::run(&a),
        Command::Equiv {
            model,
            rtl,
            json,
            limits,
        } => {
            return match equiv_cmd::run(&model, &rtl, json, &limits) {
                Ok(code) => ExitCode::from(code),
                Err(err) => {
                    let code = err.exit_code();
                    eprintln!("{:?}", miette::Report::new(err));
                    ExitCode::from(code)
                }
            }
        }
        Command::Model { file, output, axis } => {
            return cosim_exit(sim_cmd::model(&file, output.as_deref(), axis).map_err(Into::into))
        }
    };
    match result {
        Ok(code) => ExitCode::from(code),
        Err(err) => {
            let code = err.exit_code() as u8;
            eprintln!("{:?}", miette::Report::new(err));
            ExitCode::from(code)
        }
    }
}
