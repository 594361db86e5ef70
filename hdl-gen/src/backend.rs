//! Targets, the [`Backend`] trait and the one entry point [`generate`].

use crate::aiger_out::AigerForm;
use crate::load::Design;
use crate::names::{sanitize, Namer};
use crate::netlist::{
    compose_next, flatten, lower_with, pick_reset, Lowering, MuxOrder, Netlist, Style,
};
use crate::portmap::PortMap;
use crate::vectors::Vectors;
use crate::GenError;

/// An output language.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum Target {
    /// Verilog-2005.
    Verilog,
    /// VHDL-2008.
    Vhdl,
    /// C99 header and source.
    C,
    /// A `no_std` Rust module.
    Rust,
    /// AIGER (ASCII): SYNTCOMP output format for games, the controlled system otherwise.
    Aiger,
}

impl Target {
    /// The lower-case name used on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Target::Verilog => "verilog",
            Target::Vhdl => "vhdl",
            Target::C => "c",
            Target::Rust => "rust",
            Target::Aiger => "aiger",
        }
    }
}

/// One generated file: a name relative to the output folder and its text.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OutFile {
    /// File name.
    pub name: String,
    /// Contents.
    pub text: String,
}

/// What [`generate`] produced.
#[derive(Clone, Debug, Default)]
pub struct Output {
    /// Design files and the port map.
    pub files: Vec<OutFile>,
    /// Testbench files (when asked for).
    pub testbench: Vec<OutFile>,
    /// Lines for the user (sizes, AND-gate count).
    pub report: Vec<String>,
}

/// A code generator for one target.
pub trait Backend {
    /// Which target.
    fn target(&self) -> Target;
    /// Render the design files of `nl` under the design name `name`; `ports` are the
    /// escaped port identifiers (same order as `nl.ports`).
    fn design(&self, nl: &Netlist, name: &str, ports: &[String]) -> Result<Vec<OutFile>, GenError>;
    /// Render a self-checking testbench that replays `vectors`.
    fn testbench(
        &self,
        nl: &Netlist,
        name: &str,
        ports: &[String],
        vectors: &Vectors,
    ) -> Result<Vec<OutFile>, GenError>;
}

/// The design (module, entity, C prefix) name: `dcs_<model>_<style>`, lower case.
pub fn design_name(model: &str, style: Style) -> String {
    format!(
        "dcs_{}_{}",
        sanitize(model).to_ascii_lowercase(),
        style.as_str()
    )
}

fn backend(target: Target, opts: &GenOptions) -> Option<Box<dyn Backend>> {
    match target {
        Target::Verilog => Some(Box::new(crate::verilog::Verilog {
            lowering: opts.verilog_lowering,
        })),
        Target::Vhdl => Some(Box::new(crate::vhdl::Vhdl)),
        Target::C => Some(Box::new(crate::c::C {
            lowering: opts.c_lowering,
        })),
        Target::Rust => Some(Box::new(crate::rust::Rust)),
        Target::Aiger => None,
    }
}

/// Escaped port identifiers for a target, in port order.
pub fn port_names(nl: &Netlist, target: Target) -> Vec<String> {
    let mut namer = Namer::new(target);
    nl.ports.iter().map(|p| namer.name(&p.name)).collect()
}

/// Lower a design and render it for one target (with its port map, and the testbench when
/// `testbench` is set), with the default [`Lowering`]. For [`Target::Aiger`] the style is
/// ignored (see docs/hdlgen.md).
pub fn generate(
    design: &Design,
    target: Target,
    style: Style,
    testbench: bool,
) -> Result<Output, GenError> {
    generate_with(design, target, style, testbench, Lowering::default())
}

/// How the C target evaluates the lowered netlist (`hdlgen --c-lowering`). Both keep the
/// same header, types and step/reset functions; only the `.c` body differs.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum CLowering {
    /// Straight-line code, one statement per mux: every mux of the netlist is evaluated on
    /// every tick (O(muxes) per tick; the default, what rtl/ holds).
    #[default]
    Muxes,
    /// Each output's BDD as a `static const` node table walked from its root: O(BDD depth)
    /// per controller (and, for `seq`, next-state) bit per tick, independent of the mux count.
    Walk,
    /// The BDD as a k-ary block table (`synth::BlockTable`, `synth::BLOCK_VARS` tested bits
    /// per step) walked over a compact word of the tested bits: about depth / k table loads
    /// per output bit (the node walk when the netlist does not fit the table's link format).
    Table,
    /// What `synth::CompiledController` evaluates: the composed controller split into
    /// independent components of outputs, each a truth table (at most
    /// `synth::TRUTH_LEVELS` tested bits: one load per component per tick), a vector table
    /// (two or more outputs: one walk yields all of them, `synth::VectorTable::choose`,
    /// within `synth::vector_budget`) or a block table with the block size chosen per
    /// component (`synth::BlockTable::choose`); components with equal tables share one array. `Table` for a `chained` netlist or a
    /// component over 64 tested bits.
    Composed,
}

impl CLowering {
    /// `muxes`, `walk`, `table` or `composed`.
    pub fn as_str(self) -> &'static str {
        match self {
            CLowering::Muxes => "muxes",
            CLowering::Walk => "walk",
            CLowering::Table => "table",
            CLowering::Composed => "composed",
        }
    }
}

