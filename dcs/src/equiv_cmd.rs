//! `dcs equiv MODEL RTL`: formal equivalence of an `hdlgen` design with the controller.

use crate::Limits;
use serde_json::json;
use std::path::Path;
use std::time::Instant;

/// Run `dcs equiv`: exit 0 equivalent, 1 not equivalent; errors carry their own status
/// (2 when the external tools failed).
pub fn run(model: &Path, rtl: &Path, json: bool, limits: &Limits) -> Result<u8, equiv::EquivError> {
    let t = Instant::now();
    let design = hdl_gen::load(
        model,
        &hdl_gen::Limits {
            // The former fixed default: designs are checked, not games solved.
            max_nodes: limits.max_nodes.unwrap_or(20_000_000),
            timeout: limits.timeout,
            decompose: !limits.no_decompose,
            care: limits.controller_care(),
            extraction: limits.extraction.map(Into::into),
        },
    )?;
    let t_model = t.elapsed().as_secs_f64();
    let back = equiv::read_back(&[rtl.to_path_buf()])
        .into_iter()
        .next()
        .ok_or_else(|| equiv::ToolError::Unsupported {
            file: rtl.display().to_string(),
        })??;
    let t_tools = t.elapsed().as_secs_f64() - t_model;
    let report = equiv::check(&design, &back)?;
    let t_total = t.elapsed().as_secs_f64();
    let t_check = t_total - t_model - t_tools;
    match &report.mismatch {
        None => say!("EQUIVALENT"),
        Some(_) => say!("NOT EQUIVALENT"),
    }
    say!(
        "model: {} ({}), design {} ({}, {})",
        design.game.name,
        report.model,
        report.design,
        report.hdl.as_str(),
        report.style.as_str()
    );
    say!(
        "rtl: {} read back by {}yosys: {} inputs, {} outputs, {} registers, {} AND gates",
        report.rtl,
        if report.hdl == equiv::Hdl::Vhdl {
            "ghdl --synth and "
        } else {
            ""
        },
        back.inputs.len(),
        back.outputs.len(),
        report.registers,
        report.and_gates
    );
    match (&report.mismatch, &report.explored) {
        (None, Some(x)) => say!(
            "table design: explored {} product states and {} ticked transitions from reset \
             (every admissible input): the state outputs show the controlled model's state \
             on every run, clock edges without tick hold, reset edges reset",
            x.states,
            x.transitions
        ),
        (None, None) => say!(
            "compared {} functions as canonical BDDs{}: all equal",
            report.compared,
            if report.style == hdl_gen::Style::Seq {
                " (controller outputs, next state, hold and reset, for each dcs_rst/dcs_tick case)"
            } else {
                " (controller outputs over state and inputs)"
            }
        ),
        (Some(m), _) => {
            say!("differs: {}", m.reason);
            if !m.input.is_empty() {
                let shown: Vec<String> = m
                    .input
                    .iter()
                    .map(|p| match &p.variable {
                        Some(v) if v != &p.value => {
                            format!("{}={} (0b{})", p.port, p.value, p.bits)
                        }
                        _ => format!("{}={}", p.port, p.value),
                    })
                    .collect();
                say!("distinguishing input: {}", shown.join(" "));
            }
            for d in &m.diffs {
                say!("  {d}");
            }
        }
    }
    say!(
        "time: model {t_model:.3} s, tools {t_tools:.3} s, compare {t_check:.3} s, total {t_total:.3} s"
    );
    if json {
        let j = json!({
            "verdict": if report.equivalent() { "equivalent" } else { "not_equivalent" },
            "report": report,
            "times_s": { "model": t_model, "tools": t_tools, "compare": t_check, "total": t_total },
        });
        say!("{j}");
    }
    Ok(if report.equivalent() { 0 } else { 1 })
}
