//! `hdlgen --target verilog --verilog-lowering composed`: the composed plan
//! ([`crate::composed::Plan`], what `--c-lowering composed` and the software controller
//! evaluate) in Verilog-2005. Per independent component of outputs, the component's tested
//! bits are gathered into its compact word: concatenated (wiring only) when each port's
//! tested bits go to consecutive levels, else the ports whose bits scatter are looked up in
//! small gather ROMs (one entry per value of the port, or of its byte: what the C's
//! look-up tables hold) and OR-ed with the shifted runs of the others. Then
//!
//! - a truth table is a ROM (`reg` array written by an `initial` block, one entry per value
//!   of the compact word) read once: output `i` is bit `i` of the entry;
//! - a block table is a ROM of links (`entry << (8 + k) | start`) and each output's walk is
//!   unrolled to its longest path: step `s` reads the link of step `s - 1` and takes the
//!   child of the `k` bits of the word at the link's start level; the constants (entries 0
//!   and 1) point to themselves, so a walk that ends early stays put;
//! - a vector table (a component of two or more outputs) is one such walk for all of them,
//!   each step a mux that keeps a terminal's link (a walk that ended early; entry links
//!   carry a flag bit in the ROM, so the test is one bit, not a comparison), and the row at
//!   the terminal's position holds output `i` at bit `i`. The ROM is written
//!   one 2^k-link row (one entry) per statement and unpacked by a loop at time 0: one
//!   statement per link would cost Verilator and the C++ compiler minutes for the ~1.2 M
//!   links of `uav_altitude` (measured: verilator 75 s, g++ -O0 over 4 min), the rows take
//!   seconds.
//!
//! The ports, port map, registers (seq: synchronous reset to the initial state, tick
//! enable) and registered outputs are those of the mux design.

use crate::composed::{gather_plan, Array, Form, Gather, Out, Plan, START_BITS};
use crate::hdl_body::{body, Body, Spelling};
use crate::netlist::{BitRef, Netlist, PortRole, Style};
use std::fmt::Write as _;

/// The bit of a vector-table link in the ROM that marks an entry (the walk goes on) rather
/// than a terminal: a start level (at most 64 + 8 bits of compact word) takes bits 0 to 6.
const ENTRY_BIT: u32 = 7;

/// One ROM written by an `initial` block.
pub(crate) struct Rom {
    /// What it holds (a comment).
    pub comment: String,
    /// `reg [msb:0] name [0:last];`
    pub decl: String,
    /// Row array (block tables): its declaration, or None.
    pub rows_decl: Option<String>,
    /// The loop variable (block tables).
    pub var: Option<String>,
    /// Statements of the `initial` block.
    pub init: Vec<String>,
}

/// Everything of a composed design below its port list.
pub(crate) struct ComposedBody {
    /// Registers, registered outputs and port assignments of the mux design's body.
    pub base: Body,
    /// The ROMs.
    pub roms: Vec<Rom>,
    /// Comment lines describing the components.
    pub notes: Vec<String>,
    /// Wire declarations (`[msb:0] name` or `name`).
    pub wires: Vec<String>,
    /// Continuous assignments (target, source).
    pub assigns: Vec<(String, String)>,
}

/// Bits needed to index `n` positions (at least 1).
fn index_bits(n: usize) -> usize {
    let mut b = 1;
    while (1usize << b) < n {
        b += 1;
    }
    b
}

/// A `width`-bit hex literal of the bits `words` (32 bits each, least significant first).
fn hex32(width: usize, words: &[u32]) -> String {
    let mut s = format!("{width}'h");
    for w in words.iter().rev() {
        let _ = write!(s, "{w:08x}");
    }
    s
}

/// The `ib`-bit ROM index a walk from link `root` reaches in one step of `k` bits of the
/// compact word `word`: the root entry's first child plus the window.
fn first_index(ib: usize, k: usize, word: &str, root: u32) -> String {
    let start = root & ((1 << START_BITS) - 1);
    format!(
        "{ib}'d{} + {{{}'d0, {word}[{start} +: {k}]}}",
        root >> START_BITS,
        ib - k
    )
}

