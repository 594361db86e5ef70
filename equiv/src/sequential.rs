//! The sequential check of a table design (`hdlgen --verilog-lowering table`), whose registers
//! are not the model's state (they hold features, the previous latch values and a table
//! word) and which has no controllable outputs.
//!
//! It explores the product of the read-back circuit and the controlled model from reset,
//! explicitly: every reachable pair (model state, circuit registers) under every admissible
//! input (valid codes and the model's assumption), with the circuit simulated gate by gate
//! (64 inputs at once) and the model stepped by the software controller (`Controller::apply`,
//! `Game::step_bits`). In every reachable pair the state outputs must show the model's state;
//! a clock edge without tick must keep every register; a reset edge must return to the reset
//! registers. The registers the reset leaves undefined (the table word) start as unknown
//! (three-valued simulation), and every output and every register after the first ticked
//! edge must be known. The product is finite, so when the exploration ends every run from
//! reset has been checked, tick by tick.
//!
//! Independent parts of the model (the two axes of `uav_attitude`; no assumption couples
//! them) are explored one at a time: the circuit's registers outside the cone of a part's
//! state outputs stay unknown, so a part whose outputs or registers needed them would show
//! an undefined value and fail. Their product is never built.

use crate::compare::Leaf;
use hdl_gen::{pick_reset, Design, GenError};
use std::collections::{HashSet, VecDeque};
use synth::{Aig, Engine, UnionFind, Var};

/// Most product states explored before giving up.
pub const MAX_STATES: usize = 4_000_000;

/// What the exploration found.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Explored {
    /// Product states reached from reset.
    pub states: usize,
    /// Ticked transitions simulated (state × admissible input).
    pub transitions: usize,
}

/// Three-valued signals of 64 lanes: `known` lanes have the value `value`.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
struct Tri {
    value: u64,
    known: u64,
}

impl Tri {
    const ZERO: Tri = Tri {
        value: 0,
        known: u64::MAX,
    };
    const X: Tri = Tri { value: 0, known: 0 };
    fn of(b: bool) -> Tri {
        Tri {
            value: if b { u64::MAX } else { 0 },
            known: u64::MAX,
        }
    }
    fn not(self) -> Tri {
        Tri {
            value: !self.value & self.known,
            known: self.known,
        }
    }
    fn and(self, o: Tri) -> Tri {
        let zero = (self.known & !self.value) | (o.known & !o.value);
        let one = self.known & self.value & o.known & o.value;
        Tri {
            value: one,
            known: zero | one,
        }
    }
}

/// The largest variable index (literal / 2) of a gate, input or latch.
fn max_var(aig: &Aig) -> usize {
    aig.ands()
        .iter()
        .map(|g| g.lhs / 2)
        .chain(aig.inputs().iter().map(|x| x.lit / 2))
        .chain(aig.latches().iter().map(|l| l.lit / 2))
        .max()
        .unwrap_or(0) as usize
}

/// The circuit, ready to simulate.
struct Sim<'a> {
    aig: &'a Aig,
    /// Variable index (literal / 2) of every input and latch, by position.
    max_var: usize,
}

impl<'a> Sim<'a> {
    fn new(aig: &'a Aig) -> Self {
        Sim {
            aig,
            max_var: max_var(aig),
        }
    }

    /// One evaluation: (outputs, latch next values) for the given inputs and latches.
    fn eval(&self, inputs: &[Tri], latches: &[Tri]) -> (Vec<Tri>, Vec<Tri>) {
        let mut val = vec![Tri::X; self.max_var + 1];
        val[0] = Tri::ZERO;
        for (x, v) in self.aig.inputs().iter().zip(inputs) {
            val[(x.lit / 2) as usize] = *v;
        }
        for (l, v) in self.aig.latches().iter().zip(latches) {
            val[(l.lit / 2) as usize] = *v;
        }
        let lit = |val: &[Tri], l: u32| {
            let v = val[(l / 2) as usize];
            if l & 1 == 1 {
                v.not()
            } else {
                v
            }
        };
        // yosys writes the AND gates in topological order.
        for g in self.aig.ands() {
            let v = lit(&val, g.rhs0).and(lit(&val, g.rhs1));
            val[(g.lhs / 2) as usize] = v;
        }
        let outs = self
            .aig
            .outputs()
            .iter()
            .map(|o| lit(&val, o.lit))
            .collect();
        let next = self
            .aig
            .latches()
            .iter()
            .map(|l| lit(&val, l.next))
            .collect();
        (outs, next)
    }
}

