//! `hdlgen --target c --c-lowering composed`: the evaluation of `synth::CompiledController`
//! in C. The netlist's outputs (controller bits, and for `seq` the next-state bits) are
//! split into independent components (outputs that share no tested variable), and each
//! component gets the form the software controller would choose for it
//! ([`synth::BlockTable::choose`]: block size 6..8, fewest steps within the table budget;
//! [`synth::BlockTable::truth_table`] when it has at most [`synth::TRUTH_LEVELS`] tested
//! bits):
//!
//! - a truth table, one `static const` entry per assignment of the component's tested bits,
//!   output `i` at bit `i` of the entry: one load per component per tick, no walk;
//! - else, for two or more outputs, a vector table ([`synth::VectorTable`]): one walk over
//!   the component's compact word of tested bits ends at a row holding all its outputs;
//! - else a k-ary block table walked from each output's root over the compact word, as in
//!   `--c-lowering table` but with the chosen k.
//!
//! Components whose tables are equal (two copies of one controller over different
//! variables, such as the two axes of `uav_attitude`) share one array. The netlist must be
//! composed (`--lowering flat` or `direct`, where no output reads a controller bit); for
//! `chained`, or a component over more than 64 tested bits, the caller emits
//! `--c-lowering table` instead. The plan (components, tables) is [`crate::composed::Plan`],
//! shared with `--verilog-lowering composed`; this file adds the byte-wise gather and the C.

use crate::c::uint;
use crate::c_walk::{initializer, preamble};
use crate::composed::{gather_plan, Array, Form, Gather, Plan, START_BITS};
use crate::netlist::{Netlist, PortRole, Style};
use std::collections::{BTreeSet, HashMap};

/// The multiplier that packs bit 0 of each byte of a word into its top byte (byte `i` to
/// bit `56 + 7 - i`): the partial products are distinct powers of two, so nothing carries.
const PACK_BYTES: u64 = 0x8040201008040201;

/// The composed lowering of one design.
pub(crate) struct Composed<'a> {
    nl: &'a Netlist,
    name: String,
    ports: &'a [String],
    plan: Plan,
    /// How each component's compact word is gathered.
    gathers: Vec<Vec<Gather>>,
    /// Gather tables: the compact bits of each value of a port byte.
    luts: Vec<(&'static str, Vec<u64>)>,
}

/// The link a walk from `root` reaches in one step of `k` bits of compact word `word` over
/// array `arr` (C): `arr[<root's first child> + window]`.
fn first_step(arr: &str, word: &str, root: u32, k: u32) -> String {
    let mask = (1u32 << k) - 1;
    let start = root & ((1 << START_BITS) - 1);
    let window = if start == 0 {
        format!("{word} & {mask}u")
    } else {
        format!("({word} >> {start}) & {mask}u")
    };
    format!("{arr}[{}u + (unsigned)({window})]", root >> START_BITS)
}

