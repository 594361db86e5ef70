//! VHDL-2008 (`ghdl -a --std=08`).

use crate::backend::{Backend, OutFile, Target};
use crate::netlist::{BitRef, Net, Netlist, PortRole, Style};
use crate::vectors::{Slice, TbFields, Vectors};
use crate::GenError;
use askama::Template;

/// The VHDL backend.
pub struct Vhdl;

struct Reg {
    name: String,
    msb: usize,
    reset: String,
}

struct MuxLine {
    name: String,
    sel: String,
    hi: String,
    lo: String,
}

#[derive(Template)]
#[template(path = "vhdl/design.vhd", escape = "none")]
struct DesignView {
    header: Vec<String>,
    name: String,
    ports: Vec<String>,
    regs: Vec<Reg>,
    wires: Vec<String>,
    muxes: Vec<MuxLine>,
    assigns: Vec<(String, String)>,
    next: Vec<(String, String)>,
    oregs: Vec<Reg>,
    olatch: Vec<(String, String)>,
}

#[derive(Template)]
#[template(path = "vhdl/tb.vhd", escape = "none")]
struct TbView {
    registered: bool,
    name: String,
    vectors: String,
    layout: String,
    count: usize,
    msb: usize,
    seq: bool,
    stim: Vec<Slice>,
    checks: Vec<Slice>,
    conns: Vec<String>,
    pads: Vec<String>,
    cond: String,
}

fn bit(nl: &Netlist, ports: &[String], b: BitRef) -> String {
    let p = &nl.ports[b.port];
    match (p.role, nl.style) {
        (PortRole::Control, _) => format!("dcs_c{}_{}", b.port, b.bit),
        (PortRole::State, Style::Seq) => format!("dcs_s{}({})", b.port, b.bit),
        _ => format!("{}({})", ports[b.port], b.bit),
    }
}

fn net(nl: &Netlist, ports: &[String], n: Net) -> String {
    match n {
        Net::Const(false) => "'0'".into(),
        Net::Const(true) => "'1'".into(),
        Net::Bit(b) => bit(nl, ports, b),
        Net::Mux(i) => format!("dcs_n{i}"),
    }
}

impl Backend for Vhdl {
    fn target(&self) -> Target {
        Target::Vhdl
    }

    fn design(&self, nl: &Netlist, name: &str, ports: &[String]) -> Result<Vec<OutFile>, GenError> {
        let seq = nl.style == Style::Seq;
        let mut decls = Vec::new();
        if seq {
            for c in ["dcs_clk", "dcs_rst", "dcs_tick"] {
                decls.push(format!("{c} : in std_logic"));
            }
        } else if nl.registered {
            decls.push("dcs_clk : in std_logic".to_string());
        }
        for (p, n) in nl.ports.iter().zip(ports) {
            let dir = match (p.role, nl.style) {
                (PortRole::Control, _) | (PortRole::State, Style::Seq) => "out",
                _ => "in ",
            };
            decls.push(format!(
                "{n} : {dir} std_logic_vector({} downto 0)",
                p.width.saturating_sub(1)
            ));
        }
        let mut wires: Vec<String> = (0..nl.muxes.len()).map(|i| format!("dcs_n{i}")).collect();
        let mut assigns = Vec::new();
        for a in &nl.controls {
            let w = format!("dcs_c{}_{}", a.bit.port, a.bit.bit);
            wires.push(w.clone());
            assigns.push((w, net(nl, ports, a.net)));
        }
        let mut oregs = Vec::new();
        let mut olatch = Vec::new();
        for (i, p) in nl.ports.iter().enumerate() {
            if p.role == PortRole::Control {
                if nl.registered {
                    oregs.push(Reg {
                        name: format!("dcs_q{i}"),
                        msb: p.width.saturating_sub(1),
                        reset: String::new(),
                    });
                    assigns.push((ports[i].clone(), format!("dcs_q{i}")));
                }
                for b in 0..p.width {
                    if nl.registered {
                        olatch.push((format!("dcs_q{i}({b})"), format!("dcs_c{i}_{b}")));
                    } else {
                        assigns.push((format!("{}({b})", ports[i]), format!("dcs_c{i}_{b}")));
                    }
                }
            }
        }
        let mut regs = Vec::new();
        if seq {
            let mut k = 0;
            for (i, p) in nl.ports.iter().enumerate() {
                if p.role == PortRole::State {
                    let bits = nl.reset.get(k).cloned().unwrap_or_default();
                    k += 1;
                    let mut lit: String = bits
                        .iter()
                        .rev()
                        .map(|b| if *b { '1' } else { '0' })
                        .collect();
                    if lit.is_empty() {
                        // A zero-width variable (`int[0..0]`) is one padding bit: reset it to
                        // 0 (`""` does not fit a one-bit vector).
                        lit.push('0');
                    }
                    regs.push(Reg {
                        name: format!("dcs_s{i}"),
                        msb: p.width.saturating_sub(1),
                        reset: format!("\"{lit}\""),
                    });
                    assigns.push((ports[i].clone(), format!("dcs_s{i}")));
                }
            }
        }
        let muxes = nl
            .muxes
            .iter()
            .enumerate()
            .map(|(i, m)| MuxLine {
                name: format!("dcs_n{i}"),
                sel: bit(nl, ports, m.sel),
                hi: net(nl, ports, m.hi),
                lo: net(nl, ports, m.lo),
            })
            .collect();
        let next = nl
            .next
            .iter()
            .map(|a| (bit(nl, ports, a.bit), net(nl, ports, a.net)))
            .collect();
        let view = DesignView {
            header: crate::verilog::header(nl, name, ports),
            name: name.to_string(),
            ports: decls,
            regs,
            wires,
            muxes,
            assigns,
            next,
            oregs,
            olatch,
        };
        Ok(vec![OutFile {
            name: format!("{name}.vhd"),
            text: view.render()?,
        }])
    }

    fn testbench(
        &self,
        nl: &Netlist,
        name: &str,
        ports: &[String],
        v: &Vectors,
    ) -> Result<Vec<OutFile>, GenError> {
        let seq = nl.style == Style::Seq;
        let TbFields {
            stim,
            checks,
            conns,
            pads,
        } = TbFields::new(nl, ports, v);
        let cond = if checks.is_empty() {
            "true".to_string()
        } else {
            checks
                .iter()
                .map(|c| format!("{} = dcs_v({} downto {})", c.name, c.hi, c.lo))
                .collect::<Vec<_>>()
                .join(" and ")
        };
        let view = TbView {
            registered: nl.registered,
            name: name.to_string(),
            vectors: format!("{name}.vectors.hex"),
            layout: crate::verilog::layout(nl, ports, v),
            count: v.rows.len(),
            msb: v.width - 1,
            seq,
            stim,
            checks,
            conns,
            pads,
            cond,
        };
        Ok(vec![OutFile {
            name: format!("{name}_tb.vhd"),
            text: view.render()?,
        }])
    }
}
