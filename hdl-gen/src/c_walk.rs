//! `hdlgen --target c --c-lowering walk`: the netlist's shared BDD as one `static const`
//! node table, each controller (and, for `seq`, next-state) bit a walk from its root.
//!
//! Node 0 is false and node 1 is true; node `k + 2` is mux `k`
//! of the netlist (same order, so children come first); a port bit read directly (a control
//! equal to an input bit, say) gets a node of its own after the muxes. The state, input and
//! controller bits of a tick are packed into `uint64_t` words (ports in netlist order, LSB
//! first); a walk goes from its root to a terminal, each step a branch-free select between
//! the node's children, so a tick costs O(BDD depth) per output bit instead of O(muxes).
//! (Measured against a fixed-length walk of exactly the root's depth with no loop branch:
//! the loop with its exit branch is 2–6 times faster, since the CPU runs ahead into the next
//! walk on the predicted exit.) Controller bits are packed back as they are computed only
//! when some node reads one (`--lowering chained`); otherwise the walks are independent.

use crate::netlist::{BitRef, Net, Netlist, PortRole, Style};
use std::collections::HashMap;
use std::fmt::Write as _;

/// The node table and the walk of every output bit of one design.
pub(crate) struct Walk<'a> {
    nl: &'a Netlist,
    name: String,
    ports: &'a [String],
    /// First packed bit of each port.
    offsets: Vec<usize>,
    /// Packed words.
    words: usize,
    /// (lo, hi, packed bit) per node, terminals first.
    nodes: Vec<(usize, usize, usize)>,
    /// Longest path (in nodes) from each node to a terminal.
    depth: Vec<usize>,
    /// Nodes of port bits read directly.
    bit_nodes: HashMap<BitRef, usize>,
    /// Some node reads a controller bit (`--lowering chained`, or `flat` next-state
    /// functions): controller bits are packed into `w` as they are computed. Otherwise they
    /// are not, so the walks do not depend on each other and run in parallel on the CPU.
    reads_controls: bool,
}

impl<'a> Walk<'a> {
    pub(crate) fn new(nl: &'a Netlist, name: &str, ports: &'a [String]) -> Self {
        let mut offsets = Vec::with_capacity(nl.ports.len());
        let mut total = 0;
        for p in &nl.ports {
            offsets.push(total);
            total += p.width;
        }
        let packed = |b: BitRef| offsets.get(b.port).copied().unwrap_or(0) + b.bit;
        // Port bits used as nets get nodes of their own, after the muxes.
        let mut bit_nodes: HashMap<BitRef, usize> = HashMap::new();
        let mut direct: Vec<BitRef> = Vec::new();
        let nets = nl
            .muxes
            .iter()
            .flat_map(|m| [m.lo, m.hi])
            .chain(nl.controls.iter().chain(&nl.next).map(|a| a.net));
        for n in nets {
            if let Net::Bit(b) = n {
                let next = nl.muxes.len() + 2 + direct.len();
                if let std::collections::hash_map::Entry::Vacant(e) = bit_nodes.entry(b) {
                    e.insert(next);
                    direct.push(b);
                }
            }
        }
        let link = |n: Net| match n {
            Net::Const(false) => 0,
            Net::Const(true) => 1,
            Net::Mux(i) => i + 2,
            Net::Bit(b) => bit_nodes.get(&b).copied().unwrap_or(0),
        };
        let mut nodes = vec![(0, 0, 0), (1, 1, 0)];
        let mut depth = vec![0; 2 + nl.muxes.len() + direct.len()];
        for (i, m) in nl.muxes.iter().enumerate() {
            let (lo, hi) = (link(m.lo), link(m.hi));
            nodes.push((lo, hi, packed(m.sel)));
            let d = |k: usize| match depth.get(k) {
                Some(&d) if k < i + 2 => d,
                // A port bit's node.
                _ if k >= nl.muxes.len() + 2 => 1,
                _ => 0,
            };
            let here = 1 + d(lo).max(d(hi));
            if let Some(slot) = depth.get_mut(i + 2) {
                *slot = here;
            }
        }
        for (k, b) in direct.iter().enumerate() {
            nodes.push((0, 1, packed(*b)));
            if let Some(slot) = depth.get_mut(nl.muxes.len() + 2 + k) {
                *slot = 1;
            }
        }
        let reads_controls = nl
            .muxes
            .iter()
            .map(|m| m.sel)
            .chain(direct.iter().copied())
            .any(|b| nl.ports.get(b.port).map(|p| p.role) == Some(PortRole::Control));
        Walk {
            reads_controls,
            nl,
            name: name.to_string(),
            ports,
            offsets,
            words: total.div_ceil(64).max(1),
            nodes,
            depth,
            bit_nodes,
        }
    }

