//! The table plan of `hdlgen --target verilog --style seq --verilog-lowering table`: the
//! controller as a block-RAM table addressed by the *predicted* state (docs/hdlgen.md, "Table
//! lowering").
//!
//! It applies to a model whose controls act only through latches (`kq := k`), with a
//! controller that is a function of the prediction (`--extraction lookahead`). Per
//! independent component (the axes of `uav_attitude`):
//!
//! - every other state variable `x` gets *features* of the current state and inputs from
//!   which its next value follows once the latches are known: an affine `x' = F_x + d_x(l)`
//!   (`F_x` a sum of codes with integer coefficients, fitted on the domain and checked on every
//!   pair of it), or else, bit by bit, the distinct cofactors of the next-state function over
//!   the latch values;
//! - the feature bits are folded (XOR of at most three bits each) into the fewest address
//!   bits that keep every two domain pairs with different words apart;
//! - one word per address holds the controller's choice for *every* latch value, so the
//!   address never waits for the table's own output.
//!
//! The design registers the features (not the state) and the previous latch values `m`; the
//! state is `x = F_x + d_x(m)` (or the cofactor bit that `m` selects), and the latches are the
//! slot `m` selects in the word read at the previous edge. The table is filled on the states
//! the closed loop reaches from the initial ones (the only ones a design reset into its
//! initial state ever visits) and admissible inputs.

use crate::load::Design;
use crate::netlist::{Netlist, PortRole};
use crate::vectors::set_code;
use std::collections::HashMap;
use synth::{closed_loop_reachable, Biodivine, Engine, UnionFind, Var};

/// A BDD of the design's engine.
type Bdd = <Biodivine as Engine>::Bdd;

/// Most state and input valuations enumerated per component.
pub const MAX_VALUATIONS: u128 = 1 << 24;

/// Why a design has no table form.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum TableError {
    /// The table lowering is sequential only.
    #[error("--verilog-lowering table needs --style seq (the table is addressed by the predicted state)")]
    NotSeq,
    /// A controllable variable is not copied into a state variable.
    #[error("--verilog-lowering table: controllable `{0}` is not copied into a state variable")]
    #[diagnostic(help("the table form needs every control to act through a latch, as `kq := k`"))]
    NotLatched(String),
    /// A state variable that is not a latch reads a controllable bit.
    #[error(
        "--verilog-lowering table: the next value of `{state}` reads controllable `{control}`"
    )]
    #[diagnostic(help("only latches (`kq := k`) may read controls"))]
    ReadsControl {
        /// The state variable.
        state: String,
        /// The control it reads.
        control: String,
    },
    /// Too many valuations to enumerate.
    #[error("--verilog-lowering table: the component of `{component}` has {count} state and input valuations (at most {max} are enumerated)")]
    TooLarge {
        /// A variable of the component.
        component: String,
        /// Its valuations.
        count: u128,
        /// The limit.
        max: u128,
    },
    /// Too many feature or word bits.
    #[error("--verilog-lowering table: the component of `{component}` needs {bits} {what} bits (at most {max})")]
    TooWide {
        /// A variable of the component.
        component: String,
        /// Feature or word.
        what: &'static str,
        /// How many.
        bits: usize,
        /// The limit.
        max: usize,
    },
    /// Two domain pairs with the same features and latches get different moves.
    #[error("--verilog-lowering table: the controller is not a function of the predicted state: {first} and {second} share features and latches but move differently")]
    #[diagnostic(help("generate with --extraction lookahead"))]
    NotLookahead {
        /// One state and input.
        first: String,
        /// The other.
        second: String,
    },
}

/// How a predicted state variable's next value follows from the features.
#[derive(Clone, Debug)]
pub(crate) enum Form {
    /// `x'_code = Σ coef · code + delta[slot]`, the sum being the feature `F_x` (signed,
    /// `width` bits).
    Affine {
        /// (port, coefficient) over predicted state and input ports.
        terms: Vec<(usize, i64)>,
        /// Per slot (latch values), the constant.
        delta: Vec<i64>,
        /// Bits of the feature register (two's complement).
        width: usize,
        /// The feature's reset value.
        reset: i64,
    },
    /// Bit `j` of `x'` is the cofactor `classes[j][class_of[j][slot]]` of its next-state
    /// function.
    Bits {
        /// Per bit, the distinct cofactors over the latch values (over state and inputs).
        classes: Vec<Vec<Bdd>>,
        /// Per bit, per slot, the class.
        class_of: Vec<Vec<usize>>,
        /// Per bit, per class, the reset value of its register.
        reset: Vec<Vec<bool>>,
    },
}

