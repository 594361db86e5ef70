//! C99: a header and a source with a step function (no malloc, no recursion;
//! `gcc -std=c99 -Wall -Wextra -Werror -pedantic` clean).

use crate::backend::{Backend, CLowering, OutFile, Target};
use crate::netlist::{BitRef, Net, Netlist, PortRole, Step, Style};
use crate::vectors::Vectors;
use crate::GenError;
use askama::Template;

/// The C backend.
pub struct C {
    /// Straight-line muxes, node-table walks, block tables or the composed form.
    pub(crate) lowering: CLowering,
}

struct Struct {
    doc: String,
    name: String,
    fields: Vec<String>,
}

#[derive(Template)]
#[template(path = "c/design.h", escape = "none")]
struct HeaderView {
    header: Vec<String>,
    guard: String,
    structs: Vec<Struct>,
    protos: Vec<(String, String)>,
}

struct Func {
    sig: String,
    body: Vec<String>,
}

#[derive(Template)]
#[template(path = "c/design.c", escape = "none")]
struct SourceView {
    name: String,
    prelude: Vec<String>,
    funcs: Vec<Func>,
}

#[derive(Template)]
#[template(path = "c/tb.c", escape = "none")]
struct TbView {
    name: String,
    vectors: String,
    layout: String,
    count: usize,
    line_len: usize,
    seq: bool,
    state_t: String,
    reset_call: String,
    in_t: String,
    out_t: String,
    body: Vec<String>,
    report: Vec<String>,
    post: Vec<String>,
}

/// The smallest unsigned type holding `width` bits.
pub(crate) fn uint(width: usize) -> &'static str {
    match width {
        0..=8 => "uint8_t",
        9..=16 => "uint16_t",
        17..=32 => "uint32_t",
        _ => "uint64_t",
    }
}

fn bit(nl: &Netlist, ports: &[String], b: BitRef) -> String {
    let p = &nl.ports[b.port];
    match (p.role, nl.style) {
        (PortRole::Control, _) => format!("dcs_c{}_{}", b.port, b.bit),
        (PortRole::State, Style::Seq) => {
            format!("((unsigned)(s->{} >> {}) & 1u)", ports[b.port], b.bit)
        }
        _ => format!("((unsigned)(in->{} >> {}) & 1u)", ports[b.port], b.bit),
    }
}

fn net(nl: &Netlist, ports: &[String], n: Net) -> String {
    match n {
        Net::Const(false) => "0u".into(),
        Net::Const(true) => "1u".into(),
        Net::Bit(b) => bit(nl, ports, b),
        Net::Mux(i) => format!("dcs_n{i}"),
    }
}

/// `(T)(((T)w0 << 0) | ((T)w1 << 1) ...)` from one-bit wire names.
pub(crate) fn pack(width: usize, wire: impl Fn(usize) -> String) -> String {
    let t = uint(width);
    let terms: Vec<String> = (0..width)
        .map(|b| format!("(({t}){} << {b})", wire(b)))
        .collect();
    if terms.is_empty() {
        return "0u".into();
    }
    format!("({t})({})", terms.join(" | "))
}

fn fields(nl: &Netlist, ports: &[String], roles: &[PortRole]) -> Vec<String> {
    let mut f: Vec<String> = nl
        .ports
        .iter()
        .zip(ports)
        .filter(|(p, _)| roles.contains(&p.role))
        .map(|(p, n)| format!("{} {n}", uint(p.width)))
        .collect();
    if f.is_empty() {
        // C99 forbids empty structs.
        f.push("uint8_t dcs_unused".into());
    }
    f
}

/// Type names of a design: state, inputs, outputs.
fn types(name: &str) -> (String, String, String) {
    (
        format!("{name}_state"),
        format!("{name}_in"),
        format!("{name}_out"),
    )
}