    fn link(&self, n: Net) -> usize {
        match n {
            Net::Const(false) => 0,
            Net::Const(true) => 1,
            Net::Mux(i) => i + 2,
            Net::Bit(b) => self.bit_nodes.get(&b).copied().unwrap_or(0),
        }
    }

    /// Is there anything to walk (else the table and the walk function are left out: C
    /// warns about unused static functions and tables)?
    fn walks(&self) -> bool {
        !self.nl.controls.is_empty() || (self.nl.style == Style::Seq && !self.nl.next.is_empty())
    }

    /// The `w` argument of a walk: one word by value, or the array.
    fn scalar(&self) -> bool {
        self.words == 1
    }

    /// The node type, the table and the walk function (after the `#include`).
    pub(crate) fn prelude(&self) -> Vec<String> {
        if !self.walks() {
            return Vec::new();
        }
        let n = &self.name;
        let idx = if self.nodes.len() <= 1 << 16 && self.words * 64 <= 1 << 16 {
            "uint16_t"
        } else {
            "uint32_t"
        };
        let mut l = vec![
            String::new(),
            "/* hdlgen --c-lowering walk: the BDD as a node table. Node 0 is false, node 1 is"
                .into(),
            " * true (both loop to themselves), node k + 2 is mux k; lo/hi are the children for"
                .into(),
            " * packed bit v = 0/1. A walk takes exactly the depth of its root in steps. */".into(),
            // Padded to 8 or 16 bytes: a power of two indexes without multiplying.
            format!(
                "typedef struct {n}_node {{ {idx} lo; {idx} hi; {idx} v; {idx} pad; }} {n}_node;"
            ),
            format!("static const {n}_node {n}_nodes[{}] = {{", self.nodes.len()),
        ];
        initializer(
            &mut l,
            self.nodes
                .iter()
                .map(|(lo, hi, v)| format!("{{{lo}, {hi}, {v}, 0}}")),
        );
        let (arg, test) = if self.scalar() {
            ("const uint64_t w", "(unsigned)(w >> e->v) & 1u")
        } else {
            (
                "const uint64_t *w",
                "(unsigned)(w[e->v >> 6] >> (e->v & 63u)) & 1u",
            )
        };
        l.push(format!("static unsigned {n}_walk({arg}, unsigned at)"));
        l.push("{".into());
        l.push("    while (at >= 2u) {".into());
        l.push(format!("        const {n}_node *e = &{n}_nodes[at];"));
        l.push(format!("        const unsigned b = {test};"));
        l.push("        at = e->lo ^ ((e->lo ^ e->hi) & (0u - b));".into());
        l.push("    }".into());
        l.push("    return at;".into());
        l.push("}".into());
        l
    }

    fn word(&self, bit: usize) -> String {
        if self.scalar() {
            "w".into()
        } else {
            format!("w[{}]", bit / 64)
        }
    }

