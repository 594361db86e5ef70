//! The registry of built-in native controllers: what `build.rs` compiled into this crate,
//! keyed by the fingerprint of the generated files ([`crate::fingerprint`]).

use crate::ffi::{self, Instance};
use hdl_gen::{CLowering, PortRole, Style};

/// How a built-in design runs.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Native {
    /// The generated C99, compiled by the cc crate.
    C,
    /// The generated Verilog, Verilated (`verilator --cc`) and compiled.
    Verilator,
}

impl Native {
    /// `c` or `verilator`.
    pub fn as_str(self) -> &'static str {
        match self {
            Native::C => "c",
            Native::Verilator => "verilator",
        }
    }

    /// The hdl-gen target the design was generated for.
    pub fn target(self) -> hdl_gen::Target {
        match self {
            Native::C => hdl_gen::Target::C,
            Native::Verilator => hdl_gen::Target::Verilog,
        }
    }
}

/// One port of a built-in design, in port-map order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PortInfo {
    /// The model variable.
    pub variable: &'static str,
    /// State, input or control.
    pub role: PortRole,
    /// Bits (at most 64).
    pub width: usize,
    /// An output of the design (controls; and state registers of `seq` designs).
    pub output: bool,
}

/// A built-in design.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Entry {
    /// Fingerprint of the generated files it was built from.
    pub fingerprint: u128,
    /// Design (module / C prefix) name.
    pub design: &'static str,
    /// Where it came from (a scenario's controller, or an `rtl/` file).
    pub origin: &'static str,
    /// C or Verilator.
    pub backend: Native,
    /// Comb or seq.
    pub style: Style,
    /// C: straight-line muxes (rtl/), node-table walks or the composed form (scenario
    /// controllers); Verilator: `Muxes`, or `Composed` for `--verilog-lowering composed`.
    pub lowering: CLowering,
    /// 2:1 muxes (BDD nodes) of the design.
    pub muxes: u64,
    /// Its ports.
    pub ports: &'static [PortInfo],
}

impl Entry {
    /// A deliberately corrupted build (see [`mutants`]).
    pub fn is_mutant(&self) -> bool {
        self.origin.starts_with("mutant")
    }

    /// A fresh instance (reset).
    pub fn instantiate(&'static self) -> Option<Instance> {
        ffi::entries()
            .iter()
            .find(|r| std::ptr::eq(&r.info, self))
            .and_then(Instance::new)
    }
}

/// Every built-in design (empty without the `native` feature).
pub fn entries() -> impl Iterator<Item = &'static Entry> {
    ffi::entries().iter().map(|r| &r.info)
}

/// The built-in design with this fingerprint and backend.
pub fn lookup(fingerprint: u128, backend: Native) -> Option<&'static Entry> {
    entries().find(|e| e.fingerprint == fingerprint && e.backend == backend)
}

/// The built-in design with this name and backend (not a mutant).
pub fn by_design(design: &str, backend: Native) -> Option<&'static Entry> {
    entries().find(|e| e.design == design && e.backend == backend && !e.is_mutant())
}

/// The deliberately corrupted builds (for mutation tests of the lockstep checker).
pub fn mutants() -> impl Iterator<Item = &'static Entry> {
    entries().filter(|e| e.is_mutant())
}

/// True when the crate was built with its native controllers (feature `native`).
pub fn native_built() -> bool {
    cfg!(feature = "native")
}