/// How the Verilog target evaluates the lowered netlist (`hdlgen --verilog-lowering`).
/// `muxes` and `composed` keep the same ports, port map, registers and testbench; `table`
/// (sequential designs of models with latched controls) has no controllable outputs.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum VerilogLowering {
    /// One 2:1 mux per BDD node, shared by every output (the default, what rtl/ holds).
    #[default]
    Muxes,
    /// The plan of [`CLowering::Composed`] as ROMs: per independent component of outputs a
    /// truth table read once, or a vector or block table whose walks are unrolled to their
    /// longest paths.
    /// The muxes for a `chained` netlist or a component over 64 tested bits.
    Composed,
    /// `seq` only, for models whose controls act through latches (`kq := k`) and a
    /// controller over the predicted state (`--extraction lookahead`): one ROM per
    /// independent component, addressed by features of the state and inputs, each word
    /// holding the move for every latch value (block RAM on an FPGA; docs/hdlgen.md, "Table
    /// lowering"). The state ports show the latches; there are no controllable outputs.
    Table,
}

impl VerilogLowering {
    /// `muxes`, `composed` or `table`.
    pub fn as_str(self) -> &'static str {
        match self {
            VerilogLowering::Muxes => "muxes",
            VerilogLowering::Composed => "composed",
            VerilogLowering::Table => "table",
        }
    }
}

/// Generation options beyond target and style.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub struct GenOptions {
    /// How the controller is lowered.
    pub lowering: Lowering,
    /// How the C target evaluates it (ignored by the other targets).
    pub c_lowering: CLowering,
    /// How the Verilog target evaluates it (ignored by the other targets).
    pub verilog_lowering: VerilogLowering,
    /// `comb` only: register the controllable outputs (`hdlgen --register-outputs`, see
    /// [`Netlist::registered`]).
    pub register_outputs: bool,
    /// `aiger` only: the shape of a game's output (`hdlgen --aiger-form`).
    pub aiger_form: AigerForm,
    /// `aiger` only, [`AigerForm::Syntcomp`] games: pass the controller through ABC (proved
    /// equal with BDDs of at most this many nodes) before splicing it in.
    pub minimize: Option<usize>,
    /// The variable order of the mux network (`hdlgen --mux-order`; not `aiger`).
    pub mux_order: MuxOrder,
}

/// [`generate`] with a choice of [`Lowering`] (`hdlgen --flatten` is [`Lowering::Flat`]).
/// The testbench vectors always come from the software controller, whatever the lowering.
/// The AIGER target ignores the lowering.
pub fn generate_with(
    design: &Design,
    target: Target,
    style: Style,
    testbench: bool,
    lowering: Lowering,
) -> Result<Output, GenError> {
    let opts = GenOptions {
        lowering,
        ..GenOptions::default()
    };
    generate_opts(design, target, style, testbench, &opts)
}

/// [`generate`] with every [`GenOptions`] choice.
pub fn generate_opts(
    design: &Design,
    target: Target,
    style: Style,
    testbench: bool,
    opts: &GenOptions,
) -> Result<Output, GenError> {
    let lowering = opts.lowering;
    let game = &design.game;
    if target == Target::Aiger {
        return match opts.aiger_form {
            AigerForm::Syntcomp => crate::aiger_out::syntcomp(design, opts.minimize),
            AigerForm::Folded => crate::aiger_out::generate(design),
        };
    }
    let reset = match style {
        Style::Comb => Vec::new(),
        Style::Seq => pick_reset(game, Some(&design.winning))
            .ok_or_else(|| GenError::NoInitialState(design.path.clone()))?,
    };
    let flat;
    let mut next = None;
    let ctl = match lowering {
        Lowering::Chained => &design.controller,
        Lowering::Flat | Lowering::Direct => {
            flat = flatten(game, &design.controller)?;
            if lowering == Lowering::Direct && style == Style::Seq {
                next = Some(compose_next(game, &flat)?);
            }
            &flat
        }
    };
    let mut nl = lower_with(
        game,
        ctl,
        style,
        &reset,
        &[],
        next.as_deref(),
        opts.mux_order,
    )?;
    nl.registered = opts.register_outputs && style == Style::Comb;
    if target == Target::Verilog && opts.verilog_lowering == VerilogLowering::Table {
        let mut out = crate::v_table::generate(design, &nl, testbench)?;
        end_lines(&mut out);
        return Ok(out);
    }
    if matches!(target, Target::C | Target::Rust) {
        if let Some(p) = nl.ports.iter().find(|p| p.width > 64) {
            return Err(GenError::TooWide {
                name: p.name.clone(),
                width: p.width,
                target: target.as_str().into(),
            });
        }
    }
    let name = design_name(&nl.model, style);
    let ports = port_names(&nl, target);
    let be = backend(target, opts).ok_or(GenError::Layout("no backend".into()))?;
    let mut out = Output {
        files: be.design(&nl, &name, &ports)?,
        ..Output::default()
    };
    let map = PortMap::new(&nl, &name, target, &ports);
    out.files.push(OutFile {
        name: format!("{name}.portmap.json"),
        text: map.to_json(),
    });
    out.report.push(format!(
        "{name}: {} muxes, {} controllable bits, {} state bits, {} input bits, depth {} muxes",
        nl.muxes.len(),
        nl.controls.len(),
        nl.bits_of(crate::PortRole::State),
        nl.bits_of(crate::PortRole::Input),
        nl.depth()
    ));
    if testbench {
        let v = crate::vectors::compute(design, &nl)?;
        out.testbench = be.testbench(&nl, &name, &ports, &v)?;
        out.testbench.push(OutFile {
            name: format!("{name}.vectors.hex"),
            text: v.hex(),
        });
        out.report.push(format!(
            "testbench: {} vectors ({})",
            v.rows.len(),
            if v.exhaustive {
                "every input combination"
            } else {
                "seeded random plus corner cases"
            }
        ));
    }
    end_lines(&mut out);
    Ok(out)
}

/// Every written file ends with a newline.
fn end_lines(out: &mut Output) {
    for f in out.files.iter_mut().chain(out.testbench.iter_mut()) {
        if !f.text.ends_with('\n') {
            f.text.push('\n');
        }
    }
}