    /// `w |= value << bit` for a `width`-bit value (which may cross a word boundary).
    fn pack(&self, lines: &mut Vec<String>, value: &str, bit: usize, width: usize) {
        if width == 0 {
            return;
        }
        let masked = if width >= 64 {
            format!("(uint64_t){value}")
        } else {
            format!("((uint64_t){value} & 0x{:x}u)", (1u64 << width) - 1)
        };
        let sh = bit % 64;
        lines.push(format!("{} |= {masked} << {sh};", self.word(bit)));
        if sh + width > 64 {
            lines.push(format!(
                "{} |= {masked} >> {};",
                self.word(bit + 64),
                64 - sh
            ));
        }
    }

    fn walk(&self, net: Net) -> String {
        let at = self.link(net);
        let d = self.depth.get(at).copied().unwrap_or(0);
        format!("{}_walk(w, {at}u) /* depth {d} */", self.name)
    }

    /// The body of the step function.
    pub(crate) fn body(&self) -> Vec<String> {
        let nl = self.nl;
        let seq = nl.style == Style::Seq;
        let mut lines = preamble(nl);
        if !self.walks() {
            return lines;
        }
        lines.push(if self.scalar() {
            "uint64_t w = 0;".into()
        } else {
            format!("uint64_t w[{}] = {{0}};", self.words)
        });
        for (i, p) in nl.ports.iter().enumerate() {
            let src = match (p.role, seq) {
                (PortRole::Control, _) => continue,
                (PortRole::State, true) => "s",
                _ => "in",
            };
            let off = self.offsets.get(i).copied().unwrap_or(0);
            let field = format!("{src}->{}", self.ports.get(i).map_or("", |s| s.as_str()));
            self.pack(&mut lines, &field, off, p.width);
        }
        for a in &nl.controls {
            let v = format!("dcs_c{}_{}", a.bit.port, a.bit.bit);
            lines.push(format!("const unsigned {v} = {};", self.walk(a.net)));
            if self.reads_controls {
                let off = self.offsets.get(a.bit.port).copied().unwrap_or(0) + a.bit.bit;
                self.pack(&mut lines, &v, off, 1);
            }
        }
        store_ports(
            &mut lines,
            nl,
            self.ports,
            PortRole::Control,
            "out",
            "dcs_c",
        );
        if seq {
            for a in &nl.next {
                lines.push(format!(
                    "const unsigned dcs_t{}_{} = {};",
                    a.bit.port,
                    a.bit.bit,
                    self.walk(a.net)
                ));
            }
            store_ports(&mut lines, nl, self.ports, PortRole::State, "s", "dcs_t");
        }
        lines
    }
}

/// The start of every step function body: the unused-argument casts.
/// The items of a C array initializer, `item,` each, wrapped into lines of about 90
/// characters indented by four, then the closing `};` (after the `= {` line the caller
/// pushed).
pub(crate) fn initializer(l: &mut Vec<String>, items: impl IntoIterator<Item = String>) {
    let mut line = String::from("   ");
    for item in items {
        let _ = write!(line, " {item},");
        if line.len() > 90 {
            l.push(std::mem::take(&mut line));
            line.push_str("   ");
        }
    }
    if !line.trim().is_empty() {
        l.push(line);
    }
    l.push("};".into());
}

pub(crate) fn preamble(nl: &Netlist) -> Vec<String> {
    let mut lines = vec!["(void)in;".to_string()];
    if nl.style == Style::Seq {
        lines.push("(void)s;".into());
    }
    lines
}

/// `dest->port = packed bits;` for every port of `role`, from the computed bits
/// `{prefix}{port}_{bit}`.
pub(crate) fn store_ports(
    lines: &mut Vec<String>,
    nl: &Netlist,
    ports: &[String],
    role: PortRole,
    dest: &str,
    prefix: &str,
) {
    for (i, p) in nl.ports.iter().enumerate() {
        if p.role == role {
            lines.push(format!(
                "{dest}->{} = {};",
                ports.get(i).map_or("", |s| s.as_str()),
                crate::c::pack(p.width, |b| format!("{prefix}{i}_{b}"))
            ));
        }
    }
}

