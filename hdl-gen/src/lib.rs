//! # dcs-hdl-gen: from BDD controllers to hardware and embedded code
//!
//! The triangulated controller of `synth` (one function per controllable bit,
//! `c_i = f_i(X, U, c_<i)`) is a shared multi-output BDD. [`lower`] turns it into a
//! [`Netlist`]: one 2:1 [`Mux`] per BDD node, shared by every output, with ports named after
//! the model's variables (bit 0 = least significant bit of the variable's code). In
//! [`Style::Seq`] the netlist also holds the state registers with their next-state nets and the
//! reset (initial) state, so that one enabled clock cycle is one model tick.
//!
//! A [`Backend`] per [`Target`] renders a netlist through askama templates
//! (`hdl-gen/templates/<target>/`); every name, width and literal is computed in Rust in a
//! per-target view struct, the templates only print. [`Target::Aiger`] writes the SYNTCOMP
//! output format for AIGER games and the controlled system for other models.
//!
//! [`testbench`] computes reference vectors with the software controller
//! (`Controller::apply`, `Game::step_bits`) and renders self-checking testbenches.
//!
//! ```no_run
//! use hdl_gen::{load, generate, Style, Target, Limits};
//! let design = load(std::path::Path::new("models/counter.ctrln"), &Limits::default()).unwrap();
//! let files = generate(&design, Target::Verilog, Style::Comb, false).unwrap();
//! for f in &files.files { println!("{}", f.name); }
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod aiger_out;
mod backend;
mod c;
mod c_composed;
mod c_walk;
mod composed;
mod hdl_body;
mod load;
mod minimize;
mod names;
mod netlist;
mod portmap;
mod rust;
mod table;
mod v_composed;
mod v_table;
mod vectors;
mod verilog;
mod vhdl;

pub use aiger_out::{syntcomp_sifted, AigerForm};
pub use backend::{
    design_name, generate, generate_opts, generate_with, Backend, CLowering, GenOptions, OutFile,
    Output, Target, VerilogLowering,
};
pub use load::{load, load_sifted, CareChoice, Design, ExtractionChoice, Limits, SiftedController};
pub use minimize::{minimize, minimize_until, prove_equal, MinimizeError, Minimized, ABC_SCRIPT};
pub use names::{sanitize, Namer, PREFIX};
pub use netlist::{
    compose_next, flatten, lower, lower_with, pick_reset, Assign, BitRef, Lowering, Mux, MuxOrder,
    Net, Netlist, Port, PortRole, Step, Style,
};
pub use portmap::PortMap;
pub use table::TableError;
pub use vectors::{testbench, Vectors};

/// Everything that can go wrong while generating.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum GenError {
    /// Bad input or a resource limit, from the synthesis core (with `file:line:col`).
    #[error(transparent)]
    #[diagnostic(transparent)]
    Synth(#[from] synth::Error),
    /// The specification has no controller.
    #[error("{0}: UNREALIZABLE: no controller exists, nothing to generate")]
    Unrealizable(String),
    /// The model has no initial state to reset to.
    #[error("{0}: the model has no initial state (a sequential design needs a reset state)")]
    NoInitialState(String),
    /// A variable is wider than the target's integer types.
    #[error("variable `{name}` has {width} bits; the {target} target supports at most 64")]
    TooWide {
        /// Variable name.
        name: String,
        /// Its width.
        width: usize,
        /// Target name.
        target: String,
    },
    /// The game's variables are not laid out as signals.
    #[error("inconsistent game layout: {0}")]
    Layout(String),
    /// The exported DAG is malformed (internal error).
    #[error("malformed BDD DAG")]
    Dag,
    /// A template failed to render.
    #[error("template rendering failed: {0}")]
    Template(#[from] askama::Error),
    /// A file could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The BDD engine ran out of its budget.
    #[error("resource limit reached: {0}")]
    Exhausted(#[from] synth::Exhausted),
    /// `--minimize` failed (ABC missing or failing, or its result not provably equal).
    #[error(transparent)]
    #[diagnostic(transparent)]
    Minimize(#[from] MinimizeError),
    /// `--verilog-lowering table` does not apply to this design.
    #[error(transparent)]
    #[diagnostic(transparent)]
    Table(#[from] TableError),
}

impl GenError {
    /// The exit status of `hdlgen` for this error: 1 bad input, 20 unrealizable, 3 resource
    /// limit.
    pub fn exit_code(&self) -> u8 {
        match self {
            GenError::Synth(e) => e.exit_code() as u8,
            GenError::Unrealizable(_) => 20,
            GenError::Exhausted(_) => 3,
            GenError::Minimize(MinimizeError::Exhausted(_)) => 3,
            _ => 1,
        }
    }
}
