//! The target-independent part of the composed lowering (`hdlgen --c-lowering composed`,
//! `hdlgen --verilog-lowering composed`): what `synth::CompiledController` evaluates. The
//! netlist's outputs (controller bits, and for `seq` the next-state bits) are split into
//! independent components (outputs that share no tested variable), and each component gets
//! the form the software controller would choose for it ([`synth::BlockTable::choose`]:
//! block size 6..8, fewest steps within the table budget; [`synth::BlockTable::truth_table`]
//! when it has at most [`synth::TRUTH_LEVELS`] tested bits):
//!
//! - a truth table, one entry per assignment of the component's tested bits (its compact
//!   word), output `i` at bit `i` of the entry;
//! - else a k-ary block table walked from each output's root over the compact word.
//!
//! Components whose tables are equal (two copies of one controller over different
//! variables, such as the two axes of `uav_attitude`) share one array. The C and Verilog
//! renderings (`c_composed.rs`, `v_composed.rs`) only spell this plan.

use crate::c_walk::{netlist_dag, var_places};
use crate::netlist::{BitRef, Netlist, PortRole, Style};
use std::collections::HashMap;
use synth::{BlockTable, Dag, DagNode, NodeRef};

/// Low bits of a walk link: the start level of the entry it points to (as in
/// `synth::CompiledController`).
pub(crate) const START_BITS: u32 = 8;

/// One table (shared by the components that have it).
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) enum Array {
    /// Truth table: entry `c` holds output `i` of the component at bit `i`; `width` outputs.
    Truth { width: usize, entries: Vec<u64> },
    /// Block-table links (`entry << (8 + k) | start`), `k` tested bits per step: entry `e`'s
    /// children are links `e << k .. (e + 1) << k`; entries 0 and 1 (false, true) point to
    /// themselves.
    Links { k: u32, links: Vec<u32> },
}

/// How one component is evaluated.
pub(crate) enum Form {
    /// Load entry `c` of the truth table.
    Truth,
    /// Walk from each output's root link; `depths[i]`: the most steps output `i`'s walk
    /// takes (its longest path to a terminal entry).
    Walk {
        k: u32,
        roots: Vec<u32>,
        depths: Vec<usize>,
    },
}

/// The outputs of the composed lowering.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum Out {
    /// A controllable bit.
    Control(BitRef),
    /// The next value of a state bit (`seq`).
    Next(BitRef),
}

impl Out {
    /// The name of the one-bit value: `dcs_c<port>_<bit>` or `dcs_t<port>_<bit>` (a
    /// valid identifier in C and Verilog).
    pub(crate) fn name(self) -> String {
        match self {
            Out::Control(b) => format!("dcs_c{}_{}", b.port, b.bit),
            Out::Next(b) => format!("dcs_t{}_{}", b.port, b.bit),
        }
    }
}

/// A set of outputs over tested variables no other output reads.
pub(crate) struct Comp {
    /// Port bit of each level (bit `q` of the compact word).
    pub places: Vec<BitRef>,
    /// The outputs, in root order.
    pub outs: Vec<Out>,
    pub form: Form,
    /// Index into [`Plan::arrays`].
    pub array: usize,
}

/// The composed lowering of one netlist.
pub(crate) struct Plan {
    /// Outputs that are constants.
    pub consts: Vec<(Out, bool)>,
    pub comps: Vec<Comp>,
    pub arrays: Vec<Array>,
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

impl Plan {
    /// None when the netlist is not composed (some node tests a controller bit), lacks BDD
    /// variables for its ports, or a component does not fit (over 64 tested bits, or a
    /// table over the link format).
    pub(crate) fn new(nl: &Netlist) -> Option<Self> {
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
        let names: Vec<Out> = nl
            .controls
            .iter()
            .map(|a| Out::Control(a.bit))
            .chain(nl.next.iter().filter(|_| seq).map(|a| Out::Next(a.bit)))
            .collect();
        // Group the non-constant roots by shared tested variables.
        let n = dag.roots.len();
        let mut parent: Vec<usize> = (0..n).collect();
        let mut owner: HashMap<synth::Var, usize> = HashMap::new();
        let mut consts = Vec::new();
        let mut live = Vec::new();
        for (i, (r, v)) in dag.roots.iter().zip(&names).enumerate() {
            match r {
                NodeRef::False => consts.push((*v, false)),
                NodeRef::True => consts.push((*v, true)),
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
            let outs: Vec<Out> = members
                .iter()
                .map(|i| names.get(*i).copied())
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
                            width: outs.len(),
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
                    let depth = table.entry_depths();
                    let depths = table
                        .roots
                        .iter()
                        .map(|r| depth.get(*r as usize).copied().unwrap_or(0))
                        .collect();
                    (Form::Walk { k, roots, depths }, Array::Links { k, links })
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
                places,
                outs,
                form,
                array,
            });
        }
        Some(Plan {
            consts,
            comps,
            arrays,
        })
    }
}