/// Low bits of a table link: the start level of the entry it points to (as in
/// `synth::CompiledController`).
const START_BITS: u32 = 8;

/// `hdlgen --target c --c-lowering table`: the netlist's shared BDD as a k-ary block table
/// ([`synth::BlockTable`], [`synth::BLOCK_VARS`] tested bits per step), walked over a compact
/// word of the tested bits in BDD order.
///
/// The table is one `static const uint32_t` array of links; a link is `entry << (8 + k) |
/// start`: `link >> 8` indexes the entry's first child, the low 8 bits are the level where
/// the entry's window starts. Entries 0 and 1 are false and true. The tested bits are
/// gathered once per tick into `c` (bit `q` = level `q`; over 64 levels, word `j` holds
/// levels `32j .. 32j + 64` so a window never crosses a word); one step is
/// `at = tab[(at >> 8) + ((c >> (at & 63)) & mask)]`.
pub(crate) struct Table<'a> {
    nl: &'a Netlist,
    name: String,
    ports: &'a [String],
    table: synth::BlockTable,
    /// (port, bit) of each level.
    places: Vec<BitRef>,
    /// Root link of each control, then of each next-state bit.
    roots: Vec<u32>,
    reads_controls: bool,
}

impl<'a> Table<'a> {
    /// None when the netlist lacks BDD variables for its ports (a netlist not built from
    /// a game) or the table does not fit the link format (over 256 levels or too many
    /// entries): the caller then emits the node walk.
    pub(crate) fn new(nl: &'a Netlist, name: &str, ports: &'a [String]) -> Option<Self> {
        let dag = netlist_dag(nl)?;
        let table = synth::BlockTable::new(&dag, synth::BLOCK_VARS);
        let shift = START_BITS + table.k;
        if table.levels.len() > 1 << START_BITS || table.entries.len() >= 1usize << (32 - shift) {
            return None;
        }
        let at = var_places(nl);
        let places = table
            .levels
            .iter()
            .map(|v| at.get(v).copied())
            .collect::<Option<Vec<_>>>()?;
        let link = |e: u32| (e << shift) | table.entries.get(e as usize).map_or(0, |x| x.start);
        let roots = table.roots.iter().map(|r| link(*r)).collect();
        let reads_controls = places
            .iter()
            .any(|b| nl.ports.get(b.port).map(|p| p.role) == Some(PortRole::Control));
        Some(Table {
            nl,
            name: name.to_string(),
            ports,
            table,
            places,
            roots,
            reads_controls,
        })
    }

    fn walks(&self) -> bool {
        !self.nl.controls.is_empty() || (self.nl.style == Style::Seq && !self.nl.next.is_empty())
    }

    /// One compact word (≤ 64 levels).
    fn single(&self) -> bool {
        self.table.levels.len() <= 64
    }

    /// Compact words.
    fn words(&self) -> usize {
        if self.single() {
            1
        } else {
            self.table.levels.len().div_ceil(32)
        }
    }

    /// (word, bit) of level `q` in the compact words.
    fn slots(&self, q: usize) -> Vec<(usize, usize)> {
        if self.single() {
            vec![(0, q)]
        } else {
            let j = q / 32;
            let mut v = vec![(j, q % 32)];
            if j > 0 {
                v.push((j - 1, q % 32 + 32));
            }
            v
        }
    }

    fn word(&self, w: usize) -> String {
        if self.single() {
            "c".into()
        } else {
            format!("c[{w}]")
        }
    }