/// Lane `k` of the three-valued signals `sig` where `keep` holds, as a key (`None` when one
/// of them is unknown; the others read 0).
fn lane(sig: &[Tri], k: usize, keep: &[bool]) -> Option<Vec<u64>> {
    let mut key = vec![0u64; sig.len().div_ceil(64)];
    for (i, s) in sig.iter().enumerate() {
        if !keep[i] {
            continue;
        }
        if (s.known >> k) & 1 == 0 {
            return None;
        }
        if (s.value >> k) & 1 == 1 {
            key[i / 64] |= 1 << (i % 64);
        }
    }
    Some(key)
}

/// Registers from a key, the same in every lane.
fn broadcast(key: &[u64], n: usize) -> Vec<Tri> {
    (0..n)
        .map(|i| Tri::of((key[i / 64] >> (i % 64)) & 1 == 1))
        .collect()
}

/// Check the table design `aig` (inputs `leaves`; output `o` shows state bit `outs[o]`,
/// `None` for other outputs) against the controlled model. `Ok(Err(reason))` on a
/// difference.
pub(crate) fn explore(
    design: &Design,
    aig: &Aig,
    leaves: &[Leaf],
    outs: &[Option<Var>],
) -> Result<Result<Explored, String>, GenError> {
    let mut total = Explored {
        states: 0,
        transitions: 0,
    };
    for comp in components(design) {
        // The circuit's part: the registers in the cone of the component's state outputs.
        let roots: Vec<u32> = outs
            .iter()
            .zip(aig.outputs())
            .filter(|(v, _)| v.is_some_and(|v| comp.contains(&v)))
            .map(|(_, o)| o.lit)
            .collect();
        let cone = latch_cone(aig, &roots);
        match explore_component(design, aig, leaves, outs, &comp, &cone)? {
            Ok(x) => {
                total.states += x.states;
                total.transitions += x.transitions;
            }
            Err(r) => return Ok(Err(r)),
        }
    }
    Ok(Ok(total))
}

/// Independent parts of the controlled model: state and input bits joined when a next-state
/// function or a controller function reads them together (all in one when the assumption
/// is not the conjunction of its parts). Each part with state bits, as its variables.
fn components(design: &Design) -> Vec<Vec<Var>> {
    let game = &design.game;
    let e = &game.engine;
    let n = game.bits.len();
    let mut up = UnionFind::new(n);
    let whole = !e.is_const(&game.assume, true);
    for l in &game.latches {
        for v in e.support(&l.func) {
            up.union(l.cur.index(), v.index());
        }
    }
    for (c, f) in &design.controller.funcs {
        for v in e.support(f) {
            up.union(c.index(), v.index());
        }
    }
    let vars: Vec<Var> = game
        .latches
        .iter()
        .map(|l| l.cur)
        .chain(game.inputs.iter().copied())
        .collect();
    let mut out: Vec<(usize, Vec<Var>)> = Vec::new();
    for v in &vars {
        let r = up.find(v.index());
        match out.iter_mut().find(|(x, _)| *x == r) {
            Some((_, g)) => g.push(*v),
            None => out.push((r, vec![*v])),
        }
    }
    let parts: Vec<Vec<Var>> = out
        .into_iter()
        .map(|(_, g)| g)
        .filter(|g| g.iter().any(|v| game.latches.iter().any(|l| l.cur == *v)))
        .collect();
    // The assumption (valid input codes at least) must be the conjunction of its
    // projections on the parts, or the parts are not independent.
    if whole {
        let mut conj = e.tt();
        for g in &parts {
            let others: Vec<Var> = vars.iter().copied().filter(|v| !g.contains(v)).collect();
            let Ok(p) = e.exists(&game.assume, &others) else {
                return vec![vars];
            };
            let Ok(c) = e.and(&conj, &p) else {
                return vec![vars];
            };
            conj = c;
        }
        if conj != game.assume {
            return vec![vars];
        }
    }
    parts
}

/// The latches in the transitive fan-in of `roots` (through gates and next-state functions).
fn latch_cone(aig: &Aig, roots: &[u32]) -> Vec<bool> {
    let max = max_var(aig);
    let mut gate = vec![None; max + 1];
    for g in aig.ands() {
        gate[(g.lhs / 2) as usize] = Some((g.rhs0 / 2, g.rhs1 / 2));
    }
    let mut latch = vec![None; max + 1];
    for (i, l) in aig.latches().iter().enumerate() {
        latch[(l.lit / 2) as usize] = Some(i);
    }
    let mut seen = vec![false; max + 1];
    let mut cone = vec![false; aig.latches().len()];
    let mut stack: Vec<u32> = roots.iter().map(|l| l / 2).collect();
    while let Some(v) = stack.pop() {
        let v = v as usize;
        if seen[v] {
            continue;
        }
        seen[v] = true;
        if let Some((a, b)) = gate[v] {
            stack.push(a);
            stack.push(b);
        }
        if let Some(i) = latch[v] {
            cone[i] = true;
            stack.push(aig.latches()[i].next / 2);
        }
    }
    cone
}