/// A predicted state variable.
#[derive(Clone, Debug)]
pub(crate) struct Pred {
    /// Its port.
    pub port: usize,
    /// How it is computed.
    pub form: Form,
}

/// One independent component: its table and registers.
#[derive(Clone, Debug)]
pub(crate) struct Comp {
    /// Latch state ports, in port order, with the control port each copies.
    pub latches: Vec<(usize, usize)>,
    /// Valid latch codes per slot (one code per latch, in latch order).
    pub slots: Vec<Vec<u64>>,
    /// The slot of the reset state's latch codes.
    pub reset_slot: usize,
    /// A packed latch code no slot uses, loaded into `m` by reset: it selects the reset
    /// latch values and the reset slot's constants (no reset flag in front of the latches).
    /// `None` when every code is a slot.
    pub reset_code: Option<u64>,
    /// Predicted state variables.
    pub preds: Vec<Pred>,
    /// Bits of one slot of a word (the latches' widths summed).
    pub slot_bits: usize,
    /// Feature bits, in order: each affine feature's bits (LSB first), then each class bit.
    pub features: Vec<FeatureBit>,
    /// Address bit `i` is the XOR of these feature bits.
    pub address: Vec<Vec<usize>>,
    /// Words by address (absent: never read, zero).
    pub words: Vec<(u64, u128)>,
    /// Domain pairs the table was filled from.
    pub pairs: usize,
}

/// One feature bit.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum FeatureBit {
    /// Bit `bit` of the affine feature of predicted variable `pred` (index into
    /// [`Comp::preds`]).
    Affine {
        /// Which predicted variable.
        pred: usize,
        /// Which bit.
        bit: usize,
    },
    /// The class register of bit `bit`, class `class`, of predicted variable `pred`.
    Class {
        /// Which predicted variable.
        pred: usize,
        /// Which bit of it.
        bit: usize,
        /// Which class.
        class: usize,
    },
}

impl Comp {
    /// Bits of a word: every slot.
    pub fn word_bits(&self) -> usize {
        self.slots.len() * self.slot_bits
    }

    /// The packed latch codes of slot `s` (the value `m` holds for it).
    pub fn slot_code(&self, nl: &Netlist, s: usize) -> u64 {
        pack(nl, &self.latches, &self.slots[s])
    }
}

/// The table plan of a design.
#[derive(Clone, Debug)]
pub(crate) struct Plan {
    /// The components.
    pub comps: Vec<Comp>,
}

/// Latch codes packed latch by latch from bit 0 (`latches` as in [`Comp::latches`]): the
/// layout of the register `m`, of one slot of a word and of the reset code.
pub(crate) fn pack(nl: &Netlist, latches: &[(usize, usize)], codes: &[u64]) -> u64 {
    let mut m = 0u64;
    let mut at = 0;
    for ((l, _), c) in latches.iter().zip(codes) {
        m |= c << at;
        at += nl.ports[*l].width;
    }
    m
}

/// Bits needed for `v` in two's complement (at least 1).
pub(crate) fn signed_bits(lo: i64, hi: i64) -> usize {
    let mut w = 1;
    while lo < -(1i64 << (w - 1)) || hi > (1i64 << (w - 1)) - 1 {
        w += 1;
    }
    w
}