/// The statements computing every mux, controller bit and (seq) next-state bit, in order.
fn body(nl: &Netlist, ports: &[String]) -> Vec<String> {
    let mut lines = vec!["(void)in;".to_string()];
    if nl.style == Style::Seq {
        lines.push("(void)s;".into());
    }
    for step in nl.schedule() {
        lines.push(match step {
            Step::Control(a) => format!(
                "const unsigned dcs_c{}_{} = {};",
                a.bit.port,
                a.bit.bit,
                net(nl, ports, a.net)
            ),
            Step::Mux(i, m) => format!(
                "const unsigned dcs_n{i} = {} ? {} : {};",
                bit(nl, ports, m.sel),
                net(nl, ports, m.hi),
                net(nl, ports, m.lo)
            ),
        });
    }
    for (i, p) in nl.ports.iter().enumerate() {
        if p.role == PortRole::Control {
            lines.push(format!(
                "out->{} = {};",
                ports[i],
                pack(p.width, |b| format!("dcs_c{i}_{b}"))
            ));
        }
    }
    if nl.style == Style::Seq {
        for a in &nl.next {
            lines.push(format!(
                "const unsigned dcs_t{}_{} = {};",
                a.bit.port,
                a.bit.bit,
                net(nl, ports, a.net)
            ));
        }
        for (i, p) in nl.ports.iter().enumerate() {
            if p.role == PortRole::State {
                lines.push(format!(
                    "s->{} = {};",
                    ports[i],
                    pack(p.width, |b| format!("dcs_t{i}_{b}"))
                ));
            }
        }
    }
    lines
}

fn code(bits: &[bool]) -> u64 {
    bits.iter()
        .enumerate()
        .filter(|(i, b)| **b && *i < 64)
        .map(|(i, _)| 1u64 << i)
        .sum()
}

impl C {
    /// The header and the source.
    fn files(
        &self,
        h: HeaderView,
        name: &str,
        prelude: Vec<String>,
        funcs: Vec<Func>,
    ) -> Result<Vec<OutFile>, GenError> {
        let s = SourceView {
            name: name.to_string(),
            prelude,
            funcs,
        };
        Ok(vec![
            OutFile {
                name: format!("{name}.h"),
                text: h.render()?,
            },
            OutFile {
                name: format!("{name}.c"),
                text: s.render()?,
            },
        ])
    }
}

impl Backend for C {
    fn target(&self) -> Target {
        Target::C
    }

    fn design(&self, nl: &Netlist, name: &str, ports: &[String]) -> Result<Vec<OutFile>, GenError> {
        let (state_t, in_t, out_t) = types(name);
        let seq = nl.style == Style::Seq;
        let mut structs = Vec::new();
        let mut protos = Vec::new();
        let mut funcs = Vec::new();
        if seq {
            structs.push(Struct {
                doc: "State variables (codes, bit 0 = least significant bit).".into(),
                name: state_t.clone(),
                fields: fields(nl, ports, &[PortRole::State]),
            });
            structs.push(Struct {
                doc: "Uncontrollable inputs of one tick (codes).".into(),
                name: in_t.clone(),
                fields: fields(nl, ports, &[PortRole::Input]),
            });
        } else {
            structs.push(Struct {
                doc: "State variables and uncontrollable inputs (codes, bit 0 = least significant bit).".into(),
                name: in_t.clone(),
                fields: fields(nl, ports, &[PortRole::State, PortRole::Input]),
            });
        }
        structs.push(Struct {
            doc: "Controllable variables chosen by the controller (codes).".into(),
            name: out_t.clone(),
            fields: fields(nl, ports, &[PortRole::Control]),
        });
        if seq {
            let sig = format!("void {name}_reset({state_t} *s)");
            let mut k = 0;
            let mut b = Vec::new();
            for (i, p) in nl.ports.iter().enumerate() {
                if p.role == PortRole::State {
                    let c = code(nl.reset.get(k).map(|v| v.as_slice()).unwrap_or(&[]));
                    k += 1;
                    b.push(format!("s->{} = ({})0x{c:x}u;", ports[i], uint(p.width)));
                }
            }
            if b.is_empty() {
                b.push("s->dcs_unused = 0u;".into());
            }
            protos.push(("Load the initial state.".to_string(), sig.clone()));
            funcs.push(Func { sig, body: b });
            let sig = format!("void {name}_step({state_t} *s, const {in_t} *in, {out_t} *out)");
            protos.push((
                "One tick: the controller's choice for state *s and inputs *in goes to *out, then *s takes its next value.".to_string(),
                sig.clone(),
            ));
            funcs.push(Func {
                sig,
                body: body(nl, ports),
            });
        } else {
            let sig = format!("void {name}_step(const {in_t} *in, {out_t} *out)");
            protos.push((
                "The controller: controllable values for the state and inputs in *in.".to_string(),
                sig.clone(),
            ));
            funcs.push(Func {
                sig,
                body: body(nl, ports),
            });
        }
        let h = HeaderView {
            header: crate::verilog::header(nl, name, ports),
            guard: format!("{}_H", name.to_ascii_uppercase()),
            structs,
            protos,
        };
        let composed = match self.lowering {
            CLowering::Composed => crate::c_composed::Composed::new(nl, name, ports),
            _ => None,
        };
        if let Some(t) = composed {
            for f in &mut funcs {
                if f.sig.contains("_step(") {
                    f.body = t.body();
                }
            }
            return self.files(h, name, t.prelude(), funcs);
        }
        let table = match self.lowering {
            CLowering::Table | CLowering::Composed => crate::c_walk::Table::new(nl, name, ports),
            _ => None,
        };
        let prelude = match (self.lowering, table) {
            (_, Some(t)) => {
                for f in &mut funcs {
                    if f.sig.contains("_step(") {
                        f.body = t.body();
                    }
                }
                t.prelude()
            }
            (CLowering::Muxes, None) => Vec::new(),
            (CLowering::Walk | CLowering::Table | CLowering::Composed, None) => {
                let w = crate::c_walk::Walk::new(nl, name, ports);
                for f in &mut funcs {
                    if f.sig.contains("_step(") {
                        f.body = w.body();
                    }
                }
                w.prelude()
            }
        };
        self.files(h, name, prelude, funcs)
    }

