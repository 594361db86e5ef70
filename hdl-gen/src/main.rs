//! `hdlgen`: lower a synthesized controller to Verilog, VHDL-2008, C, Rust or AIGER.
//!
//! Exit status: 0 written, 1 bad input (or a file that cannot be written), 2 usage, 3 resource
//! limit, 20 unrealizable specification.

#![forbid(unsafe_code)]

use clap::Parser;
use hdl_gen::{
    generate_opts, load, load_sifted, minimize, syntcomp_sifted, AigerForm, CLowering, CareChoice,
    ExtractionChoice, GenError, GenOptions, Limits, Lowering, MuxOrder, OutFile, Output, Style,
    Target, VerilogLowering, ABC_SCRIPT,
};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(
    name = "hdlgen",
    version,
    about = "Lower a BDD controller to Verilog, VHDL-2008, C, Rust or AIGER"
)]
struct Cli {
    /// Output language.
    #[arg(long, value_enum)]
    target: Target,
    /// comb: the controller function alone; seq: the whole controlled program (state
    /// registers with synchronous reset and tick-enable). Ignored by `aiger`.
    #[arg(long, value_enum, default_value = "comb")]
    style: Style,
    /// Model: `.ctrln`, `.aag`/`.aig`, or a controller file (`.json`) from `dcs synth -o`.
    model: PathBuf,
    /// Output folder (an `.aag` file for `--target aiger`).
    #[arg(short = 'o', long = "output", value_name = "OUT")]
    output: PathBuf,
    /// Also write a self-checking testbench and its vector file.
    #[arg(long)]
    testbench: bool,
    /// Write the testbench here instead of OUT.
    #[arg(long, value_name = "DIR", requires = "testbench")]
    testbench_dir: Option<PathBuf>,
    /// How the controller is lowered. chained: the triangulated functions as they are (a
    /// controller bit may read earlier ones); flat: earlier controller bits substituted into
    /// the later ones; direct (default): flat, and in `--style seq` the controller is also
    /// substituted into the next-state functions, so the state registers are fed by
    /// functions of the state and inputs alone. Every lowering computes the same values.
    /// Ignored by `aiger`.
    #[arg(long, value_enum, default_value = "direct")]
    lowering: Lowering,
    /// The variable order of the mux network. sifted (default): the order sifting finds for
    /// the lowered functions alone (fewer muxes); model: the synthesis engine's order.
    /// Both compute the same functions. Ignored by `aiger`.
    #[arg(long, value_enum, default_value = "sifted")]
    mux_order: MuxOrder,
    /// `c` only: muxes (default): straight-line code evaluating every mux of the netlist on
    /// every tick; walk: each output's BDD as a `static const` node table walked from its
    /// root (O(BDD depth) per output bit instead of O(muxes); same header and functions);
    /// table: the BDD as a k-ary block table, 6 tested bits per step (about depth / 6 steps);
    /// composed: the software controller's form (synth's CompiledController): per
    /// independent component of outputs a truth table (at most 16 tested bits: one load per
    /// tick), a vector table (two or more outputs: one walk yields all of them) or a block
    /// table, 6..8 bits per step chosen per component (falls back to table for --lowering
    /// chained).
    #[arg(long, value_enum, default_value = "muxes")]
    c_lowering: CLowering,
    /// `verilog` only: muxes (default): one 2:1 mux per BDD node; composed: the form of
    /// `--c-lowering composed` as ROMs (per independent component of outputs a truth table
    /// read once, or a vector or block table whose walks are unrolled to their longest
    /// paths; same ports and port map; falls back to muxes for --lowering chained).
    #[arg(long, value_enum, default_value = "muxes")]
    verilog_lowering: VerilogLowering,
    /// Shorthand for `--lowering flat`.
    #[arg(long, conflicts_with = "lowering")]
    flatten: bool,
    /// `aiger` only: pass the circuit through ABC (`berkeley-abc`: dc2/dfraig) and write the
    /// result only after proving it equal to the unminimized circuit with BDDs. For a game in
    /// the SYNTCOMP form only the controller is minimized (the specification stays as is).
    #[arg(long)]
    minimize: bool,
    /// `aiger` only, AIGER games: syntcomp (default): SYNTCOMP's solution format, every line
    /// of the specification kept and the controller's gates added; folded: the
    /// specification's gates rebuilt with the controller substituted and constant-folded
    /// (smaller, not SYNTCOMP's syntax).
    #[arg(long, value_enum, default_value = "syntcomp")]
    aiger_form: AigerForm,
    /// `--style comb` only: register the controllable outputs (clock `dcs_clk`, one cycle of
    /// latency). Verilog and VHDL; C, Rust and AIGER ignore it.
    #[arg(long)]
    register_outputs: bool,
    /// Largest BDD any single operation may build.
    #[arg(long, value_name = "N", default_value_t = 20_000_000)]
    max_nodes: usize,
    /// Time budget for synthesis in seconds.
    #[arg(long, value_name = "SECONDS")]
    timeout: Option<f64>,
    /// Memory budget in MB (resident set, polled every 10 ms on Linux); exceeding it exits
    /// with 3 and a message instead of running the machine out of memory. 0 turns it off.
    #[arg(long, value_name = "MB", default_value_t = 2048)]
    max_memory: u64,
    /// Solve the model as one game even when it splits into independent sub-games (by
    /// default each is solved and triangulated on its own, so every controller bit reads
    /// only its own sub-game's bits).
    #[arg(long)]
    no_decompose: bool,
    /// Where the controller must follow the triangulation rule. total (default): on every
    /// state and input; reachable: only on the states its closed loop reaches from the
    /// initial states (admissible inputs), a don't-care elsewhere, which makes the flight
    /// controllers about a third smaller. Every run from an initial state is the same tick
    /// by tick; `dcs synth`, `verify`, `run` and `equiv` take the same option, so they see
    /// the same functions (docs/semantics.md, "Controller care set").
    #[arg(long, value_enum, default_value = "total")]
    controller_care: CareChoice,
    /// How the controller picks a free controllable bit (where more than one value keeps
    /// the game won). Default: preferred for `.ctrln` models (the documented rule, which
    /// `rtl/` follows), minimal for AIGER games. auto: preferred unless that controller has
    /// more than 50,000 BDD nodes, then minimal (what `dcs sim` flies; collab3's mission
    /// manager: 70,737 comb muxes preferred, 16,531 auto). `dcs synth`, `verify`, `run` and
    /// `equiv` take the same option. Ignored for controller files (taken as written).
    #[arg(long, value_enum)]
    extraction: Option<ExtractionChoice>,
}

