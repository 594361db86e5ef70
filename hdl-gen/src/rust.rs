//! A `no_std` Rust module (no allocation, no recursion).

use crate::backend::{Backend, OutFile, Target};
use crate::netlist::{BitRef, Net, Netlist, PortRole, Step, Style};
use crate::vectors::Vectors;
use crate::GenError;
use askama::Template;

/// The Rust backend.
pub struct Rust;

struct Struct {
    doc: String,
    name: String,
    fields: Vec<(String, String, &'static str)>,
}

struct Func {
    doc: String,
    sig: String,
    body: Vec<String>,
}

#[derive(Template)]
#[template(path = "rust/design.rs", escape = "none")]
struct View {
    name: String,
    header: Vec<String>,
    structs: Vec<Struct>,
    funcs: Vec<Func>,
}

#[derive(Template)]
#[template(path = "rust/tb.rs", escape = "none")]
struct TbView {
    name: String,
    vectors: String,
    layout: String,
    count: usize,
    seq: bool,
    body: Vec<String>,
    report: Vec<String>,
    post: Vec<String>,
}

fn uint(width: usize) -> &'static str {
    match width {
        0..=8 => "u8",
        9..=16 => "u16",
        17..=32 => "u32",
        _ => "u64",
    }
}

fn bit(nl: &Netlist, ports: &[String], b: BitRef) -> String {
    let p = &nl.ports[b.port];
    match (p.role, nl.style) {
        (PortRole::Control, _) => format!("dcs_c{}_{}", b.port, b.bit),
        (PortRole::State, Style::Seq) => format!("((s.{} >> {}) & 1 != 0)", ports[b.port], b.bit),
        _ => format!("((i.{} >> {}) & 1 != 0)", ports[b.port], b.bit),
    }
}

fn net(nl: &Netlist, ports: &[String], n: Net) -> String {
    match n {
        Net::Const(v) => v.to_string(),
        Net::Bit(b) => bit(nl, ports, b),
        Net::Mux(i) => format!("dcs_n{i}"),
    }
}

fn pack(width: usize, wire: impl Fn(usize) -> String) -> String {
    let t = uint(width);
    let terms: Vec<String> = (0..width)
        .map(|b| format!("(({} as {t}) << {b})", wire(b)))
        .collect();
    if terms.is_empty() {
        return "0".into();
    }
    terms.join(" | ")
}

impl Backend for Rust {
    fn target(&self) -> Target {
        Target::Rust
    }