/// A ROM of `width`-bit `entries`, one `initial` statement per entry.
fn entry_rom(name: String, comment: String, width: usize, entries: &[u64]) -> Rom {
    let digits = width.div_ceil(4);
    Rom {
        comment,
        decl: format!("reg [{}:0] {name} [0:{}]", width - 1, entries.len() - 1),
        rows_decl: None,
        var: None,
        init: entries
            .iter()
            .enumerate()
            .map(|(i, e)| format!("{name}[{i}] = {width}'h{e:0digits$x};"))
            .collect(),
    }
}

/// The `width`-bit compact word of `places` (bit `q` = port bit `places[q]`, zero above
/// them): the concatenation of the bits when every port's tested bits are runs going to
/// consecutive levels, else ([`gather_plan`]) the OR of shifted runs and of look-ups in
/// gather ROMs (added to `gathers`, shared when equal) for the ports whose bits scatter:
/// Verilator reads a ROM entry instead of shifting and masking each bit (`uav_mutex`:
/// 31 fewer instructions per `eval`, of 157).
fn gather(
    nl: &Netlist,
    ports: &[String],
    sp: &impl Spelling,
    places: &[BitRef],
    width: usize,
    gathers: &mut Vec<(usize, Vec<u64>)>,
) -> String {
    let plan = gather_plan(nl, places, false, &mut |table, n| {
        let table: Vec<u64> = table.into_iter().take(1 << n).collect();
        match gathers.iter().position(|(w, t)| *w == width && *t == table) {
            Some(i) => i,
            None => {
                gathers.push((width, table));
                gathers.len() - 1
            }
        }
    });
    let vector = |port: usize| match nl.ports.get(port).map(|p| p.role) {
        Some(PortRole::State) if nl.style == Style::Seq => format!("dcs_s{port}"),
        _ => ports.get(port).cloned().unwrap_or_default(),
    };
    if plan.iter().all(|g| matches!(g, Gather::Run { .. })) {
        let mut bits: Vec<String> = places
            .iter()
            .rev()
            .map(|b| crate::hdl_body::bit(nl, ports, sp, *b))
            .collect();
        if width > places.len() {
            bits.insert(0, format!("{}'d0", width - places.len()));
        }
        return format!("{{{}}}", bits.join(", "));
    }
    let terms: Vec<String> = plan
        .iter()
        .filter_map(|g| match *g {
            Gather::Run { port, bit, len, q } => {
                let x = format!("{}[{bit} +: {len}]", vector(port));
                let x = if width > len {
                    format!("{{{}'d0, {x}}}", width - len)
                } else {
                    x
                };
                Some(if q == 0 { x } else { format!("({x} << {q})") })
            }
            Gather::Lut {
                port,
                byte,
                bits,
                lut,
            } => {
                let whole = byte == 0 && nl.ports.get(port).is_some_and(|p| p.width == bits);
                let index = if whole {
                    vector(port)
                } else {
                    format!("{}[{} +: {bits}]", vector(port), 8 * byte)
                };
                Some(format!("dcs_g{lut}[{index}]"))
            }
            Gather::Bools { .. } => None,
        })
        .collect();
    terms.join(" | ")
}

