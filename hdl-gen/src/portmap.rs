//! The JSON port map written beside every design: how model variables map to ports and bits.

use crate::netlist::{Netlist, PortRole, Style};
use crate::Target;
use serde::Serialize;
use synth::View;

/// One port in the map.
#[derive(Clone, Debug, Serialize)]
pub struct PortEntry {
    /// The model's variable name.
    pub variable: String,
    /// The identifier in the generated code.
    pub port: String,
    /// `in` or `out`.
    pub direction: &'static str,
    /// State, input or control.
    pub role: PortRole,
    /// Bits; bit 0 is the least significant bit of the code.
    pub width: usize,
    /// Model value = `offset + unsigned(code)`.
    pub offset: i64,
    /// Largest model value (codes above `max - offset` are invalid).
    pub max: i64,
    /// How the model shows a value.
    pub view: View,
    /// Reset code (state ports of `seq` designs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reset: Option<u64>,
}

/// The port map of one design.
#[derive(Clone, Debug, Serialize)]
pub struct PortMap {
    /// Always `dcsflow-portmap/1`.
    pub format: &'static str,
    /// Design (module/entity/prefix) name.
    pub design: String,
    /// Model name.
    pub model: String,
    /// Target language.
    pub target: &'static str,
    /// comb or seq.
    pub style: Style,
    /// Always `lsb-first`: bit i of a port is bit i of the variable's code.
    pub bit_order: &'static str,
    /// Clock, synchronous active-high reset and tick-enable (HDL `seq` designs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub clock: Option<ClockEntry>,
    /// Every port, in declaration order.
    pub ports: Vec<PortEntry>,
    /// Number of 2:1 muxes (BDD nodes).
    pub muxes: usize,
    /// HDL `comb` designs generated with `--register-outputs`: the clock of the output
    /// registers (the outputs follow the inputs one rising edge later).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub output_clock: Option<&'static str>,
}

/// Clocking of a sequential design.
#[derive(Clone, Debug, Serialize)]
pub struct ClockEntry {
    /// Rising-edge clock.
    pub clock: &'static str,
    /// Synchronous active-high reset to the initial state.
    pub reset: &'static str,
    /// When high at a rising edge, the state takes one model tick.
    pub tick: &'static str,
}

impl PortMap {
    /// The map of a netlist rendered with the given port identifiers.
    pub fn new(nl: &Netlist, design: &str, target: Target, names: &[String]) -> Self {
        let mut state_k = 0;
        let ports = nl
            .ports
            .iter()
            .zip(names)
            .map(|(p, n)| {
                let reset = if p.role == PortRole::State && nl.style == Style::Seq {
                    let r = nl.reset.get(state_k).map(|bits| {
                        bits.iter()
                            .enumerate()
                            .filter(|(i, b)| **b && *i < 64)
                            .map(|(i, _)| 1u64 << i)
                            .sum()
                    });
                    state_k += 1;
                    r
                } else {
                    None
                };
                let direction = match (p.role, nl.style) {
                    (PortRole::Control, _) | (PortRole::State, Style::Seq) => "out",
                    _ => "in",
                };
                PortEntry {
                    variable: p.name.clone(),
                    port: n.clone(),
                    direction,
                    role: p.role,
                    width: p.width,
                    offset: p.offset,
                    max: p.max,
                    view: p.view.clone(),
                    reset,
                }
            })
            .collect();
        let hdl = matches!(target, Target::Verilog | Target::Vhdl);
        PortMap {
            format: "dcsflow-portmap/1",
            design: design.to_string(),
            model: nl.model.clone(),
            target: target.as_str(),
            style: nl.style,
            bit_order: "lsb-first",
            clock: (hdl && nl.style == Style::Seq).then_some(ClockEntry {
                clock: "dcs_clk",
                reset: "dcs_rst",
                tick: "dcs_tick",
            }),
            ports,
            muxes: nl.muxes.len(),
            output_clock: (hdl && nl.registered).then_some("dcs_clk"),
        }
    }

    /// Pretty JSON with a final newline.
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).unwrap_or_default();
        s.push('\n');
        s
    }
}