    /// The table and the walk function (after the `#include`).
    pub(crate) fn prelude(&self) -> Vec<String> {
        if !self.walks() {
            return Vec::new();
        }
        let n = &self.name;
        let k = self.table.k;
        let shift = START_BITS + k;
        let mut l = vec![
            String::new(),
            format!(
                "/* hdlgen --c-lowering table: the BDD as a {}-ary block table ({k} tested bits per",
                1u32 << k
            ),
            " * step, in BDD order). A link is entry << (8 + k) | start: link >> 8 is the entry's"
                .into(),
            " * first child, the low 8 bits the level where its window starts in the compact".into(),
            " * word c of tested bits. Entries 0 and 1 are false and true. */".into(),
            format!("static const uint32_t {n}_tab[{}] = {{", self.table.links()),
        ];
        let link =
            |e: u32| (e << shift) | self.table.entries.get(e as usize).map_or(0, |x| x.start);
        initializer(
            &mut l,
            self.table
                .entries
                .iter()
                .flat_map(|e| e.children.iter().map(|c| format!("{}u", link(*c)))),
        );
        let mask = (1u32 << k) - 1;
        let (arg, window) = if self.single() {
            ("const uint64_t c", "c >> (at & 63u)")
        } else {
            ("const uint64_t *c", "c[(at & 255u) >> 5] >> (at & 31u)")
        };
        l.push(format!("static unsigned {n}_walk({arg}, uint32_t at)"));
        l.push("{".into());
        l.push(format!("    while (at >= {}u) {{", 2u32 << shift));
        l.push(format!(
            "        at = {n}_tab[(at >> {START_BITS}) + (unsigned)(({window}) & {mask}u)];"
        ));
        l.push("    }".into());
        l.push(format!("    return at >= {}u;", 1u32 << shift));
        l.push("}".into());
        l
    }

    /// The body of the step function.
    pub(crate) fn body(&self) -> Vec<String> {
        let nl = self.nl;
        let seq = nl.style == Style::Seq;
        let mut lines = preamble(nl);
        if !self.walks() {
            return lines;
        }
        lines.push(if self.single() {
            "uint64_t c = 0;".into()
        } else {
            format!("uint64_t c[{}] = {{0}};", self.words())
        });
        // Gather the tested state and input bits (controls start at 0 and are written back
        // as they are computed when some entry tests them).
        lines.extend(gather(
            nl,
            self.ports,
            &self.places,
            |q| self.slots(q),
            |w| self.word(w),
        ));
        let arg = "c";
        let mut roots = self.roots.iter();
        for a in &nl.controls {
            let v = format!("dcs_c{}_{}", a.bit.port, a.bit.bit);
            let r = roots.next().copied().unwrap_or(0);
            lines.push(format!(
                "const unsigned {v} = {}_walk({arg}, {r}u);",
                self.name
            ));
            if self.reads_controls {
                if let Some(q) = self.places.iter().position(|b| *b == a.bit) {
                    for (w, bit) in self.slots(q) {
                        lines.push(format!("{} |= (uint64_t){v} << {bit};", self.word(w)));
                    }
                }
            }
        }
        store_ports(
            &mut lines,
            nl,
            self.ports,
            PortRole::Control,
            "out",
            "dcs_c",
        );
        if seq {
            for a in &nl.next {
                let r = roots.next().copied().unwrap_or(0);
                lines.push(format!(
                    "const unsigned dcs_t{}_{} = {}_walk({arg}, {r}u);",
                    a.bit.port, a.bit.bit, self.name
                ));
            }
            store_ports(&mut lines, nl, self.ports, PortRole::State, "s", "dcs_t");
        }
        lines
    }
}