/// The composed body of `nl`, or None when the netlist is not composed (the caller emits
/// the muxes).
pub(crate) fn composed_body(
    nl: &Netlist,
    ports: &[String],
    sp: &impl Spelling,
) -> Option<ComposedBody> {
    let plan = Plan::new(nl)?;
    let mut base = body(nl, ports, sp);
    // The mux network goes; the registers, registered outputs and port assignments stay.
    base.muxes.clear();
    base.wires.clear();
    base.assigns.retain(|(t, _)| !t.starts_with("dcs_c"));
    for ((_, src), a) in base.next.iter_mut().zip(&nl.next) {
        *src = Out::Next(a.bit).name();
    }
    let mut wires = Vec::new();
    let mut assigns = Vec::new();
    for a in &nl.controls {
        wires.push(Out::Control(a.bit).name());
    }
    if nl.style == Style::Seq {
        for a in &nl.next {
            wires.push(Out::Next(a.bit).name());
        }
    }
    for (o, v) in &plan.consts {
        assigns.push((o.name(), sp.constant(*v).to_string()));
    }
    let array_name = |a: usize| match plan.arrays.get(a) {
        Some(Array::Truth { .. }) => format!("dcs_tt{a}"),
        _ => format!("dcs_tab{a}"),
    };
    let mut notes = Vec::new();
    let mut gathers: Vec<(usize, Vec<u64>)> = Vec::new();
    for (j, c) in plan.comps.iter().enumerate() {
        let l = c.places.len();
        let arr = array_name(c.array);
        let what = match (&c.form, plan.arrays.get(c.array)) {
            (Form::Truth, Some(Array::Truth { width, entries })) => {
                format!("truth table, {} x {width} bits", entries.len())
            }
            (Form::Walk { k, depths, .. }, Some(Array::Links { links, .. })) => format!(
                "{k}-bit block table, {} links, walks of at most {} steps",
                links.len(),
                depths.iter().max().copied().unwrap_or(0)
            ),
            (Form::Vector { k, steps, .. }, Some(Array::Vector { rows, links, .. })) => format!(
                "{k}-bit vector table, {rows} rows and {} links, one walk of at most {steps} steps",
                links.len() - rows
            ),
            _ => String::new(),
        };
        notes.push(format!(
            "component {j}: {} outputs over {l} tested bits, {what} ({arr}).",
            c.outs.len()
        ));
        // The compact word, bit q = level q (block tables: k zero bits on top, so that a
        // window never reads past it).
        let top = match c.form {
            Form::Truth => 0,
            Form::Walk { k, .. } | Form::Vector { k, .. } => k as usize,
        };
        let word = format!("dcs_w{j}");
        let gathered = gather(nl, ports, sp, &c.places, l + top, &mut gathers);
        match (&c.form, plan.arrays.get(c.array)) {
            (Form::Truth, _) => {
                wires.push(format!("[{}:0] {word}", l - 1));
                assigns.push((word.clone(), gathered));
                for (i, o) in c.outs.iter().enumerate() {
                    assigns.push((o.name(), format!("{arr}[{word}][{i}]")));
                }
            }
            (Form::Walk { k, roots, depths }, Some(Array::Links { links, .. })) => {
                let k = *k as usize;
                wires.push(format!("[{}:0] {word}", l + k - 1));
                assigns.push((word.clone(), gathered));
                let ib = index_bits(links.len());
                let sb = index_bits(l + k);
                let shift = START_BITS as usize + k;
                let pad = |x: String| format!("{{{}'d0, {x}}}", ib - k);
                for (o, ((out, r), d)) in c.outs.iter().zip(roots).zip(depths).enumerate() {
                    if *d == 0 {
                        let v = (r >> shift) == 1;
                        assigns.push((out.name(), sp.constant(v).to_string()));
                        continue;
                    }
                    let step = |s: usize| format!("dcs_i{j}_{o}_{s}");
                    wires.push(format!("[{}:0] {}", ib - 1, step(1)));
                    assigns.push((step(1), first_index(ib, k, &word, *r)));
                    for s in 2..=*d {
                        let prev = format!("{arr}[{}]", step(s - 1));
                        wires.push(format!("[{}:0] {}", ib - 1, step(s)));
                        assigns.push((
                            step(s),
                            format!(
                                "{prev}[{}:{START_BITS}] + {}",
                                ib - 1 + START_BITS as usize,
                                pad(format!("{word}[{prev}[{}:0] +: {k}]", sb - 1))
                            ),
                        ));
                    }
                    assigns.push((out.name(), format!("{arr}[{}][{shift}]", step(*d))));
                }
            }
            (Form::Vector { k, root, steps, .. }, Some(Array::Vector { links, .. })) => {
                let k = *k as usize;
                wires.push(format!("[{}:0] {word}", l + k - 1));
                assigns.push((word.clone(), gathered));
                let ib = index_bits(links.len().next_multiple_of(1 << k));
                let sb = index_bits(l + k);
                let pad = |x: String| format!("{{{}'d0, {x}}}", ib - k);
                let hi = ib - 1 + START_BITS as usize;
                // `dcs_p<j>_<s>`: where the link after step `s` is; a walk that reached a
                // terminal (a link without the entry flag) stays there.
                let at = |s: usize| format!("dcs_p{j}_{s}");
                wires.push(format!("[{}:0] {}", ib - 1, at(1)));
                assigns.push((at(1), first_index(ib, k, &word, *root)));
                for s in 2..=*steps {
                    let prev = format!("{arr}[{}]", at(s - 1));
                    wires.push(format!("[{}:0] {}", ib - 1, at(s)));
                    assigns.push((
                        at(s),
                        format!(
                            "{prev}[{ENTRY_BIT}] ? {prev}[{hi}:{START_BITS}] + {} : {}",
                            pad(format!("{word}[{prev}[{}:0] +: {k}]", sb - 1)),
                            at(s - 1)
                        ),
                    ));
                }
                let row = format!("dcs_e{j}");
                let w = c.outs.len();
                wires.push(format!("[{}:0] {row}", w - 1));
                assigns.push((
                    row.clone(),
                    format!(
                        "{arr}[{arr}[{}][{hi}:{START_BITS}]][{}:0]",
                        at((*steps).max(1)),
                        w - 1
                    ),
                ));
                for (i, out) in c.outs.iter().enumerate() {
                    assigns.push((out.name(), format!("{row}[{i}]")));
                }
            }
            _ => return None,
        }
    }
    let mut roms: Vec<Rom> = gathers
        .iter()
        .enumerate()
        .map(|(i, (width, entries))| {
            let n = format!("dcs_g{i}");
            let comment =
                format!("{n}: gather table, entry x = the compact-word bits of the port bits x.");
            entry_rom(n, comment, *width, entries)
        })
        .collect();
    for (a, arr) in plan.arrays.iter().enumerate() {
        let n = array_name(a);
        match arr {
            Array::Truth { width, entries } => {
                let comment = format!(
                    "{n}: truth table, entry c = the component's outputs under the tested bits c."
                );
                roms.push(entry_rom(n, comment, *width, entries));
            }
            Array::Links { k, links } | Array::Vector { k, links, .. } => {
                let per = 1usize << k;
                // Whole rows (a vector table's rows come first, so its length is no
                // multiple of 2^k; the padding is never read).
                let mut links = links.clone();
                if let Array::Vector { rows, .. } = arr {
                    // Entry links (from the terminals' end on) get the flag the walk tests
                    // (a start level uses the 7 bits below it).
                    let end = (*rows as u32) << START_BITS;
                    for x in links.iter_mut().skip(*rows) {
                        if *x >= end {
                            *x |= 1 << ENTRY_BIT;
                        }
                    }
                }
                links.resize(links.len().next_multiple_of(per), 0);
                let rows = format!("{n}_rows");
                let var = format!("{n}_i");
                let mut init: Vec<String> = links
                    .chunks(per)
                    .enumerate()
                    .map(|(e, row)| format!("{rows}[{e}] = {};", hex32(32 * per, row)))
                    .collect();
                let ib = index_bits(links.len());
                let eb = index_bits(links.len() / per);
                init.push(format!(
                    "for ({var} = 0; {var} < {}; {var} = {var} + 1) {n}[{var}[{}:0]] = {rows}[{var}[{}:{k}]][{{{var}[{}:0], 5'd0}} +: 32];",
                    links.len(),
                    ib - 1,
                    eb + *k as usize - 1,
                    k - 1
                ));
                let comment = match arr {
                    Array::Vector { rows, .. } => format!(
                        "{n}: {k}-bit vector table (positions 0 to {} hold the terminals' rows, \
                         output i at bit i, then the entries' children; link = position << {START_BITS} | start), \
                         written {per} links per row.",
                        rows - 1
                    ),
                    _ => format!(
                        "{n}: {k}-bit block table (link = entry << {} | start; entry e's children \
                         are links e << {k} on; entries 0 and 1, false and true, point to themselves), \
                         written one entry ({per} links) per row.",
                        START_BITS as usize + *k as usize
                    ),
                };
                roms.push(Rom {
                    comment,
                    decl: format!("reg [31:0] {n} [0:{}]", links.len() - 1),
                    rows_decl: Some(format!(
                        "reg [{}:0] {rows} [0:{}]",
                        32 * per - 1,
                        links.len() / per - 1
                    )),
                    var: Some(var),
                    init,
                });
            }
        }
    }
    Some(ComposedBody {
        base,
        roms,
        notes,
        wires,
        assigns,
    })
}
