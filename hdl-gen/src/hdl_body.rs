//! The body of an HDL design (wires, muxes, assignments, registers), computed once for
//! Verilog and VHDL: the two differ only in how they spell a bit select, a constant and a
//! reset literal ([`Spelling`]), so the netlist walk lives here and each backend keeps only
//! its port declarations and its template.

use crate::netlist::{BitRef, Net, Netlist, PortRole, Style};

/// How one HDL writes the few things the body needs.
pub(crate) trait Spelling {
    /// Bit `b` of vector `name`.
    fn index(&self, name: &str, b: usize) -> String;
    /// A one-bit constant.
    fn constant(&self, v: bool) -> &'static str;
    /// A reset value, least significant bit first in `bits`; an empty vector is a zero-width
    /// variable (`int[0..0]`), declared as one padding bit that resets to 0.
    fn literal(&self, bits: &[bool]) -> String;
}

/// A register vector: its name, MSB index and reset literal (empty: no reset).
pub(crate) struct Reg {
    pub name: String,
    pub msb: usize,
    pub reset: String,
}

/// One 2:1 mux: `name = sel ? hi : lo`.
pub(crate) struct MuxLine {
    pub name: String,
    pub sel: String,
    pub hi: String,
    pub lo: String,
}

/// Everything of a design below its port list, ready for a template.
pub(crate) struct Body {
    /// State registers (seq only), reset to the initial state.
    pub regs: Vec<Reg>,
    /// Internal one-bit wires: one per mux, one per controllable bit.
    pub wires: Vec<String>,
    /// The muxes in netlist order.
    pub muxes: Vec<MuxLine>,
    /// Continuous assignments (target, source).
    pub assigns: Vec<(String, String)>,
    /// Next-state bits (register bit, source net), seq only.
    pub next: Vec<(String, String)>,
    /// Output registers (`--register-outputs`).
    pub oregs: Vec<Reg>,
    /// Output register bits and the controller bits they latch.
    pub olatch: Vec<(String, String)>,
}

/// A source bit: the controller's own wire, a state register in seq, otherwise the port.
pub(crate) fn bit(nl: &Netlist, ports: &[String], sp: &impl Spelling, b: BitRef) -> String {
    let p = &nl.ports[b.port];
    match (p.role, nl.style) {
        (PortRole::Control, _) => format!("dcs_c{}_{}", b.port, b.bit),
        (PortRole::State, Style::Seq) => sp.index(&format!("dcs_s{}", b.port), b.bit),
        _ => sp.index(&ports[b.port], b.bit),
    }
}

fn net(nl: &Netlist, ports: &[String], sp: &impl Spelling, n: Net) -> String {
    match n {
        Net::Const(v) => sp.constant(v).into(),
        Net::Bit(b) => bit(nl, ports, sp, b),
        Net::Mux(i) => format!("dcs_n{i}"),
    }
}

/// The body of `nl` with escaped port names `ports`, spelled by `sp`.
pub(crate) fn body(nl: &Netlist, ports: &[String], sp: &impl Spelling) -> Body {
    let mut wires: Vec<String> = (0..nl.muxes.len()).map(|i| format!("dcs_n{i}")).collect();
    let mut assigns = Vec::new();
    for a in &nl.controls {
        let w = format!("dcs_c{}_{}", a.bit.port, a.bit.bit);
        wires.push(w.clone());
        assigns.push((w, net(nl, ports, sp, a.net)));
    }
    let mut oregs = Vec::new();
    let mut olatch = Vec::new();
    for (i, p) in nl.ports.iter().enumerate() {
        if p.role != PortRole::Control {
            continue;
        }
        if nl.registered {
            oregs.push(Reg {
                name: format!("dcs_q{i}"),
                msb: p.width.saturating_sub(1),
                reset: String::new(),
            });
            assigns.push((ports[i].clone(), format!("dcs_q{i}")));
        }
        for b in 0..p.width {
            let source = format!("dcs_c{i}_{b}");
            if nl.registered {
                olatch.push((sp.index(&format!("dcs_q{i}"), b), source));
            } else {
                assigns.push((sp.index(&ports[i], b), source));
            }
        }
    }
    let mut regs = Vec::new();
    if nl.style == Style::Seq {
        let states = nl.ports.iter().enumerate();
        let states = states.filter(|(_, p)| p.role == PortRole::State);
        for (k, (i, p)) in states.enumerate() {
            let bits = nl.reset.get(k).cloned().unwrap_or_default();
            regs.push(Reg {
                name: format!("dcs_s{i}"),
                msb: p.width.saturating_sub(1),
                reset: sp.literal(&bits),
            });
            assigns.push((ports[i].clone(), format!("dcs_s{i}")));
        }
    }
    let muxes = nl
        .muxes
        .iter()
        .enumerate()
        .map(|(i, m)| MuxLine {
            name: format!("dcs_n{i}"),
            sel: bit(nl, ports, sp, m.sel),
            hi: net(nl, ports, sp, m.hi),
            lo: net(nl, ports, sp, m.lo),
        })
        .collect();
    let next = nl
        .next
        .iter()
        .map(|a| (bit(nl, ports, sp, a.bit), net(nl, ports, sp, a.net)))
        .collect();
    Body {
        regs,
        wires,
        muxes,
        assigns,
        next,
        oregs,
        olatch,
    }
}

/// The reset value's bits, most significant first, as `0`/`1` characters (`0` for an empty
/// vector).
pub(crate) fn binary_digits(bits: &[bool]) -> String {
    if bits.is_empty() {
        return "0".into();
    }
    bits.iter()
        .rev()
        .map(|b| if *b { '1' } else { '0' })
        .collect()
}