/// One line on stdout, ignoring errors: when the reader is gone (`hdlgen … | head -1`) the
/// files are still written and the command does not crash.
fn say(line: std::fmt::Arguments<'_>) {
    use std::io::Write;
    let _ = writeln!(std::io::stdout().lock(), "{line}");
}

fn write_files(dir: &Path, files: &[OutFile]) -> Result<(), GenError> {
    let io = |path: &Path| {
        let p = path.display().to_string();
        move |source| GenError::Io { path: p, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    for f in files {
        let path = dir.join(&f.name);
        std::fs::write(&path, &f.text).map_err(io(&path))?;
        say(format_args!("wrote {}", path.display()));
    }
    Ok(())
}

fn run(cli: &Cli) -> Result<(), GenError> {
    let start = std::time::Instant::now();
    let limits = Limits {
        max_nodes: cli.max_nodes,
        timeout: cli.timeout,
        decompose: !cli.no_decompose,
        care: cli.controller_care.into(),
        extraction: cli.extraction.map(Into::into),
    };
    // An AIGER game in the SYNTCOMP form: lowered straight from the sifted order.
    if cli.target == Target::Aiger && cli.aiger_form == AigerForm::Syntcomp {
        if let Some(s) = load_sifted(&cli.model, &limits)? {
            // --minimize gets what is left of --timeout (without it, its own run).
            let deadline = cli
                .timeout
                .map(|t| start + std::time::Duration::from_secs_f64(t));
            let out = syntcomp_sifted(&s, cli.minimize.then_some(cli.max_nodes), deadline)?;
            return write_aiger(cli, &out);
        }
    }
    let design = load(&cli.model, &limits)?;
    let lowering = if cli.flatten {
        Lowering::Flat
    } else {
        cli.lowering
    };
    // A game in the SYNTCOMP form minimizes its controller alone, inside generation.
    let spliced = cli.aiger_form == AigerForm::Syntcomp && design.aig.is_some();
    let opts = GenOptions {
        lowering,
        register_outputs: cli.register_outputs,
        c_lowering: cli.c_lowering,
        verilog_lowering: cli.verilog_lowering,
        aiger_form: cli.aiger_form,
        minimize: (cli.minimize && spliced).then_some(cli.max_nodes),
        mux_order: cli.mux_order,
    };
    let mut out = generate_opts(&design, cli.target, cli.style, cli.testbench, &opts)?;
    if cli.minimize && cli.target == Target::Aiger && !spliced {
        for f in &mut out.files {
            let m = minimize(&f.text, &f.name, cli.max_nodes)?;
            out.report.push(format!(
                "minimized: {} -> {} AND gates (ABC {}; proved equal with BDDs)",
                m.before, m.after, ABC_SCRIPT
            ));
            f.text = m.text;
        }
    }
    if cli.target == Target::Aiger {
        return write_aiger(cli, &out);
    }
    write_files(&cli.output, &out.files)?;
    if cli.testbench {
        let dir = cli.testbench_dir.as_deref().unwrap_or(&cli.output);
        write_files(dir, &out.testbench)?;
    }
    for line in &out.report {
        say(format_args!("{line}"));
    }
    Ok(())
}

/// `--target aiger`: OUT is the file itself.
fn write_aiger(cli: &Cli, out: &Output) -> Result<(), GenError> {
    {
        let io = |path: &Path| {
            let p = path.display().to_string();
            move |source| GenError::Io { path: p, source }
        };
        if let Some(parent) = cli.output.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).map_err(io(parent))?;
        }
        for f in &out.files {
            std::fs::write(&cli.output, &f.text).map_err(io(&cli.output))?;
            say(format_args!("wrote {}", cli.output.display()));
        }
    }
    for line in &out.report {
        say(format_args!("{line}"));
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    synth::watch_memory(
        cli.max_memory,
        "raise --max-memory or --max-nodes, or simplify the model",
    );
    match run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            let code = err.exit_code();
            eprintln!("{:?}", miette::Report::new(err));
            ExitCode::from(code)
        }
    }
}