/// [`explore`] on one component: the model's bits `comp`, the circuit's registers `cone`
/// (the others stay unknown: the component's outputs and registers must not need them).
fn explore_component(
    design: &Design,
    aig: &Aig,
    leaves: &[Leaf],
    outs: &[Option<Var>],
    comp: &[Var],
    cone: &[bool],
) -> Result<Result<Explored, String>, GenError> {
    let game = &design.game;
    let e = &game.engine;
    let nvars = game.bits.len();
    let sim = Sim::new(aig);
    let nl = aig.latches().len();
    let state_vars: Vec<Var> = game
        .latches
        .iter()
        .map(|l| l.cur)
        .filter(|v| comp.contains(v))
        .collect();
    let outs: Vec<Option<Var>> = outs
        .iter()
        .map(|v| v.filter(|v| comp.contains(v)))
        .collect();
    let outs = outs.as_slice();
    // The admissible inputs: valid codes of the component's input variables (the
    // assumption, trivial when there are several components, is checked per state).
    let in_sigs: Vec<&synth::Signal> = game
        .signals
        .iter()
        .filter(|s| s.role == synth::BitRole::Input && s.bits.iter().all(|b| comp.contains(b)))
        .collect();
    let radix: Vec<u64> = in_sigs
        .iter()
        .map(|s| (s.max - s.offset + 1).max(1) as u64)
        .collect();
    let count: u64 = radix.iter().product();
    let codes: Vec<Vec<bool>> = (0..count)
        .map(|mut i| {
            let mut a = vec![false; nvars];
            for (s, r) in in_sigs.iter().zip(&radix) {
                let c = i % r;
                i /= r;
                for (j, v) in s.bits.iter().enumerate() {
                    a[v.index()] = (c >> j) & 1 == 1;
                }
            }
            a
        })
        .collect();
    // The circuit's inputs for lanes of (rst, tick, model inputs).
    let drive = |rst: Tri, tick: Tri, lanes: &[&[bool]]| -> Vec<Tri> {
        leaves
            .iter()
            .map(|l| match l {
                Leaf::Clock => Tri::ZERO,
                Leaf::Reset => rst,
                Leaf::Tick => tick,
                Leaf::Var(v) if !comp.contains(v) => Tri::X,
                Leaf::Var(v) => {
                    let mut t = Tri::ZERO;
                    for (k, a) in lanes.iter().enumerate() {
                        if a[v.index()] {
                            t.value |= 1 << k;
                        }
                    }
                    if lanes.is_empty() {
                        Tri::X
                    } else {
                        t
                    }
                }
            })
            .collect()
    };
    let show = |a: &[bool]| -> String {
        game.signals
            .iter()
            .filter(|s| s.role == synth::BitRole::State && s.bits.iter().all(|b| comp.contains(b)))
            .map(|s| format!("{}={}", s.name, s.show(s.decode(a))))
            .collect::<Vec<_>>()
            .join(" ")
    };
    // The outputs must show the model's state `a` (lane `k`).
    let shows = |o: &[Tri], k: usize, a: &[bool]| -> Option<String> {
        for (i, v) in outs.iter().enumerate() {
            let Some(v) = v else { continue };
            let t = o[i];
            if (t.known >> k) & 1 == 0 {
                return Some(format!(
                    "state output for `{}` is undefined",
                    game.bit_name(*v)
                ));
            }
            if ((t.value >> k) & 1 == 1) != a[v.index()] {
                return Some(format!(
                    "state output for `{}` is {}, the model's state has {}",
                    game.bit_name(*v),
                    (t.value >> k) & 1,
                    u8::from(a[v.index()])
                ));
            }
        }
        None
    };
    // After reset: registers from unknown values with reset high.
    let x_latches = vec![Tri::X; nl];
    let (_, y0) = sim.eval(&drive(Tri::of(true), Tri::X, &[]), &x_latches);
    let mask = |y: Vec<Tri>| -> Vec<Tri> {
        y.into_iter()
            .zip(cone)
            .map(|(t, c)| if *c { t } else { Tri::X })
            .collect()
    };
    let y0 = mask(y0);
    let reset = pick_reset(game, Some(&design.winning))
        .ok_or_else(|| GenError::NoInitialState(design.path.clone()))?;
    let mut x0 = vec![false; nvars];
    for (v, b) in &reset {
        x0[v.index()] = *b;
    }
    let (o0, _) = sim.eval(&drive(Tri::ZERO, Tri::X, &[]), &y0);
    if let Some(r) = shows(&o0, 0, &x0) {
        return Ok(Err(format!("after reset: {r}")));
    }
    let (_, held) = sim.eval(&drive(Tri::ZERO, Tri::ZERO, &[]), &y0);
    if mask(held) != y0 {
        return Ok(Err(
            "after reset, a clock edge without tick changes a register".into(),
        ));
    }
    // Admissible inputs of a state, as assignments (state and input bits).
    let admissible = |x: &[bool]| -> Vec<Vec<bool>> {
        codes
            .iter()
            .filter_map(|u| {
                let mut a = u.clone();
                for v in &state_vars {
                    a[v.index()] = x[v.index()];
                }
                e.eval(&game.assume, &a).then_some(a)
            })
            .collect()
    };
    let key_of = |x: &[bool], y: &[u64]| -> Vec<u64> {
        let mut k = y.to_vec();
        let mut w = 0u64;
        for (i, v) in state_vars.iter().enumerate() {
            if x[v.index()] {
                w |= 1 << (i % 64);
            }
            if i % 64 == 63 || i + 1 == state_vars.len() {
                k.push(w);
                w = 0;
            }
        }
        k
    };
    let mut seen: HashSet<Vec<u64>> = HashSet::new();
    let mut queue: VecDeque<(Vec<bool>, Vec<u64>)> = VecDeque::new();
    let mut transitions = 0usize;
    // Successors of (x, y) (y three-valued): check and enqueue.
    let mut step = |x: &[bool],
                    y: &[Tri],
                    seen: &mut HashSet<Vec<u64>>,
                    queue: &mut VecDeque<(Vec<bool>, Vec<u64>)>|
     -> Result<(), String> {
        let ins = admissible(x);
        for chunk in ins.chunks(64) {
            let lanes: Vec<&[bool]> = chunk.iter().map(|a| a.as_slice()).collect();
            let (_, next) = sim.eval(&drive(Tri::ZERO, Tri::of(true), &lanes), y);
            for (k, a) in chunk.iter().enumerate() {
                transitions += 1;
                let mut m = a.clone();
                design.controller.apply(e, &mut m);
                let stepped = game.step_bits(&m);
                let mut x2 = vec![false; nvars];
                for (l, b) in game.latches.iter().zip(stepped) {
                    x2[l.cur.index()] = b;
                }
                let Some(y2) = lane(&next, k, cone) else {
                    return Err(format!(
                        "in {} a ticked edge leaves a register undefined",
                        show(x)
                    ));
                };
                let key = key_of(&x2, &y2);
                if seen.insert(key) {
                    queue.push_back((x2, y2));
                }
            }
        }
        Ok(())
    };
    if let Err(r) = step(&x0, &y0, &mut seen, &mut queue) {
        return Ok(Err(r));
    }
    while let Some((x, y)) = queue.pop_front() {
        if seen.len() > MAX_STATES {
            return Err(GenError::Layout(format!(
                "the sequential check stopped after {MAX_STATES} product states"
            )));
        }
        let regs = mask(broadcast(&y, nl));
        let (o, held) = sim.eval(&drive(Tri::ZERO, Tri::ZERO, &[]), &regs);
        let held = mask(held);
        if let Some(r) = shows(&o, 0, &x) {
            return Ok(Err(format!("in {}: {r}", show(&x))));
        }
        if held != regs {
            return Ok(Err(format!(
                "in {} a clock edge without tick changes a register",
                show(&x)
            )));
        }
        let (_, back) = sim.eval(&drive(Tri::of(true), Tri::X, &[]), &regs);
        let back = mask(back);
        let refines = back.iter().zip(&y0).all(|(b, r)| {
            let must = r.known;
            b.known & must == must && (b.value ^ r.value) & must == 0
        });
        if !refines {
            return Ok(Err(format!(
                "in {} a reset edge does not return to the reset registers",
                show(&x)
            )));
        }
        if let Err(r) = step(&x, &regs, &mut seen, &mut queue) {
            return Ok(Err(r));
        }
    }
    Ok(Ok(Explored {
        states: seen.len(),
        transitions,
    }))
}
