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
//! - else a k-ary block table walked from each output's root over the component's compact
//!   word of tested bits, as in `--c-lowering table` but with the chosen k.
//!
//! Components whose tables are equal (two copies of one controller over different
//! variables, such as the two axes of `uav_attitude`) share one array. The netlist must be
//! composed (`--lowering flat` or `direct`, where no output reads a controller bit); for
//! `chained`, or a component over more than 64 tested bits, the caller emits
//! `--c-lowering table` instead.

use crate::c::uint;
use crate::c_walk::{netlist_dag, preamble, store_ports, var_places};
use crate::netlist::{BitRef, Netlist, PortRole, Style};
use std::collections::{BTreeSet, HashMap};
use std::fmt::Write as _;
use synth::{BlockTable, Dag, DagNode, NodeRef};

/// Low bits of a walk link: the start level of the entry it points to (as in
/// `synth::CompiledController`).
const START_BITS: u32 = 8;

/// One `static const` array.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Array {
    /// Truth table: entry `c` holds output `i` of the component at bit `i`.
    Truth { ty: &'static str, entries: Vec<u64> },
    /// Block-table links (`entry << (8 + k) | start`), `k` tested bits per step.
    Links { k: u32, links: Vec<u32> },
}

/// How one component is evaluated.
enum Form {
    /// Load entry `c` of the truth table.
    Truth,
    /// Walk from each output's root link.
    Walk { k: u32, roots: Vec<u32> },
}

/// One part of gathering a component's tested bits into its compact word.
enum Gather {
    /// `len` consecutive bits of a port from `bit` on go to bits `q..q + len`.
    Run {
        port: usize,
        bit: usize,
        len: usize,
        q: usize,
    },
    /// The tested bits of byte `byte` of a port, scattered: looked up in a 256-entry table
    /// (index into [`Composed::luts`]).
    Lut {
        port: usize,
        byte: usize,
        lut: usize,
    },
}

/// A set of outputs over tested variables no other output reads.
struct Comp {
    /// Port bit of each level (bit `q` of the compact word).
    places: Vec<BitRef>,
    /// How the compact word is gathered.
    gather: Vec<Gather>,
    /// The C variable of each output, in root order.
    outs: Vec<String>,
    form: Form,
    /// Index into [`Composed::arrays`].
    array: usize,
}

/// The composed lowering of one design.
pub(crate) struct Composed<'a> {
    nl: &'a Netlist,
    name: String,
    ports: &'a [String],
    /// Outputs that are constants.
    consts: Vec<(String, bool)>,
    comps: Vec<Comp>,
    arrays: Vec<Array>,
    /// Gather tables: the compact bits of each value of a port byte.
    luts: Vec<(&'static str, Vec<u64>)>,
}