/// The netlist's shared BDD as a [`synth::Dag`] over the ports' BDD variables: one node per
/// port bit read directly (first), then one per mux (same order, so children come first);
/// the roots are the controls, then (`seq`) the next-state bits. None when a port lacks
/// its BDD variables (a netlist not built from a game).
pub(crate) fn netlist_dag(nl: &Netlist) -> Option<synth::Dag> {
    let var = |b: BitRef| {
        nl.ports
            .get(b.port)
            .and_then(|p| p.vars.get(b.bit))
            .copied()
    };
    // Port bits read directly get nodes of their own, before the muxes.
    let mut direct: Vec<BitRef> = Vec::new();
    let nets = nl
        .muxes
        .iter()
        .flat_map(|m| [m.lo, m.hi])
        .chain(nl.controls.iter().chain(&nl.next).map(|a| a.net));
    for n in nets {
        if let Net::Bit(b) = n {
            if !direct.contains(&b) {
                direct.push(b);
            }
        }
    }
    let d = direct.len() as u32;
    let node = |n: Net| match n {
        Net::Const(false) => Some(synth::NodeRef::False),
        Net::Const(true) => Some(synth::NodeRef::True),
        Net::Mux(i) => Some(synth::NodeRef::Node(d + i as u32)),
        Net::Bit(b) => direct
            .iter()
            .position(|x| *x == b)
            .map(|i| synth::NodeRef::Node(i as u32)),
    };
    let mut dag = synth::Dag::default();
    for b in &direct {
        dag.nodes.push(synth::DagNode {
            var: var(*b)?,
            lo: synth::NodeRef::False,
            hi: synth::NodeRef::True,
        });
    }
    for m in &nl.muxes {
        dag.nodes.push(synth::DagNode {
            var: var(m.sel)?,
            lo: node(m.lo)?,
            hi: node(m.hi)?,
        });
    }
    let seq = nl.style == Style::Seq;
    for a in nl.controls.iter().chain(nl.next.iter().filter(|_| seq)) {
        dag.roots.push(node(a.net)?);
    }
    Some(dag)
}

/// Where each BDD variable of the netlist's ports is: (port, bit).
pub(crate) fn var_places(nl: &Netlist) -> HashMap<synth::Var, BitRef> {
    let mut at: HashMap<synth::Var, BitRef> = HashMap::new();
    for (i, p) in nl.ports.iter().enumerate() {
        for (b, v) in p.vars.iter().enumerate() {
            at.insert(*v, BitRef { port: i, bit: b });
        }
    }
    at
}

/// `word |= bits << at;` statements gathering the state and input bits of `places` (level
/// `q` goes to every `(word, bit)` of `slots(q)`; control bits are skipped), runs of
/// consecutive bits of a port going to consecutive bits of a word at once.
pub(crate) fn gather(
    nl: &Netlist,
    ports: &[String],
    places: &[BitRef],
    slots: impl Fn(usize) -> Vec<(usize, usize)>,
    word: impl Fn(usize) -> String,
) -> Vec<String> {
    let seq = nl.style == Style::Seq;
    let mut lines = Vec::new();
    let mut runs: Vec<(BitRef, usize, usize, usize)> = Vec::new(); // (first bit, word, bit, len)
    for (q, b) in places.iter().enumerate() {
        if nl.ports.get(b.port).map(|p| p.role) == Some(PortRole::Control) {
            continue;
        }
        for (w, bit) in slots(q) {
            match runs.iter_mut().find(|r| {
                r.0.port == b.port && r.0.bit + r.3 == b.bit && r.1 == w && r.2 + r.3 == bit
            }) {
                Some(r) => r.3 += 1,
                None => runs.push((*b, w, bit, 1)),
            }
        }
    }
    for (b, w, bit, len) in runs {
        let Some(p) = nl.ports.get(b.port) else {
            continue;
        };
        let src = if seq && p.role == PortRole::State {
            "s"
        } else {
            "in"
        };
        let field = format!("{src}->{}", ports.get(b.port).map_or("", |s| s.as_str()));
        let shifted = if b.bit == 0 {
            format!("(uint64_t){field}")
        } else {
            format!("((uint64_t){field} >> {})", b.bit)
        };
        let mask = if len >= 64 {
            String::new()
        } else {
            format!(" & 0x{:x}u", (1u64 << len) - 1)
        };
        lines.push(format!("{} |= ({shifted}{mask}) << {bit};", word(w)));
    }
    lines
}