    fn design(&self, nl: &Netlist, name: &str, ports: &[String]) -> Result<Vec<OutFile>, GenError> {
        let seq = nl.style == Style::Seq;
        let fields = |roles: &[PortRole]| -> Vec<(String, String, &'static str)> {
            nl.ports
                .iter()
                .zip(ports)
                .filter(|(p, _)| roles.contains(&p.role))
                .map(|(p, n)| (p.name.clone(), n.clone(), uint(p.width)))
                .collect()
        };
        let mut structs = Vec::new();
        if seq {
            structs.push(Struct {
                doc: "State variables (codes, bit 0 = least significant bit).".into(),
                name: "State".into(),
                fields: fields(&[PortRole::State]),
            });
            structs.push(Struct {
                doc: "Uncontrollable inputs of one tick (codes).".into(),
                name: "Inputs".into(),
                fields: fields(&[PortRole::Input]),
            });
        } else {
            structs.push(Struct {
                doc: "State variables and uncontrollable inputs (codes, bit 0 = least significant bit).".into(),
                name: "Inputs".into(),
                fields: fields(&[PortRole::State, PortRole::Input]),
            });
        }
        structs.push(Struct {
            doc: "Controllable variables chosen by the controller (codes).".into(),
            name: "Outputs".into(),
            fields: fields(&[PortRole::Control]),
        });
        let mut body = vec!["let _ = i;".to_string()];
        for step in nl.schedule() {
            body.push(match step {
                Step::Control(a) => format!(
                    "let dcs_c{}_{}: bool = {};",
                    a.bit.port,
                    a.bit.bit,
                    net(nl, ports, a.net)
                ),
                Step::Mux(k, m) => format!(
                    "let dcs_n{k}: bool = if {} {{ {} }} else {{ {} }};",
                    bit(nl, ports, m.sel),
                    net(nl, ports, m.hi),
                    net(nl, ports, m.lo)
                ),
            });
        }
        let mut out_fields = Vec::new();
        for (i, p) in nl.ports.iter().enumerate() {
            if p.role == PortRole::Control {
                out_fields.push(format!(
                    "{}: {}",
                    ports[i],
                    pack(p.width, |b| format!("dcs_c{i}_{b}"))
                ));
            }
        }
        let mut funcs = Vec::new();
        if seq {
            for a in &nl.next {
                body.push(format!(
                    "let dcs_t{}_{}: bool = {};",
                    a.bit.port,
                    a.bit.bit,
                    net(nl, ports, a.net)
                ));
            }
            let mut k = 0;
            let mut reset_fields = Vec::new();
            for (i, p) in nl.ports.iter().enumerate() {
                if p.role == PortRole::State {
                    body.push(format!(
                        "s.{} = {};",
                        ports[i],
                        pack(p.width, |b| format!("dcs_t{i}_{b}"))
                    ));
                    let c: u64 = nl
                        .reset
                        .get(k)
                        .map(|v| {
                            v.iter()
                                .enumerate()
                                .filter(|(j, b)| **b && *j < 64)
                                .map(|(j, _)| 1u64 << j)
                                .sum()
                        })
                        .unwrap_or(0);
                    k += 1;
                    reset_fields.push(format!("{}: 0x{c:x}", ports[i]));
                }
            }
            funcs.push(Func {
                doc: "The initial state.".into(),
                sig: "reset() -> State".into(),
                body: vec![format!("State {{ {} }}", reset_fields.join(", "))],
            });
            body.push(format!("Outputs {{ {} }}", out_fields.join(", ")));
            funcs.push(Func {
                doc: "One tick: the controller's choice for state `s` and inputs `i`; `s` takes its next value.".into(),
                sig: "step(s: &mut State, i: &Inputs) -> Outputs".into(),
                body,
            });
        } else {
            body.push(format!("Outputs {{ {} }}", out_fields.join(", ")));
            funcs.push(Func {
                doc: "The controller: controllable values for the state and inputs in `i`.".into(),
                sig: "step(i: &Inputs) -> Outputs".into(),
                body,
            });
        }
        let view = View {
            name: name.to_string(),
            header: crate::verilog::header(nl, name, ports),
            structs,
            funcs,
        };
        Ok(vec![OutFile {
            name: format!("{name}.rs"),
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
        let field = |lsb: usize, w: usize| format!("dcs_field(hex, {lsb}, {w})");
        let mut body = Vec::new();
        let mut report = Vec::new();
        let mut post = Vec::new();
        if seq {
            body.push(format!("let rst = {} != 0;", field(0, 1)));
            body.push(format!("let tick = {} != 0;", field(1, 1)));
            body.push("let mut t = s;".to_string());
        }
        for f in v.fields.iter().filter(|f| !f.expected) {
            let Some(p) = f.port else { continue };
            let n = &ports[p];
            let t = uint(nl.ports[p].width);
            body.push(format!("i.{n} = {} as {t};", field(f.lsb, f.width)));
            report.push(format!("println!(\"  input  {n} = {{}}\", i.{n});"));
        }
        for f in v.fields.iter().filter(|f| f.expected) {
            let Some(p) = f.port else { continue };
            if nl.ports[p].role == PortRole::State {
                let n = &ports[p];
                let e = field(f.lsb, f.width);
                body.push(format!("if s.{n} as u64 != {e} {{ bad = true; }}"));
                report.push(format!(
                    "println!(\"  state  {n}: expected {{}}, got {{}}\", {e}, s.{n});"
                ));
            }
        }
        body.push(if seq {
            "let out = dcs::step(&mut t, &i);".to_string()
        } else {
            "let out = dcs::step(&i);".to_string()
        });
        for f in v.fields.iter().filter(|f| f.expected) {
            let Some(p) = f.port else { continue };
            if nl.ports[p].role == PortRole::Control {
                let n = &ports[p];
                let e = field(f.lsb, f.width);
                body.push(format!("if out.{n} as u64 != {e} {{ bad = true; }}"));
                report.push(format!(
                    "println!(\"  output {n}: expected {{}}, got {{}}\", {e}, out.{n});"
                ));
            }
        }
        if seq {
            post.push("if rst { s = dcs::reset(); } else if tick { s = t; }".to_string());
        } else {
            post.push("let _ = &out;".to_string());
        }
        let view = TbView {
            name: name.to_string(),
            vectors: format!("{name}.vectors.hex"),
            layout: crate::verilog::layout(nl, ports, v),
            count: v.rows.len(),
            seq,
            body,
            report,
            post,
        };
        Ok(vec![OutFile {
            name: format!("{name}_tb.rs"),
            text: view.render()?,
        }])
    }
}