/// Build the table plan of a sequential design (`nl` is its mux netlist: ports and reset).
pub(crate) fn plan(design: &Design, nl: &Netlist) -> Result<Plan, crate::GenError> {
    let game = &design.game;
    let e = &game.engine;
    let nvars = e.num_vars() as usize;
    // Which port each BDD variable belongs to (current-state, input and control bits).
    let mut port_of: Vec<Option<(usize, usize)>> = vec![None; nvars];
    for (p, port) in nl.ports.iter().enumerate() {
        for (j, v) in port.vars.iter().enumerate() {
            port_of[v.index()] = Some((p, j));
        }
    }
    let latch_of = |v: Var| game.latches.iter().find(|l| l.cur == v);
    // Latches: state ports whose bits copy the bits of one control port.
    let mut copies: Vec<Option<usize>> = vec![None; nl.ports.len()];
    for (p, port) in nl.ports.iter().enumerate() {
        if port.role != PortRole::State {
            continue;
        }
        let copied: Vec<Option<(usize, usize)>> = port
            .vars
            .iter()
            .map(|v| {
                let l = latch_of(*v)?;
                nl.ports
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| c.role == PortRole::Control)
                    .find_map(|(c, cp)| {
                        cp.vars
                            .iter()
                            .position(|cv| l.func == e.var(*cv))
                            .map(|j| (c, j))
                    })
            })
            .collect();
        if let Some(Some((c, _))) = copied.first() {
            let c = *c;
            let whole = copied.iter().enumerate().all(|(j, x)| *x == Some((c, j)))
                && nl.ports[c].width == port.width
                && nl.ports[c].offset == port.offset;
            if whole {
                copies[p] = Some(c);
                continue;
            }
        }
        // Not a latch: its next value must not read a control.
        for v in &port.vars {
            let Some(l) = latch_of(*v) else { continue };
            if let Some(c) = e
                .support(&l.func)
                .iter()
                .filter_map(|s| port_of[s.index()])
                .find(|(q, _)| nl.ports[*q].role == PortRole::Control)
            {
                return Err(TableError::ReadsControl {
                    state: port.name.clone(),
                    control: nl.ports[c.0].name.clone(),
                }
                .into());
            }
        }
    }
    for (c, port) in nl.ports.iter().enumerate() {
        if port.role == PortRole::Control && !copies.contains(&Some(c)) {
            return Err(TableError::NotLatched(port.name.clone()).into());
        }
    }
    // Components: controls with what their functions read, states with what their next
    // values read, latches with their controls.
    let mut sets = UnionFind::new(nl.ports.len());
    let link = |sets: &mut UnionFind, p: usize, f: &Bdd| {
        for s in e.support(f) {
            if let Some((q, _)) = port_of[s.index()] {
                sets.union(p, q);
            }
        }
    };
    for (v, f) in &design.controller.funcs {
        if let Some((p, _)) = port_of[v.index()] {
            link(&mut sets, p, f);
        }
    }
    for (p, port) in nl.ports.iter().enumerate() {
        if port.role != PortRole::State {
            continue;
        }
        if let Some(c) = copies[p] {
            sets.union(p, c);
            continue;
        }
        for v in &port.vars {
            if let Some(l) = latch_of(*v) {
                link(&mut sets, p, &l.func);
            }
        }
    }
    let controls: Vec<usize> = (0..nl.ports.len())
        .filter(|p| nl.ports[*p].role == PortRole::Control)
        .collect();
    // A state that no control influences joins the first component: its features are
    // computed there, and the address folding drops those the table does not need.
    if let Some(&first) = controls.first() {
        for (p, port) in nl.ports.iter().enumerate() {
            let controlled = controls.iter().any(|c| sets.find(*c) == sets.find(p));
            if port.role == PortRole::State && !controlled {
                sets.union(p, first);
            }
        }
    }
    let mut roots: Vec<usize> = Vec::new();
    for c in &controls {
        let r = sets.find(*c);
        if !roots.contains(&r) {
            roots.push(r);
        }
    }
    // The domain: reachable closed-loop states from the initial winning ones, admissible
    // inputs.
    let start = e.and(&game.init, &design.winning)?;
    let reach = closed_loop_reachable(game, &design.controller, &start)?;
    let dom = e.and(&reach, &game.assume)?;
    let mut comps = Vec::new();
    for r in roots {
        let members: Vec<usize> = (0..nl.ports.len()).filter(|p| sets.find(*p) == r).collect();
        comps.push(component(design, nl, &members, &copies, &dom)?);
    }
    Ok(Plan { comps })
}

/// Mixed-radix digits of `i` over `radix`.
fn digits(mut i: u128, radix: &[u64]) -> Vec<u64> {
    radix
        .iter()
        .map(|r| {
            let d = (i % u128::from(*r)) as u64;
            i /= u128::from(*r);
            d
        })
        .collect()
}

/// The code in the bits of `vars`.
fn get(a: &[bool], vars: &[Var]) -> u64 {
    vars.iter()
        .enumerate()
        .map(|(j, v)| u64::from(a[v.index()]) << j)
        .sum()
}

