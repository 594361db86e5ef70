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
//! - else, for two or more outputs, a vector table ([`synth::VectorTable::choose`], what the
//!   software controller takes then too): one walk over the compact word yields every
//!   output of the component (a row), about levels / k steps instead of outputs × levels / k;
//! - else (one output, or a product over the table budget) a k-ary block table walked from
//!   each output's root over the compact word.
//!
//! Components whose tables are equal (two copies of one controller over different
//! variables, such as the two axes of `uav_attitude`) share one array. The C and Verilog
//! renderings (`c_composed.rs`, `v_composed.rs`) only spell this plan.

use crate::c_walk::{netlist_dag, var_places};
use crate::netlist::{BitRef, Netlist, PortRole, Style};
use synth::{BlockTable, DagPart, NodeRef, VectorTable};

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
    /// A vector table ([`synth::VectorTable::flat_links`]): positions `0..rows` hold the
    /// terminals' rows (bit `i` = output `i` of the component), then each entry's `2^k`
    /// children; a link is `position << 8 | start`.
    Vector {
        k: u32,
        rows: usize,
        links: Vec<u32>,
    },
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
    /// One walk for all outputs from link `root` while the link is at least `end`; the
    /// row at the terminal's position holds output `i` at bit `i`. `steps`: the longest
    /// walk (at least 1: a component's root is never a terminal).
    Vector {
        k: u32,
        root: u32,
        end: u32,
        steps: usize,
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
    /// Its place in a component's row order: controls before next-state bits, then by
    /// port and bit.
    pub(crate) fn key(&self) -> (bool, usize, usize) {
        match *self {
            Out::Control(b) => (false, b.port, b.bit),
            Out::Next(b) => (true, b.port, b.bit),
        }
    }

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
    /// The outputs, in root order (by port and bit, [`Out::key`]): output `i` is bit `i`
    /// of a truth-table entry or vector row.
    pub outs: Vec<Out>,
    pub form: Form,
    /// Index into [`Plan::arrays`].
    pub array: usize,
}

impl Comp {
    /// Where port `port` (`next`: its next-state bits) sits in this component's row, when
    /// all its `width` bits are outputs here, in bit order from row bit `first` on: the
    /// port's value is then `(row >> first) & mask` (one shift, not one per bit).
    pub(crate) fn field(&self, port: usize, width: usize, next: bool) -> Option<usize> {
        let is = |o: &Out, bit: usize| o.key() == (next, port, bit);
        let first = self.outs.iter().position(|o| is(o, 0))?;
        (width > 0 && (0..width).all(|b| self.outs.get(first + b).is_some_and(|o| is(o, b))))
            .then_some(first)
    }
}

/// One part of gathering a component's tested bits into its compact word (bit `q` =
/// level `q`), as [`gather_plan`] plans it.
pub(crate) enum Gather {
    /// `len` consecutive bits of a port from `bit` on go to bits `q..q + len`.
    Run {
        port: usize,
        bit: usize,
        len: usize,
        q: usize,
    },
    /// The tested bits among the `bits` bits of a port from bit `8 * byte` on, scattered:
    /// looked up in a table of `2^bits` entries (C: 256) of their compact bits (`lut`: its
    /// index, given by the caller's registry).
    Lut {
        port: usize,
        byte: usize,
        bits: usize,
        lut: usize,
    },
    /// Up to 8 one-bit ports, in port (struct field) order: field `i` goes to byte `i` of a
    /// word (adjacent `uint8_t` fields: gcc merges the loads into one), bit 0 of each byte is
    /// packed into one byte by a multiply (field `i` to bit `7 - i`), and that byte is
    /// looked up in a 256-entry table of their levels (C only).
    Bools { ports: Vec<usize>, lut: usize },
}

/// One-bit ports gathered one at a time up to this many per group; from here on
/// [`Gather::Bools`].
const BOOLS_FROM: usize = 5;

/// The gather of `places` (level `q` = port bit `places[q]`): per port byte, one shifted
/// and masked copy when its tested bits are one run going to consecutive levels, else a
/// lookup table; with `bools`, one-bit ports by groups of [`BOOLS_FROM`] to 8
/// ([`Gather::Bools`]). `lut_of(table, bits)` registers a table of `2^bits` entries (256
/// for C, which indexes any byte) and returns its index, so equal tables can be shared.
pub(crate) fn gather_plan(
    nl: &Netlist,
    places: &[BitRef],
    bools: bool,
    lut_of: &mut dyn FnMut(Vec<u64>, usize) -> usize,
) -> Vec<Gather> {
    let mut out = Vec::new();
    let mut grouped = vec![false; places.len()];
    if bools {
        // One-bit ports (their one bit tested), in port order, by groups of 8.
        let mut ones: Vec<(usize, usize)> = places
            .iter()
            .enumerate()
            .filter(|(_, b)| nl.ports.get(b.port).is_some_and(|p| p.width == 1))
            .map(|(q, b)| (b.port, q))
            .collect();
        ones.sort_unstable();
        for group in ones.chunks(8).filter(|g| g.len() >= BOOLS_FROM) {
            let table: Vec<u64> = (0..256usize)
                .map(|x| {
                    group
                        .iter()
                        .enumerate()
                        .filter(|(i, _)| (x >> (7 - i)) & 1 == 1)
                        .map(|(_, (_, q))| 1u64 << q)
                        .sum()
                })
                .collect();
            for (_, q) in group {
                if let Some(g) = grouped.get_mut(*q) {
                    *g = true;
                }
            }
            out.push(Gather::Bools {
                ports: group.iter().map(|(p, _)| *p).collect(),
                lut: lut_of(table, 8),
            });
        }
    }
    // (port, byte) -> (bit in the byte, level) of its tested bits.
    type Byte = ((usize, usize), Vec<(usize, usize)>);
    let mut bytes: Vec<Byte> = Vec::new();
    for (q, b) in places
        .iter()
        .enumerate()
        .filter(|(q, _)| !grouped.get(*q).copied().unwrap_or(false))
    {
        let key = (b.port, b.bit / 8);
        match bytes.iter_mut().find(|(k, _)| *k == key) {
            Some((_, v)) => v.push((b.bit % 8, q)),
            None => bytes.push((key, vec![(b.bit % 8, q)])),
        }
    }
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
                let width = nl.ports.get(port).map_or(8, |p| p.width);
                let n = width.saturating_sub(byte * 8).clamp(1, 8);
                let table: Vec<u64> = (0..256usize)
                    .map(|x| {
                        bits.iter()
                            .filter(|(b, _)| (x >> b) & 1 == 1)
                            .map(|(_, q)| 1u64 << q)
                            .sum()
                    })
                    .collect();
                let lut = lut_of(table, n);
                out.push(Gather::Lut {
                    port,
                    byte,
                    bits: n,
                    lut,
                });
            }
        }
    }
    out
}