/// The gather of `places` (level `q` = port bit `places[q]`): per port byte, one shifted
/// and masked copy when its tested bits are one run going to consecutive levels, else a
/// lookup table (added to `luts`, shared when equal).
fn plan(places: &[BitRef], luts: &mut Vec<(&'static str, Vec<u64>)>) -> Vec<Gather> {
    // (port, byte) -> (bit in the byte, level) of its tested bits.
    type Byte = ((usize, usize), Vec<(usize, usize)>);
    let mut bytes: Vec<Byte> = Vec::new();
    for (q, b) in places.iter().enumerate() {
        let key = (b.port, b.bit / 8);
        match bytes.iter_mut().find(|(k, _)| *k == key) {
            Some((_, v)) => v.push((b.bit % 8, q)),
            None => bytes.push((key, vec![(b.bit % 8, q)])),
        }
    }
    let ty = uint(places.len());
    let mut out = Vec::new();
    for ((port, byte), mut bits) in bytes {
        bits.sort_unstable();
        let run = bits
            .windows(2)
            .all(|w| matches!(w, [a, b] if b.0 == a.0 + 1 && b.1 == a.1 + 1));
        match (run, bits.first()) {
            (true, Some(&(b0, q))) => out.push(Gather::Run {
                port,
                bit: byte * 8 + b0,
                len: bits.len(),
                q,
            }),
            _ => {
                let table: Vec<u64> = (0..256usize)
                    .map(|x| {
                        bits.iter()
                            .filter(|(b, _)| (x >> b) & 1 == 1)
                            .map(|(_, q)| 1u64 << q)
                            .sum()
                    })
                    .collect();
                let lut = match luts.iter().position(|(t, v)| *t == ty && *v == table) {
                    Some(i) => i,
                    None => {
                        luts.push((ty, table));
                        luts.len() - 1
                    }
                };
                out.push(Gather::Lut { port, byte, lut });
            }
        }
    }
    out
}

/// Union-find root of `x`.
fn find(parent: &mut [usize], mut x: usize) -> usize {
    while let Some(&p) = parent.get(x) {
        if p == x {
            break;
        }
        let gp = parent.get(p).copied().unwrap_or(p);
        if let Some(slot) = parent.get_mut(x) {
            *slot = gp;
        }
        x = p;
    }
    x
}

/// The nodes reachable from `root` (children have lower indices than parents).
fn reach(dag: &Dag, root: NodeRef, seen: &mut [bool]) {
    let mut stack = vec![root];
    while let Some(r) = stack.pop() {
        let NodeRef::Node(i) = r else { continue };
        match seen.get_mut(i as usize) {
            Some(s) if !*s => *s = true,
            _ => continue,
        }
        if let Some(n) = dag.nodes.get(i as usize) {
            stack.push(n.lo);
            stack.push(n.hi);
        }
    }
}

impl<'a> Composed<'a> {
    /// None when the netlist is not composed (some node tests a controller bit), lacks BDD
    /// variables for its ports, or a component does not fit (over 64 tested bits, or a
    /// table over the link format).
    pub(crate) fn new(nl: &'a Netlist, name: &str, ports: &'a [String]) -> Option<Self> {
        let dag = netlist_dag(nl)?;
        let places_of = var_places(nl);
        let is_control = |v: synth::Var| {
            places_of
                .get(&v)
                .and_then(|b| nl.ports.get(b.port))
                .is_some_and(|p| p.role == PortRole::Control)
        };
        if dag.nodes.iter().any(|n| is_control(n.var)) {
            return None;
        }
        let seq = nl.style == Style::Seq;
        let names: Vec<String> = nl
            .controls
            .iter()
            .map(|a| format!("dcs_c{}_{}", a.bit.port, a.bit.bit))
            .chain(
                nl.next
                    .iter()
                    .filter(|_| seq)
                    .map(|a| format!("dcs_t{}_{}", a.bit.port, a.bit.bit)),
            )
            .collect();
        // Group the non-constant roots by shared tested variables.
        let n = dag.roots.len();
        let mut parent: Vec<usize> = (0..n).collect();
        let mut owner: HashMap<synth::Var, usize> = HashMap::new();
        let mut consts = Vec::new();
        let mut live = Vec::new();
        for (i, (r, v)) in dag.roots.iter().zip(&names).enumerate() {
            match r {
                NodeRef::False => consts.push((v.clone(), false)),
                NodeRef::True => consts.push((v.clone(), true)),
                NodeRef::Node(_) => {
                    live.push(i);
                    let mut seen = vec![false; dag.nodes.len()];
                    reach(&dag, *r, &mut seen);
                    for (node, _) in dag.nodes.iter().zip(&seen).filter(|(_, s)| **s) {
                        let o = *owner.entry(node.var).or_insert(i);
                        let (a, b) = (find(&mut parent, o), find(&mut parent, i));
                        if let Some(slot) = parent.get_mut(a.max(b)) {
                            *slot = a.min(b);
                        }
                    }
                }
            }
        }
        let mut groups: Vec<(usize, Vec<usize>)> = Vec::new();
        for i in live {
            let g = find(&mut parent, i);
            match groups.iter_mut().find(|(r, _)| *r == g) {
                Some((_, v)) => v.push(i),
                None => groups.push((g, vec![i])),
            }
        }
        let mut comps = Vec::new();
        let mut arrays: Vec<Array> = Vec::new();
        let mut luts = Vec::new();
        for (_, members) in groups {
            // The component's own DAG: its reachable nodes, renumbered in order.
            let mut seen = vec![false; dag.nodes.len()];
            for i in &members {
                reach(&dag, *dag.roots.get(*i)?, &mut seen);
            }
            let mut index = vec![u32::MAX; dag.nodes.len()];
            let mut sub = Dag::default();
            let map = |r: NodeRef, index: &[u32]| match r {
                NodeRef::Node(i) => index
                    .get(i as usize)
                    .copied()
                    .filter(|x| *x != u32::MAX)
                    .map(NodeRef::Node),
                c => Some(c),
            };
            for (i, node) in dag.nodes.iter().enumerate() {
                if seen.get(i).copied().unwrap_or(false) {
                    sub.nodes.push(DagNode {
                        var: node.var,
                        lo: map(node.lo, &index)?,
                        hi: map(node.hi, &index)?,
                    });
                    if let Some(slot) = index.get_mut(i) {
                        *slot = sub.nodes.len() as u32 - 1;
                    }
                }
            }
            for i in &members {
                sub.roots.push(map(*dag.roots.get(*i)?, &index)?);
            }
            let table = BlockTable::choose(&sub);
            if table.levels.len() > 64 {
                return None;
            }
            let places = table
                .levels
                .iter()
                .map(|v| places_of.get(v).copied())
                .collect::<Option<Vec<_>>>()?;
            let outs: Vec<String> = members
                .iter()
                .map(|i| names.get(*i).cloned())
                .collect::<Option<_>>()?;
            let (form, array) = match table.truth_table().filter(|_| outs.len() <= 64) {
                Some(tt) => {
                    let l = table.levels.len();
                    let bit = |b: usize| tt.get(b >> 6).is_some_and(|w| (w >> (b & 63)) & 1 == 1);
                    let entries = (0..1usize << l)
                        .map(|c| {
                            (0..outs.len())
                                .filter(|i| bit((i << l) | c))
                                .map(|i| 1u64 << i)
                                .sum()
                        })
                        .collect();
                    (
                        Form::Truth,
                        Array::Truth {
                            ty: uint(outs.len()),
                            entries,
                        },
                    )
                }
                None => {
                    let k = table.k;
                    let shift = START_BITS + k;
                    if table.entries.len() >= 1usize << (32 - shift) {
                        return None;
                    }
                    let link = |e: u32| {
                        (e << shift) | table.entries.get(e as usize).map_or(0, |x| x.start)
                    };
                    let links = table
                        .entries
                        .iter()
                        .flat_map(|e| e.children.iter().map(|c| link(*c)))
                        .collect();
                    let roots = table.roots.iter().map(|r| link(*r)).collect();
                    (Form::Walk { k, roots }, Array::Links { k, links })
                }
            };
            let array = match arrays.iter().position(|a| *a == array) {
                Some(i) => i,
                None => {
                    arrays.push(array);
                    arrays.len() - 1
                }
            };
            comps.push(Comp {
                gather: plan(&places, &mut luts),
                places,
                outs,
                form,
                array,
            });
        }
        Some(Composed {
            nl,
            name: name.to_string(),
            ports,
            consts,
            comps,
            arrays,
            luts,
        })
    }

    fn array_name(&self, a: usize) -> String {
        match self.arrays.get(a) {
            Some(Array::Truth { .. }) => format!("{}_tt{a}", self.name),
            _ => format!("{}_tab{a}", self.name),
        }
    }

    /// The arrays and walk functions (after the `#include`).
    pub(crate) fn prelude(&self) -> Vec<String> {
        if self.arrays.is_empty() {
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
            " * 1 are false and true).".into(),
        ];
        for (j, c) in self.comps.iter().enumerate() {
            let what = match (&c.form, self.arrays.get(c.array)) {
                (Form::Truth, Some(Array::Truth { ty, entries })) => {
                    format!("truth table, {} x {ty}", entries.len())
                }
                (Form::Walk { k, .. }, Some(Array::Links { links, .. })) => {
                    format!("{k}-bit block table, {} links", links.len())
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
        for (a, arr) in self.arrays.iter().enumerate() {
            let (ty, values): (&str, Vec<u64>) = match arr {
                Array::Truth { ty, entries } => (ty, entries.clone()),
                Array::Links { k, links } => {
                    ks.insert(*k);
                    ("uint32_t", links.iter().map(|x| u64::from(*x)).collect())
                }
            };
            let suffix = if ty == "uint64_t" { "ull" } else { "u" };
            l.push(format!(
                "static const {ty} {}[{}] = {{",
                self.array_name(a),
                values.len()
            ));
            let mut line = String::from("   ");
            for v in values {
                let _ = write!(line, " {v}{suffix},");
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
        for (i, (ty, values)) in self.luts.iter().enumerate() {
            let suffix = if *ty == "uint64_t" { "ull" } else { "u" };
            l.push(format!("static const {ty} {n}_lut{i}[256] = {{"));
            let mut line = String::from("   ");
            for v in values {
                let _ = write!(line, " {v}{suffix},");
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
            Gather::Lut { port, byte, lut } => {
                let f = self.field(port);
                let narrow = self.nl.ports.get(port).is_some_and(|p| p.width <= 8);
                let idx = if narrow {
                    f
                } else {
                    format!("(unsigned)(({f} >> {}) & 255u)", byte * 8)
                };
                format!("(uint64_t){}_lut{lut}[{idx}]", self.name)
            }
        }
    }

    /// The body of the step function.
    pub(crate) fn body(&self) -> Vec<String> {
        let nl = self.nl;
        let mut lines = preamble(nl);
        for (v, b) in &self.consts {
            lines.push(format!("const unsigned {v} = {}u;", u8::from(*b)));
        }
        for (j, c) in self.comps.iter().enumerate() {
            let word = format!("c{j}");
            let terms: Vec<String> = c.gather.iter().map(|g| self.term(g)).collect();
            lines.push(format!(
                "const uint64_t {word} = {};",
                if terms.is_empty() {
                    "0u".to_string()
                } else {
                    terms.join(" | ")
                }
            ));
            let arr = self.array_name(c.array);
            match (&c.form, self.arrays.get(c.array)) {
                (Form::Truth, Some(Array::Truth { ty, .. })) => {
                    lines.push(format!("const {ty} e{j} = {arr}[{word}];"));
                    for (i, v) in c.outs.iter().enumerate() {
                        lines.push(format!(
                            "const unsigned {v} = (unsigned)(e{j} >> {i}) & 1u;"
                        ));
                    }
                }
                (Form::Walk { k, roots }, _) => {
                    // The first step of every walk taken here (a root is never a terminal,
                    // and its window is known): its load does not wait for the loop, which
                    // makes `uav_attitude` 16 % faster (gcc -O3).
                    let mask = (1u32 << k) - 1;
                    for (v, r) in c.outs.iter().zip(roots) {
                        let start = r & ((1 << START_BITS) - 1);
                        let window = if start == 0 {
                            format!("{word} & {mask}u")
                        } else {
                            format!("({word} >> {start}) & {mask}u")
                        };
                        lines.push(format!(
                            "const unsigned {v} = {}_walk{k}({arr}, {word}, {arr}[{}u + (unsigned)({window})]);",
                            self.name,
                            r >> START_BITS
                        ));
                    }
                }
                _ => {}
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
        if nl.style == Style::Seq {
            store_ports(&mut lines, nl, self.ports, PortRole::State, "s", "dcs_t");
        }
        lines
    }
}