/// One domain pair of a component.
struct Pair {
    /// Codes of the component's state and input ports (in `vals_ports` order).
    codes: Vec<u64>,
    /// Its slot (current latch values).
    slot: usize,
    /// The move: the next latch codes, packed as one slot of a word.
    word: u64,
    /// Next codes of the predicted ports (in `preds` order).
    next: Vec<u64>,
    /// The full assignment (for evaluating cofactors).
    assignment: Vec<bool>,
}

fn component(
    design: &Design,
    nl: &Netlist,
    members: &[usize],
    copies: &[Option<usize>],
    dom: &Bdd,
) -> Result<Comp, crate::GenError> {
    let game = &design.game;
    let e = &game.engine;
    let nvars = e.num_vars() as usize;
    let name = nl.ports[members[0]].name.clone();
    let latches: Vec<(usize, usize)> = members
        .iter()
        .filter_map(|p| copies[*p].map(|c| (*p, c)))
        .collect();
    let preds: Vec<usize> = members
        .iter()
        .copied()
        .filter(|p| nl.ports[*p].role == PortRole::State && copies[*p].is_none())
        .collect();
    let inputs: Vec<usize> = members
        .iter()
        .copied()
        .filter(|p| nl.ports[*p].role == PortRole::Input)
        .collect();
    // Valuations: predicted states, latches, inputs.
    let vals_ports: Vec<usize> = preds
        .iter()
        .chain(latches.iter().map(|(l, _)| l))
        .chain(&inputs)
        .copied()
        .collect();
    let radix: Vec<u64> = vals_ports
        .iter()
        .map(|p| (nl.ports[*p].max - nl.ports[*p].offset + 1).max(1) as u64)
        .collect();
    let count: u128 = radix.iter().map(|r| u128::from(*r)).product();
    if count > MAX_VALUATIONS {
        return Err(TableError::TooLarge {
            component: name,
            count,
            max: MAX_VALUATIONS,
        }
        .into());
    }
    let slot_radix: Vec<u64> = latches
        .iter()
        .map(|(l, _)| (nl.ports[*l].max - nl.ports[*l].offset + 1).max(1) as u64)
        .collect();
    let nslots: usize = slot_radix.iter().map(|r| *r as usize).product();
    let slots: Vec<Vec<u64>> = (0..nslots as u128)
        .map(|i| digits(i, &slot_radix))
        .collect();
    let slot_of = |codes: &[u64]| -> usize {
        let mut s = 0usize;
        for (c, r) in codes.iter().zip(&slot_radix).rev() {
            s = s * (*r as usize) + *c as usize;
        }
        s
    };
    let slot_bits: usize = latches.iter().map(|(l, _)| nl.ports[*l].width).sum();
    // The domain, projected on the component.
    let keep: Vec<Var> = vals_ports
        .iter()
        .flat_map(|p| nl.ports[*p].vars.iter().copied())
        .collect();
    let others: Vec<Var> = game
        .latches
        .iter()
        .map(|l| l.cur)
        .chain(game.inputs.iter().copied())
        .filter(|v| !keep.contains(v))
        .collect();
    let dom_c = e.exists(dom, &others)?;
    // The component's controller functions, in triangulation order.
    let ctl_vars: Vec<Var> = latches
        .iter()
        .flat_map(|(_, c)| nl.ports[*c].vars.iter().copied())
        .collect();
    let funcs: Vec<&(Var, Bdd)> = design
        .controller
        .funcs
        .iter()
        .filter(|(v, _)| ctl_vars.contains(v))
        .collect();
    let next_funcs: Vec<Vec<&Bdd>> = preds
        .iter()
        .map(|p| {
            nl.ports[*p]
                .vars
                .iter()
                .map(|v| {
                    &game
                        .latches
                        .iter()
                        .find(|l| l.cur == *v)
                        .expect("a state bit is a latch")
                        .func
                })
                .collect()
        })
        .collect();
    let mut pairs: Vec<Pair> = Vec::new();
    let mut a = vec![false; nvars];
    for i in 0..count {
        let codes = digits(i, &radix);
        for (p, c) in vals_ports.iter().zip(&codes) {
            set_code(&mut a, &nl.ports[*p].vars, *c);
        }
        if !e.eval(&dom_c, &a) {
            continue;
        }
        for (v, f) in &funcs {
            a[v.index()] = e.eval(f, &a);
        }
        // The move: the controls, copied into the latches (same widths).
        let moves: Vec<u64> = latches
            .iter()
            .map(|(_, c)| get(&a, &nl.ports[*c].vars))
            .collect();
        let word = pack(nl, &latches, &moves);
        let lcodes: Vec<u64> = latches
            .iter()
            .map(|(l, _)| get(&a, &nl.ports[*l].vars))
            .collect();
        let next = next_funcs
            .iter()
            .map(|bits| {
                bits.iter()
                    .enumerate()
                    .map(|(j, f)| u64::from(e.eval(f, &a)) << j)
                    .sum()
            })
            .collect();
        pairs.push(Pair {
            codes,
            slot: slot_of(&lcodes),
            word,
            next,
            assignment: a.clone(),
        });
    }
    // The reset state.
    let reset_code = |p: usize| -> u64 {
        nl.reset
            .get(p)
            .map(|bits| {
                bits.iter()
                    .enumerate()
                    .map(|(j, b)| u64::from(*b) << j)
                    .sum()
            })
            .unwrap_or(0)
    };
    let reset_lcodes: Vec<u64> = latches.iter().map(|(l, _)| reset_code(*l)).collect();
    let reset_slot = slot_of(&reset_lcodes);
    // Features.
    let mut pred_forms = Vec::new();
    for (k, p) in preds.iter().enumerate() {
        let affine = if nl.ports[*p].width > 1 {
            fit_affine(&vals_ports, &preds, &inputs, &pairs, k, nslots)
        } else {
            None
        };
        let form = match affine {
            Some((terms, delta, lo, hi)) => {
                let reset = reset_code(*p) as i64 - delta[reset_slot];
                Form::Affine {
                    terms,
                    delta,
                    width: signed_bits(lo.min(reset), hi.max(reset)),
                    reset,
                }
            }
            None => {
                let mut classes = Vec::new();
                let mut class_of = Vec::new();
                let mut reset = Vec::new();
                for (j, f) in next_funcs[k].iter().enumerate() {
                    let mut cls: Vec<Bdd> = Vec::new();
                    let mut of = Vec::with_capacity(nslots);
                    for codes in &slots {
                        let mut asg: Vec<(Var, bool)> = Vec::new();
                        for ((l, _), c) in latches.iter().zip(codes) {
                            for (b, v) in nl.ports[*l].vars.iter().enumerate() {
                                asg.push((*v, (c >> b) & 1 == 1));
                            }
                        }
                        let g = e.restrict(f, &asg);
                        let i = match cls.iter().position(|x| *x == g) {
                            Some(i) => i,
                            None => {
                                cls.push(g);
                                cls.len() - 1
                            }
                        };
                        of.push(i);
                    }
                    let bit = (reset_code(*p) >> j) & 1 == 1;
                    reset.push((0..cls.len()).map(|c| c == of[reset_slot] && bit).collect());
                    classes.push(cls);
                    class_of.push(of);
                }
                Form::Bits {
                    classes,
                    class_of,
                    reset,
                }
            }
        };
        pred_forms.push(Pred { port: *p, form });
    }
    let mut features = Vec::new();
    for (k, pr) in pred_forms.iter().enumerate() {
        match &pr.form {
            Form::Affine { width, .. } => {
                features.extend((0..*width).map(|bit| FeatureBit::Affine { pred: k, bit }))
            }
            Form::Bits { classes, .. } => {
                for (bit, cls) in classes.iter().enumerate() {
                    features.extend((0..cls.len()).map(|class| FeatureBit::Class {
                        pred: k,
                        bit,
                        class,
                    }));
                }
            }
        }
    }
    if features.len() > 64 {
        return Err(TableError::TooWide {
            component: name,
            what: "feature",
            bits: features.len(),
            max: 64,
        }
        .into());
    }
    let word_bits = nslots * slot_bits;
    if word_bits > 128 || slot_bits > 64 {
        return Err(TableError::TooWide {
            component: name,
            what: "word",
            bits: word_bits,
            max: 128,
        }
        .into());
    }
    // Feature vector of every pair; the entries per (vector, slot).
    let index: HashMap<usize, usize> = vals_ports
        .iter()
        .enumerate()
        .map(|(i, p)| (*p, i))
        .collect();
    let feature_value = |pr: &Pred, pair: &Pair, bit: &FeatureBit| -> bool {
        match (bit, &pr.form) {
            (FeatureBit::Affine { bit, .. }, Form::Affine { terms, .. }) => {
                let f: i64 = terms
                    .iter()
                    .map(|(p, c)| c * pair.codes[index[p]] as i64)
                    .sum();
                (f >> bit) & 1 == 1
            }
            (FeatureBit::Class { bit, class, .. }, Form::Bits { classes, .. }) => {
                e.eval(&classes[*bit][*class], &pair.assignment)
            }
            _ => false,
        }
    };
    let mut entries: HashMap<u64, (Vec<Option<u64>>, usize)> = HashMap::new();
    for (n, pair) in pairs.iter().enumerate() {
        let mut fv = 0u64;
        for (i, fb) in features.iter().enumerate() {
            let pred = match fb {
                FeatureBit::Affine { pred, .. } | FeatureBit::Class { pred, .. } => *pred,
            };
            if feature_value(&pred_forms[pred], pair, fb) {
                fv |= 1 << i;
            }
        }
        let entry = entries.entry(fv).or_insert_with(|| (vec![None; nslots], n));
        match entry.0[pair.slot] {
            Some(w) if w != pair.word => {
                let show = |p: &Pair| {
                    vals_ports
                        .iter()
                        .zip(&p.codes)
                        .map(|(q, c)| {
                            let port = &nl.ports[*q];
                            format!("{} = {}", port.name, port.offset + *c as i64)
                        })
                        .collect::<Vec<_>>()
                        .join(", ")
                };
                let first = pairs
                    .iter()
                    .find(|q| {
                        q.slot == pair.slot
                            && q.word == w
                            && features.iter().enumerate().all(|(i, fb)| {
                                let pred = match fb {
                                    FeatureBit::Affine { pred, .. }
                                    | FeatureBit::Class { pred, .. } => *pred,
                                };
                                feature_value(&pred_forms[pred], q, fb) == ((fv >> i) & 1 == 1)
                            })
                    })
                    .map(show)
                    .unwrap_or_default();
                return Err(TableError::NotLookahead {
                    first,
                    second: show(pair),
                }
                .into());
            }
            _ => entry.0[pair.slot] = Some(pair.word),
        }
    }
    // Check the affine forms reproduce every next value (they were fitted on the pairs).
    let vectors: Vec<(u64, Vec<Option<u64>>)> =
        entries.into_iter().map(|(k, (w, _))| (k, w)).collect();
    let address = fold(&vectors, features.len());
    let mut words: HashMap<u64, u128> = HashMap::new();
    for (fv, slots_w) in &vectors {
        let addr = address_of(&address, *fv);
        let w = words.entry(addr).or_insert(0);
        for (s, x) in slots_w.iter().enumerate() {
            if let Some(x) = x {
                *w |= u128::from(*x) << (s * slot_bits);
            }
        }
    }
    let mut words: Vec<(u64, u128)> = words.into_iter().filter(|(_, w)| *w != 0).collect();
    words.sort_unstable();
    let used: Vec<u64> = slots.iter().map(|c| pack(nl, &latches, c)).collect();
    let reset_code = (slot_bits < 64)
        .then(|| (0..1u64 << slot_bits).find(|c| !used.contains(c)))
        .flatten();
    Ok(Comp {
        latches,
        slots,
        reset_slot,
        reset_code,
        preds: pred_forms,
        slot_bits,
        features,
        address,
        words,
        pairs: pairs.len(),
    })
}