impl<'a> Composed<'a> {
    /// None when the netlist is not composed (some node tests a controller bit), lacks BDD
    /// variables for its ports, or a component does not fit (over 64 tested bits, or a
    /// table over the link format).
    pub(crate) fn new(nl: &'a Netlist, name: &str, ports: &'a [String]) -> Option<Self> {
        let plan = Plan::new(nl)?;
        let mut luts: Vec<(&'static str, Vec<u64>)> = Vec::new();
        let gathers = plan
            .comps
            .iter()
            .map(|c| {
                let ty = uint(c.places.len());
                gather_plan(nl, &c.places, true, &mut |table, _| match luts
                    .iter()
                    .position(|(t, v)| *t == ty && *v == table)
                {
                    Some(i) => i,
                    None => {
                        luts.push((ty, table));
                        luts.len() - 1
                    }
                })
            })
            .collect();
        Some(Composed {
            nl,
            name: name.to_string(),
            ports,
            plan,
            gathers,
            luts,
        })
    }

    fn array_name(&self, a: usize) -> String {
        match self.plan.arrays.get(a) {
            Some(Array::Truth { .. }) => format!("{}_tt{a}", self.name),
            _ => format!("{}_tab{a}", self.name),
        }
    }

    /// The arrays and walk functions (after the `#include`).
    pub(crate) fn prelude(&self) -> Vec<String> {
        if self.plan.arrays.is_empty() {
            return vec![
                String::new(),
                "/* hdlgen --c-lowering composed: every output is a constant. */".into(),
            ];
        }
        let n = &self.name;
        let mut l = vec![
            String::new(),
            "/* hdlgen --c-lowering composed: the composed controller, per independent component"
                .into(),
            " * of outputs, as a truth table (entry c = the outputs under the tested bits c) or a"
                .into(),
            " * k-ary block table (a link is entry << (8 + k) | start: link >> 8 is the entry's"
                .into(),
            " * first child, the low 8 bits the level where its window starts in c; entries 0 and"
                .into(),
            " * 1 are false and true), or a k-ary vector table, one walk for all the outputs of"
                .into(),
            " * the component (positions 0 .. rows - 1 hold the terminals' rows, output i at bit i,"
                .into(),
            " * then the entries' children; a link is position << 8 | start).".into(),
        ];
        for (j, c) in self.plan.comps.iter().enumerate() {
            let what = match (&c.form, self.plan.arrays.get(c.array)) {
                (Form::Truth, Some(Array::Truth { width, entries })) => {
                    format!("truth table, {} x {}", entries.len(), uint(*width))
                }
                (Form::Walk { k, .. }, Some(Array::Links { links, .. })) => {
                    format!("{k}-bit block table, {} links", links.len())
                }
                (Form::Vector { k, steps, .. }, Some(Array::Vector { rows, links, .. })) => {
                    format!(
                        "{k}-bit vector table, {rows} rows and {} links, walks of at most {steps} steps",
                        links.len() - rows
                    )
                }
                _ => String::new(),
            };
            l.push(format!(
                " * component {j}: {} outputs over {} tested bits, {what} ({}).",
                c.outs.len(),
                c.places.len(),
                self.array_name(c.array)
            ));
        }
        l.push(" */".into());
        let mut ks = BTreeSet::new();
        let mut vks = BTreeSet::new();
        for (a, arr) in self.plan.arrays.iter().enumerate() {
            let (ty, values): (&str, Vec<u64>) = match arr {
                Array::Truth { width, entries } => (uint(*width), entries.clone()),
                Array::Links { k, links } => {
                    ks.insert(*k);
                    ("uint32_t", links.iter().map(|x| u64::from(*x)).collect())
                }
                Array::Vector { k, links, .. } => {
                    vks.insert(*k);
                    ("uint32_t", links.iter().map(|x| u64::from(*x)).collect())
                }
            };
            let suffix = if ty == "uint64_t" { "ull" } else { "u" };
            l.push(format!(
                "static const {ty} {}[{}] = {{",
                self.array_name(a),
                values.len()
            ));
            initializer(&mut l, values.iter().map(|v| format!("{v}{suffix}")));
        }
        for (i, (ty, values)) in self.luts.iter().enumerate() {
            let suffix = if *ty == "uint64_t" { "ull" } else { "u" };
            l.push(format!("static const {ty} {n}_lut{i}[256] = {{"));
            initializer(&mut l, values.iter().map(|v| format!("{v}{suffix}")));
        }
        for k in ks {
            let shift = START_BITS + k;
            l.push(format!(
                "static unsigned {n}_walk{k}(const uint32_t *tab, const uint64_t c, uint32_t at)"
            ));
            l.push("{".into());
            l.push(format!("    while (at >= {}u) {{", 2u32 << shift));
            l.push(format!(
                "        at = tab[(at >> {START_BITS}) + (unsigned)((c >> (at & 63u)) & {}u)];",
                (1u32 << k) - 1
            ));
            l.push("    }".into());
            l.push(format!("    return at >= {}u;", 1u32 << shift));
            l.push("}".into());
        }
        for k in vks {
            l.push(format!(
                "static uint32_t {n}_vwalk{k}(const uint32_t *tab, const uint64_t c, uint32_t at, const uint32_t end)"
            ));
            l.push("{".into());
            l.push("    while (at >= end) {".into());
            l.push(format!(
                "        at = tab[(at >> {START_BITS}) + (unsigned)((c >> (at & 63u)) & {}u)];",
                (1u32 << k) - 1
            ));
            l.push("    }".into());
            l.push(format!("    return tab[at >> {START_BITS}];"));
            l.push("}".into());
        }
        l
    }

    /// The field of port `port` in the step function's arguments.
    fn field(&self, port: usize) -> String {
        let seq = self.nl.style == Style::Seq;
        let src = match self.nl.ports.get(port).map(|p| p.role) {
            Some(PortRole::State) if seq => "s",
            _ => "in",
        };
        format!("{src}->{}", self.ports.get(port).map_or("", |s| s.as_str()))
    }

    /// One gather term (a `uint64_t` expression).
    fn term(&self, g: &Gather) -> String {
        match *g {
            Gather::Run { port, bit, len, q } => {
                let f = self.field(port);
                let shifted = if bit == 0 {
                    format!("(uint64_t){f}")
                } else {
                    format!("((uint64_t){f} >> {bit})")
                };
                let mask = if len >= 64 {
                    String::new()
                } else {
                    format!(" & 0x{:x}u", (1u64 << len) - 1)
                };
                format!("(({shifted}{mask}) << {q})")
            }
            Gather::Lut {
                port, byte, lut, ..
            } => {
                let f = self.field(port);
                let narrow = self.nl.ports.get(port).is_some_and(|p| p.width <= 8);
                let idx = if narrow {
                    f
                } else {
                    format!("(unsigned)(({f} >> {}) & 255u)", byte * 8)
                };
                format!("(uint64_t){}_lut{lut}[{idx}]", self.name)
            }
            Gather::Bools { ref ports, lut } => {
                let word: Vec<String> = ports
                    .iter()
                    .enumerate()
                    .map(|(i, p)| match i {
                        0 => format!("(uint64_t){}", self.field(*p)),
                        _ => format!("(uint64_t){} << {}", self.field(*p), 8 * i),
                    })
                    .collect();
                format!(
                    "(uint64_t){}_lut{lut}[(unsigned)((({}) & 0x0101010101010101ull) * 0x{PACK_BYTES:x}ull >> 56)]",
                    self.name,
                    word.join(" | ")
                )
            }
        }
    }

    /// The ports that a component's row holds whole ([`crate::composed::Comp::field`]):
    /// `(next, port)` to the row and its first bit.
    fn whole_ports(&self) -> HashMap<(bool, usize), (usize, usize)> {
        let seq = self.nl.style == Style::Seq;
        let mut whole = HashMap::new();
        for (j, c) in self.plan.comps.iter().enumerate() {
            if matches!(c.form, Form::Walk { .. }) {
                continue;
            }
            for (i, p) in self.nl.ports.iter().enumerate() {
                let next = match p.role {
                    PortRole::Control => false,
                    PortRole::State if seq => true,
                    _ => continue,
                };
                if let Some(first) = c.field(i, p.width, next) {
                    whole.insert((next, i), (j, first));
                }
            }
        }
        whole
    }

    /// The stores of the ports of `role` into `dest`: whole from a row, else bit by bit
    /// from the one-bit values named `prefix<port>_<bit>`.
    fn store(
        &self,
        lines: &mut Vec<String>,
        whole: &HashMap<(bool, usize), (usize, usize)>,
        role: PortRole,
        dest: &str,
        prefix: &str,
    ) {
        let next = role == PortRole::State;
        for (i, p) in self
            .nl
            .ports
            .iter()
            .enumerate()
            .filter(|(_, p)| p.role == role)
        {
            let field = self.ports.get(i).map_or("", |s| s.as_str());
            let value = match whole.get(&(next, i)) {
                Some(&(j, first)) => {
                    let shifted = if first == 0 {
                        format!("e{j}")
                    } else {
                        format!("(e{j} >> {first})")
                    };
                    let mask = if p.width >= 64 {
                        String::new()
                    } else {
                        format!(" & 0x{:x}u", (1u64 << p.width) - 1)
                    };
                    format!("({})({shifted}{mask})", uint(p.width))
                }
                None => crate::c::pack(p.width, |b| format!("{prefix}{i}_{b}")),
            };
            lines.push(format!("{dest}->{field} = {value};"));
        }
    }

    /// The body of the step function.
    pub(crate) fn body(&self) -> Vec<String> {
        let nl = self.nl;
        let whole = self.whole_ports();
        let is_whole = |o: &crate::composed::Out| {
            let (next, port, _) = o.key();
            whole.contains_key(&(next, port))
        };
        let mut lines = preamble(nl);
        for (v, b) in &self.plan.consts {
            lines.push(format!("const unsigned {} = {}u;", v.name(), u8::from(*b)));
        }
        for (j, (c, gather)) in self.plan.comps.iter().zip(&self.gathers).enumerate() {
            let word = format!("c{j}");
            let terms: Vec<String> = gather.iter().map(|g| self.term(g)).collect();
            lines.push(format!(
                "const uint64_t {word} = {};",
                if terms.is_empty() {
                    "0u".to_string()
                } else {
                    terms.join(" | ")
                }
            ));
            let arr = self.array_name(c.array);
            match (&c.form, self.plan.arrays.get(c.array)) {
                (Form::Truth, Some(Array::Truth { width, .. })) => {
                    let ty = uint(*width);
                    lines.push(format!("const {ty} e{j} = {arr}[{word}];"));
                    for (i, o) in c.outs.iter().enumerate().filter(|(_, o)| !is_whole(o)) {
                        lines.push(format!(
                            "const unsigned {} = (unsigned)(e{j} >> {i}) & 1u;",
                            o.name()
                        ));
                    }
                }
                (Form::Walk { k, roots, .. }, _) => {
                    // The first step of every walk taken here (a root is never a terminal,
                    // and its window is known): its load does not wait for the loop, which
                    // makes `uav_attitude` 16 % faster (gcc -O3).
                    for (v, r) in c.outs.iter().map(|o| o.name()).zip(roots) {
                        lines.push(format!(
                            "const unsigned {v} = {}_walk{k}({arr}, {word}, {});",
                            self.name,
                            first_step(&arr, &word, *r, *k)
                        ));
                    }
                }
                (Form::Vector { k, root, end, .. }, _) => {
                    // The first step taken here, as for the block walks.
                    lines.push(format!(
                        "const uint32_t e{j} = {}_vwalk{k}({arr}, {word}, {}, {end}u);",
                        self.name,
                        first_step(&arr, &word, *root, *k)
                    ));
                    for (i, o) in c.outs.iter().enumerate().filter(|(_, o)| !is_whole(o)) {
                        lines.push(format!(
                            "const unsigned {} = (unsigned)(e{j} >> {i}) & 1u;",
                            o.name()
                        ));
                    }
                }
                _ => {}
            }
        }
        self.store(&mut lines, &whole, PortRole::Control, "out", "dcs_c");
        if nl.style == Style::Seq {
            self.store(&mut lines, &whole, PortRole::State, "s", "dcs_t");
        }
        lines
    }
}