/// The composed lowering of one netlist.
pub(crate) struct Plan {
    /// Outputs that are constants.
    pub consts: Vec<(Out, bool)>,
    pub comps: Vec<Comp>,
    pub arrays: Vec<Array>,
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
        let consts = dag
            .roots
            .iter()
            .zip(&names)
            .filter_map(|(r, v)| match r {
                NodeRef::False => Some((*v, false)),
                NodeRef::True => Some((*v, true)),
                NodeRef::Node(_) => None,
            })
            .collect();
        let mut comps = Vec::new();
        let mut arrays: Vec<Array> = Vec::new();
        for DagPart { members, dag: sub } in dag.independent_parts()? {
            // Row order: by port and bit, so a port whose bits all belong to this component
            // is one shifted and masked field of its row (`Comp::field`); the tables and
            // walks do not depend on the order of the roots.
            let mut order: Vec<usize> = (0..members.len()).collect();
            order.sort_by_key(|&j| members.get(j).and_then(|i| names.get(*i)).map(Out::key));
            let members: Vec<usize> = order
                .iter()
                .filter_map(|&j| members.get(j).copied())
                .collect();
            let sub = synth::Dag {
                roots: order
                    .iter()
                    .filter_map(|&j| sub.roots.get(j).copied())
                    .collect(),
                nodes: sub.nodes,
            };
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
            // (Built once: a truth table of 16 levels is 2^16 walks per output.)
            let truth = table.truth_table().filter(|_| outs.len() <= 64);
            let vector = (truth.is_none() && outs.len() >= 2)
                .then(|| VectorTable::choose(&sub, synth::vector_budget(table.links())))
                .flatten()
                .filter(|v| v.levels == table.levels);
            let (form, array) = match (truth, vector) {
                (Some(tt), _) => {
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
                (None, Some(v)) => {
                    let links = v.flat_links(0, 0)?;
                    let root = v.flat_root(0, 0)?;
                    let end = (v.rows.len() as u32) << START_BITS;
                    (
                        Form::Vector {
                            k: v.k,
                            root,
                            end,
                            steps: v.steps(),
                        },
                        Array::Vector {
                            k: v.k,
                            rows: v.rows.len(),
                            links,
                        },
                    )
                }
                (None, None) => {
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

#[cfg(test)]
mod tests {
    use super::*;

    fn comp(outs: Vec<Out>) -> Comp {
        Comp {
            places: Vec::new(),
            outs,
            form: Form::Truth,
            array: 0,
        }
    }

    fn c(port: usize, bit: usize) -> Out {
        Out::Control(BitRef { port, bit })
    }

    fn t(port: usize, bit: usize) -> Out {
        Out::Next(BitRef { port, bit })
    }

    #[test]
    fn a_port_is_a_field_only_when_all_its_bits_are_in_order() {
        let x = comp(vec![c(2, 0), c(2, 1), c(2, 2), c(3, 0), t(3, 0), t(3, 1)]);
        assert_eq!(x.field(2, 3, false), Some(0));
        assert_eq!(x.field(3, 1, false), Some(3));
        assert_eq!(x.field(3, 2, true), Some(4));
        // Wider than what the row holds, or the other role.
        assert_eq!(x.field(2, 4, false), None);
        assert_eq!(x.field(3, 3, true), None);
        assert_eq!(x.field(2, 1, true), None);
        assert_eq!(x.field(9, 1, false), None);
        assert_eq!(x.field(2, 0, false), None);
        // Out of order (not the order `Plan::new` gives, but `field` must not assume it).
        let y = comp(vec![c(2, 1), c(2, 0)]);
        assert_eq!(y.field(2, 2, false), None);
        // A gap.
        let z = comp(vec![c(2, 0), c(4, 0), c(2, 1)]);
        assert_eq!(z.field(2, 2, false), None);
    }

    #[test]
    fn row_order_is_controls_then_next_bits_by_port_and_bit() {
        let mut v = vec![t(0, 1), c(5, 0), t(0, 0), c(1, 2), c(1, 0)];
        v.sort_by_key(Out::key);
        assert_eq!(v, vec![c(1, 0), c(1, 2), c(5, 0), t(0, 0), t(0, 1)]);
    }
}