/// A fitted affine next value: the terms (port, coefficient), the per-slot constants and the
/// range of the sum over the pairs.
type Affine = (Vec<(usize, i64)>, Vec<i64>, i64, i64);

/// Fit `x'_code = Σ a_i · code_i + d[slot]` for predicted variable `k` over the pairs, with
/// coefficients from unit differences; `None` unless it reproduces every pair. Returns the
/// terms, the per-slot constants and the range of the sum.
fn fit_affine(
    vals_ports: &[usize],
    preds: &[usize],
    inputs: &[usize],
    pairs: &[Pair],
    k: usize,
    nslots: usize,
) -> Option<Affine> {
    let terms_ports: Vec<usize> = (0..vals_ports.len())
        .filter(|i| preds.contains(&vals_ports[*i]) || inputs.contains(&vals_ports[*i]))
        .collect();
    let mut at: HashMap<(&[u64], usize), u64> = HashMap::with_capacity(pairs.len());
    for p in pairs {
        at.insert((&p.codes[..], p.slot), p.next[k]);
    }
    let mut coef = vec![0i64; vals_ports.len()];
    for &i in &terms_ports {
        for p in pairs {
            let mut q = p.codes.clone();
            q[i] += 1;
            if let Some(n) = at.get(&(&q[..], p.slot)) {
                coef[i] = *n as i64 - p.next[k] as i64;
                break;
            }
        }
    }
    let sum = |p: &Pair| -> i64 {
        terms_ports
            .iter()
            .map(|i| coef[*i] * p.codes[*i] as i64)
            .sum()
    };
    let mut delta: Vec<Option<i64>> = vec![None; nslots];
    let (mut lo, mut hi) = (i64::MAX, i64::MIN);
    for p in pairs {
        let s = sum(p);
        let d = p.next[k] as i64 - s;
        match delta[p.slot] {
            None => delta[p.slot] = Some(d),
            Some(x) if x != d => return None,
            Some(_) => {}
        }
        lo = lo.min(s);
        hi = hi.max(s);
    }
    if pairs.is_empty() {
        return None;
    }
    let terms = terms_ports
        .iter()
        .filter(|i| coef[**i] != 0)
        .map(|i| (vals_ports[*i], coef[*i]))
        .collect();
    Some((
        terms,
        delta.into_iter().map(|d| d.unwrap_or(0)).collect(),
        lo,
        hi,
    ))
}

