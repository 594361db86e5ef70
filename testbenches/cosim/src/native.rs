//! A built-in design bound to a synthesized game: a [`ControllerImpl`] that packs the
//! game's assignment into port codes, calls the native code, and unpacks the outputs.

use crate::ffi::Instance;
use crate::registry::Entry;
use crate::CosimError;
use hdl_gen::{PortRole, Style};
use sim::{Evaluator, Synthesized};
use synth::{Packed, Var};

/// A native controller (C or Verilated) evaluating a synthesized game's controller.
#[derive(Debug)]
pub struct NativeImpl {
    entry: &'static Entry,
    name: String,
    inst: Instance,
    /// BDD variables of each input port, LSB first.
    ins: Vec<Vec<Var>>,
    /// BDD variables of each output port, with its role.
    outs: Vec<(Vec<Var>, PortRole)>,
    inbuf: Vec<u64>,
    outbuf: Vec<u64>,
}

impl NativeImpl {
    /// Bind `entry` to `syn`'s variables (by model variable name; widths must agree).
    pub fn bind(entry: &'static Entry, syn: &Synthesized) -> Result<Self, CosimError> {
        let bad = |why: String| CosimError::Binding {
            design: entry.design.to_string(),
            why,
        };
        let mut ins = Vec::new();
        let mut outs = Vec::new();
        for p in entry.ports {
            let sig = syn
                .signal(p.variable)
                .ok_or_else(|| bad(format!("no variable `{}` in the game", p.variable)))?;
            if sig.bits.len() != p.width {
                return Err(bad(format!(
                    "`{}` has {} bits in the game, {} in the design",
                    p.variable,
                    sig.bits.len(),
                    p.width
                )));
            }
            if p.output {
                outs.push((sig.bits.clone(), p.role));
            } else {
                ins.push(sig.bits.clone());
            }
        }
        let inst = entry
            .instantiate()
            .ok_or_else(|| bad("the native side could not create an instance".into()))?;
        Ok(NativeImpl {
            entry,
            name: impl_name(entry),
            inbuf: vec![0; ins.len()],
            outbuf: vec![0; outs.len()],
            inst,
            ins,
            outs,
        })
    }

    /// The built-in design.
    pub fn entry(&self) -> &'static Entry {
        self.entry
    }

    fn unpack(&self, a: &mut Packed, states_only: bool) {
        for ((vars, role), code) in self.outs.iter().zip(&self.outbuf) {
            if states_only && *role != PortRole::State {
                continue;
            }
            for (i, v) in vars.iter().enumerate() {
                a.set(*v, (code >> i) & 1 == 1);
            }
        }
    }
}

/// `c-comb`, `verilator-seq`, ...: the name of a native implementation in reports (`c-*` is
/// the composed C the scenario controllers are built with; the binary node walk is
/// `c-walk-comb`, `c-walk-seq`; the straight-line C of rtl/ is `c-muxes-comb`, `c-muxes-seq`;
/// `verilator-*` is the mux Verilog, `verilator-composed-*` the composed ROMs of
/// `hdlgen --verilog-lowering composed`).
pub fn impl_name(entry: &Entry) -> String {
    let style = entry.style.as_str();
    match (entry.backend, entry.lowering) {
        (crate::Native::C, hdl_gen::CLowering::Muxes) => format!("c-muxes-{style}"),
        (crate::Native::C, hdl_gen::CLowering::Walk) => format!("c-walk-{style}"),
        (crate::Native::Verilator, hdl_gen::CLowering::Composed) => {
            format!("verilator-composed-{style}")
        }
        _ => format!("{}-{style}", entry.backend.as_str()),
    }
}

impl Evaluator for NativeImpl {
    fn name(&self) -> &str {
        &self.name
    }

    fn reset(&mut self) {
        self.inst.reset();
    }

    /// Pack the input ports from `a`, evaluate, write every output port (controls; for seq
    /// designs also the register state) into `a`.
    fn apply(&mut self, a: &mut Packed) {
        for (slot, vars) in self.inbuf.iter_mut().zip(&self.ins) {
            let mut code = 0u64;
            for (i, v) in vars.iter().enumerate() {
                code |= u64::from(a.get(*v)) << i;
            }
            *slot = code;
        }
        self.inst.eval(&self.inbuf, &mut self.outbuf);
        self.unpack(a, false);
    }

    /// Seq designs: one clock edge, the registers written into the state bits of `a`.
    fn advance(&mut self, a: &mut Packed) {
        if self.entry.style == Style::Seq {
            self.inst.tick(&mut self.outbuf);
            self.unpack(a, true);
        }
    }
}