    fn testbench(
        &self,
        nl: &Netlist,
        name: &str,
        ports: &[String],
        v: &Vectors,
    ) -> Result<Vec<OutFile>, GenError> {
        let (state_t, in_t, out_t) = types(name);
        let seq = nl.style == Style::Seq;
        let mut body = Vec::new();
        let mut report = Vec::new();
        let mut post = Vec::new();
        let field = |lsb: usize, w: usize| format!("dcs_field(line, len, {lsb}, {w})");
        if seq {
            body.push(format!("const unsigned rst = (unsigned){};", field(0, 1)));
            body.push(format!("const unsigned tick = (unsigned){};", field(1, 1)));
            body.push(format!("{state_t} t = s;"));
        }
        for f in &v.fields {
            let Some(p) = f.port else { continue };
            let port = &nl.ports[p];
            let n = &ports[p];
            if !f.expected {
                body.push(format!(
                    "in.{n} = ({}){};",
                    uint(port.width),
                    field(f.lsb, f.width)
                ));
                report.push(format!(
                    "printf(\"  input  {n} = %llu\\n\", (unsigned long long)in.{n});"
                ));
            }
        }
        for f in &v.fields {
            let Some(p) = f.port else { continue };
            if f.expected && nl.ports[p].role == PortRole::State {
                let n = &ports[p];
                body.push(format!(
                    "if (s.{n} != {}) {{ bad = 1; }}",
                    field(f.lsb, f.width)
                ));
                report.push(format!(
                    "printf(\"  state  {n}: expected %llu, got %llu\\n\", (unsigned long long){}, (unsigned long long)s.{n});",
                    field(f.lsb, f.width)
                ));
            }
        }
        body.push(if seq {
            format!("{name}_step(&t, &in, &out);")
        } else {
            format!("{name}_step(&in, &out);")
        });
        for f in &v.fields {
            let Some(p) = f.port else { continue };
            if f.expected && nl.ports[p].role == PortRole::Control {
                let n = &ports[p];
                body.push(format!(
                    "if (out.{n} != {}) {{ bad = 1; }}",
                    field(f.lsb, f.width)
                ));
                report.push(format!(
                    "printf(\"  output {n}: expected %llu, got %llu\\n\", (unsigned long long){}, (unsigned long long)out.{n});",
                    field(f.lsb, f.width)
                ));
            }
        }
        if seq {
            post.push(format!(
                "if (rst) {{ {name}_reset(&s); }} else if (tick) {{ s = t; }}"
            ));
        }
        let view = TbView {
            name: name.to_string(),
            vectors: format!("{name}.vectors.hex"),
            layout: crate::verilog::layout(nl, ports, v),
            count: v.rows.len(),
            line_len: v.width / 4 + 16,
            seq,
            state_t,
            reset_call: format!("{name}_reset(&s);"),
            in_t,
            out_t,
            body,
            report,
            post,
        };
        Ok(vec![OutFile {
            name: format!("{name}_tb.c"),
            text: view.render()?,
        }])
    }
}