/// The address of feature vector `fv`: bit `i` is the XOR of the feature bits `address[i]`.
pub(crate) fn address_of(address: &[Vec<usize>], fv: u64) -> u64 {
    address
        .iter()
        .enumerate()
        .map(|(i, set)| {
            let b = set.iter().fold(false, |x, f| x ^ ((fv >> f) & 1 == 1));
            u64::from(b) << i
        })
        .sum()
}

/// Whether the address map keeps every two vectors whose words disagree in some slot apart.
fn compatible(address: &[Vec<usize>], vectors: &[(u64, Vec<Option<u64>>)]) -> bool {
    let mut seen: HashMap<u64, Vec<Option<u64>>> = HashMap::with_capacity(vectors.len());
    for (fv, w) in vectors {
        let a = address_of(address, *fv);
        match seen.get_mut(&a) {
            None => {
                seen.insert(a, w.clone());
            }
            Some(old) => {
                for (o, n) in old.iter_mut().zip(w) {
                    match (*o, *n) {
                        (Some(x), Some(y)) if x != y => return false,
                        (None, Some(y)) => *o = Some(y),
                        _ => {}
                    }
                }
            }
        }
    }
    true
}

/// Most feature bits XOR-ed into one address bit (one LUT4 with the bit itself).
const MAX_FOLD: usize = 3;

/// Fold `n` feature bits into as few address bits as keep the vectors apart: drop bits that
/// are not needed, then XOR pairs of bits together while it stays compatible, from the
/// highest bits down.
fn fold(vectors: &[(u64, Vec<Option<u64>>)], n: usize) -> Vec<Vec<usize>> {
    let mut address: Vec<Vec<usize>> = (0..n).map(|i| vec![i]).collect();
    loop {
        let mut changed = false;
        // Drop a bit.
        for i in (0..address.len()).rev() {
            let mut cand = address.clone();
            cand.remove(i);
            if compatible(&cand, vectors) {
                address = cand;
                changed = true;
            }
        }
        // Merge two bits.
        'merge: for i in (0..address.len()).rev() {
            for j in (0..i).rev() {
                if address[i].len() + address[j].len() > MAX_FOLD {
                    continue;
                }
                let mut cand = address.clone();
                let moved = cand.remove(i);
                cand[j].extend(moved);
                cand[j].sort_unstable();
                if compatible(&cand, vectors) {
                    address = cand;
                    changed = true;
                    break 'merge;
                }
            }
        }
        if !changed {
            return address;
        }
    }
}
