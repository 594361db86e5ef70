//! The AIGER target.
//!
//! * For an AIGER game: the SYNTCOMP output format — the specification circuit with every
//!   controllable input replaced by the controller's logic; the uncontrollable inputs, the
//!   latches (with their resets) and the one error output stay.
//!   Invariant constraints of the game are folded into the error output (one extra latch).
//! * For any other model: the controlled system — uncontrollable input bits as inputs, state
//!   bits as latches, and one output that is 1 exactly when an admissible input (the model's
//!   assumption holds, and has held so far) meets a state where an invariant or a range
//!   obligation is violated. With one initial state the latches start in it; with several,
//!   extra inputs pick any initial state in the first step (see `controlled_system`).
//!
//! Gates are built with structural hashing and constant folding; a BDD node becomes one mux
//! (at most three AND gates).

use crate::backend::{OutFile, Output};
use crate::load::Design;
use crate::load::SiftedController;
use crate::netlist::{flatten, lower, pick_reset, BitRef, Net, Netlist, PortRole, Step, Style};
use crate::GenError;
use std::collections::HashMap;
use std::fmt::Write;
use std::time::Instant;
use synth::{Aig, Biodivine, Controller, Engine, LatchReset, NodeRef};

/// An AIG under construction: literals are `2 * var + negated`, 0/1 the constants.
struct Builder {
    next_var: u32,
    ands: Vec<(u32, u32, u32)>,
    strash: HashMap<(u32, u32), u32>,
}

impl Builder {
    fn new(first_gate_var: u32) -> Self {
        Builder {
            next_var: first_gate_var,
            ands: Vec::new(),
            strash: HashMap::new(),
        }
    }

    fn and(&mut self, a: u32, b: u32) -> u32 {
        let (a, b) = if a > b { (a, b) } else { (b, a) };
        if b == 0 || a == (b ^ 1) {
            return 0;
        }
        if b == 1 || a == b {
            return a;
        }
        if let Some(l) = self.strash.get(&(a, b)) {
            return *l;
        }
        let lit = 2 * self.next_var;
        self.next_var += 1;
        self.ands.push((lit, a, b));
        self.strash.insert((a, b), lit);
        lit
    }

    fn or(&mut self, a: u32, b: u32) -> u32 {
        self.and(a ^ 1, b ^ 1) ^ 1
    }

    fn mux(&mut self, s: u32, hi: u32, lo: u32) -> u32 {
        if hi == lo {
            return hi;
        }
        let t = self.and(s, hi);
        let e = self.and(s ^ 1, lo);
        self.or(t, e)
    }
}

/// Literals of every mux and controller bit of a netlist, given the literal of each
/// non-control port bit.
fn lower_nets(
    nl: &Netlist,
    b: &mut Builder,
    leaf: &dyn Fn(BitRef) -> Option<u32>,
) -> Result<(Vec<u32>, HashMap<BitRef, u32>), GenError> {
    let mut mux_lit: Vec<u32> = Vec::with_capacity(nl.muxes.len());
    let mut ctl: HashMap<BitRef, u32> = HashMap::new();
    let lit = |n: Net, mux_lit: &[u32], ctl: &HashMap<BitRef, u32>| -> Result<u32, GenError> {
        match n {
            Net::Const(v) => Ok(u32::from(v)),
            Net::Mux(i) => mux_lit.get(i).copied().ok_or(GenError::Dag),
            Net::Bit(r) => ctl
                .get(&r)
                .copied()
                .or_else(|| leaf(r))
                .ok_or(GenError::Dag),
        }
    };
    for step in nl.schedule() {
        match step {
            Step::Control(a) => {
                let l = lit(a.net, &mux_lit, &ctl)?;
                ctl.insert(a.bit, l);
            }
            Step::Mux(_, m) => {
                let s = lit(Net::Bit(m.sel), &mux_lit, &ctl)?;
                let hi = lit(m.hi, &mux_lit, &ctl)?;
                let lo = lit(m.lo, &mux_lit, &ctl)?;
                let l = b.mux(s, hi, lo);
                mux_lit.push(l);
            }
        }
    }
    Ok((mux_lit, ctl))
}

fn net_lit(
    n: Net,
    mux_lit: &[u32],
    ctl: &HashMap<BitRef, u32>,
    leaf: &dyn Fn(BitRef) -> Option<u32>,
) -> Result<u32, GenError> {
    match n {
        Net::Const(v) => Ok(u32::from(v)),
        Net::Mux(i) => mux_lit.get(i).copied().ok_or(GenError::Dag),
        Net::Bit(r) => ctl
            .get(&r)
            .copied()
            .or_else(|| leaf(r))
            .ok_or(GenError::Dag),
    }
}

struct Circuit {
    inputs: Vec<(u32, String)>,
    latches: Vec<(u32, u32, LatchReset, String)>,
    output: (u32, String),
    ands: Vec<(u32, u32, u32)>,
    max_var: u32,
    comment: String,
}

fn write(c: &Circuit) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "aag {} {} {} 1 {}",
        c.max_var,
        c.inputs.len(),
        c.latches.len(),
        c.ands.len()
    );
    for (l, _) in &c.inputs {
        let _ = writeln!(s, "{l}");
    }
    for (l, n, r, _) in &c.latches {
        match r {
            LatchReset::Zero => {
                let _ = writeln!(s, "{l} {n}");
            }
            LatchReset::One => {
                let _ = writeln!(s, "{l} {n} 1");
            }
            LatchReset::Uninitialized => {
                let _ = writeln!(s, "{l} {n} {l}");
            }
        }
    }
    let _ = writeln!(s, "{}", c.output.0);
    for (a, b0, b1) in &c.ands {
        let _ = writeln!(s, "{a} {b0} {b1}");
    }
    for (k, (_, n)) in c.inputs.iter().enumerate() {
        let _ = writeln!(s, "i{k} {n}");
    }
    for (k, (_, _, _, n)) in c.latches.iter().enumerate() {
        let _ = writeln!(s, "l{k} {n}");
    }
    let _ = writeln!(s, "o0 {}", c.output.1);
    s.push_str("c\n");
    s.push_str(&c.comment);
    s
}

/// Generate the AIGER output of a design.
///
/// The circuit is built twice, from the triangulated controller and from its flattened form
/// ([`flatten`]), and the one with fewer AND gates is written (both compute the same
/// controller; the report names the choice).
pub fn generate(design: &Design) -> Result<Output, GenError> {
    let flat = flatten(&design.game, &design.controller)?;
    let mut best: Option<(usize, Output)> = None;
    for (ctl, how) in [(&design.controller, "chained"), (&flat, "flattened")] {
        let (ands, mut out) = match &design.aig {
            Some(aig) => game_circuit(design, aig, ctl)?,
            None => controlled_system(design, ctl)?,
        };
        if let Some(line) = out.report.first_mut() {
            line.push_str(&format!(", {how} controller"));
        }
        if best.as_ref().is_none_or(|(n, _)| ands < *n) {
            best = Some((ands, out));
        }
    }
    best.map(|(_, o)| o).ok_or(GenError::Dag)
}

/// SYNTCOMP output format for an AIGER game.
fn game_circuit(
    design: &Design,
    aig: &Aig,
    controller: &Controller<Biodivine>,
) -> Result<(usize, Output), GenError> {
    let game = &design.game;
    let nl = lower(game, controller, Style::Comb, &[], &[])?;
    let n_in = aig.inputs().len();
    let n_latch = aig.latches().len();
    if game.signals.len() != n_in + n_latch {
        return Err(GenError::Layout(
            "AIGER game signals do not match the circuit".into(),
        ));
    }
    // New numbering: uncontrollable inputs, then latches, then gates.
    let mut var_map: HashMap<u32, u32> = HashMap::new(); // old var -> new literal
    let mut inputs = Vec::new();
    let mut next_var = 1u32;
    for (i, x) in aig.inputs().iter().enumerate() {
        if !aig.is_controllable(i) {
            var_map.insert(x.lit / 2, 2 * next_var);
            inputs.push((2 * next_var, aig.input_name(i)));
            next_var += 1;
        }
    }
    let mut latch_lits = Vec::new();
    for (l, x) in aig.latches().iter().enumerate() {
        var_map.insert(x.lit / 2, 2 * next_var);
        latch_lits.push((2 * next_var, x, aig.latch_name(l)));
        next_var += 1;
    }
    let mut b = Builder::new(next_var);
    // Leaves of the controller netlist: port -> signal -> AIG input/latch.
    let leaf = |r: BitRef| -> Option<u32> {
        let p = nl.ports.get(r.port)?;
        let old = if p.signal < n_in {
            aig.inputs().get(p.signal)?.lit
        } else {
            aig.latches().get(p.signal - n_in)?.lit
        };
        var_map.get(&(old / 2)).copied()
    };
    let (mux_lit, ctl) = lower_nets(&nl, &mut b, &leaf)?;
    let controller_gates = b.ands.len();
    for (r, l) in &ctl {
        let p = nl.ports.get(r.port).ok_or(GenError::Dag)?;
        let x = aig.inputs().get(p.signal).ok_or(GenError::Dag)?;
        var_map.insert(x.lit / 2, *l);
    }
    let _ = mux_lit;
    // The original gates, in dependency order (iteratively).
    let gate_of: HashMap<u32, (u32, u32)> = aig
        .ands()
        .iter()
        .map(|g| (g.lhs / 2, (g.rhs0, g.rhs1)))
        .collect();
    let map_lit =
        |lit: u32, b: &mut Builder, var_map: &mut HashMap<u32, u32>| -> Result<u32, GenError> {
            let mut stack = vec![lit / 2];
            while let Some(v) = stack.last().copied() {
                if v == 0 || var_map.contains_key(&v) {
                    stack.pop();
                    continue;
                }
                let (r0, r1) = *gate_of.get(&v).ok_or(GenError::Dag)?;
                let ready = |x: u32| x / 2 == 0 || var_map.contains_key(&(x / 2));
                if ready(r0) && ready(r1) {
                    let m = |x: u32| -> u32 {
                        if x / 2 == 0 {
                            x
                        } else {
                            var_map.get(&(x / 2)).copied().unwrap_or(0) ^ (x & 1)
                        }
                    };
                    let l = b.and(m(r0), m(r1));
                    var_map.insert(v, l);
                    stack.pop();
                } else {
                    if !ready(r0) {
                        stack.push(r0 / 2);
                    }
                    if !ready(r1) {
                        stack.push(r1 / 2);
                    }
                }
            }
            Ok(if lit / 2 == 0 {
                lit
            } else {
                var_map.get(&(lit / 2)).copied().unwrap_or(0) ^ (lit & 1)
            })
        };
    let (error, error_name) = aig.error_literal()?;
    let mut out_lit = map_lit(error, &mut b, &mut var_map)?;
    let mut latches = Vec::new();
    for (lit, x, name) in &latch_lits {
        let n = map_lit(x.next, &mut b, &mut var_map)?;
        latches.push((*lit, n, x.reset, name.clone()));
    }
    // Invariant constraints (AIGER 1.9 `C`) are folded into the error output, as the
    // SYNTCOMP tools do (yosys' AIGER reader and ABC's `pdr` do not keep a `C` section): the
    // error counts only while every constraint has held so far, tracked by one extra latch.
    if !aig.constraints().is_empty() {
        let mut held = 1u32;
        for c in aig.constraints() {
            let l = map_lit(c.lit, &mut b, &mut var_map)?;
            held = b.and(held, l);
        }
        let failed = 2 * b.next_var;
        b.next_var += 1;
        let now = b.and(out_lit, held);
        out_lit = b.and(now, failed ^ 1);
        let next = b.or(failed, held ^ 1);
        latches.push((
            failed,
            next,
            LatchReset::Zero,
            "dcs_constraint_failed".into(),
        ));
    }
    let total = b.ands.len();
    let c = Circuit {
        max_var: b.next_var - 1,
        inputs,
        latches,
        output: (out_lit, error_name),
        ands: b.ands,
        comment: format!(
            "synthesized by dcsflow hdlgen from {}: {} AND gates ({} in the controller)\n",
            design.path, total, controller_gates
        ),
    };
    let text = write(&c);
    let name = format!("{}.aag", crate::design_name(&game.name, Style::Comb));
    Ok((
        total,
        Output {
            files: vec![OutFile { name, text }],
            testbench: Vec::new(),
            report: vec![format!(
                "AND gates: {total} (controller {controller_gates}, {} muxes)",
                nl.muxes.len()
            )],
        },
    ))
}

/// The controlled system of a model, with "invariant violated" as the output.
fn controlled_system(
    design: &Design,
    controller: &Controller<Biodivine>,
) -> Result<(usize, Output), GenError> {
    let game = &design.game;
    let e = &game.engine;
    let reset = pick_reset(game, Some(&design.winning))
        .ok_or_else(|| GenError::NoInitialState(design.path.clone()))?;
    let safe = game.safe_all()?;
    // One initial state: the latches start in it. Several: see `pick` below.
    let single = e.implies(&game.init, &e.cube(&reset)?)?;
    let mut extra = vec![
        ("assume".to_string(), game.assume.clone()),
        ("safe".to_string(), safe),
    ];
    if !single {
        extra.push(("init".to_string(), game.init.clone()));
    }
    let nl = lower(game, controller, Style::Seq, &reset, &extra)?;
    let mut inputs = Vec::new();
    let mut bit_lit: HashMap<BitRef, u32> = HashMap::new();
    let mut next_var = 1u32;
    for (i, p) in nl.ports_of(PortRole::Input) {
        for bit in 0..p.width {
            bit_lit.insert(BitRef { port: i, bit }, 2 * next_var);
            inputs.push((2 * next_var, format!("{}[{bit}]", p.name)));
            next_var += 1;
        }
    }
    // Several initial states: one extra input per state bit picks the initial state in the
    // first step (`dcs_running` = 0), when the state bits read these inputs instead of the
    // latches; the output then only counts on runs whose picked state satisfies `!initial`
    // (`dcs_init_ok`). So every initial state is checked, without AIGER 1.9 uninitialized
    // latches or constraints (which yosys' reader and ABC's `pdr` do not keep).
    let mut pick: Vec<(BitRef, u32)> = Vec::new();
    if !single {
        for (i, p) in nl.ports_of(PortRole::State) {
            for bit in 0..p.width {
                pick.push((BitRef { port: i, bit }, 2 * next_var));
                inputs.push((2 * next_var, format!("dcs_initial_{}[{bit}]", p.name)));
                next_var += 1;
            }
        }
    }
    let mut latch_of = Vec::new();
    for (k, (i, p)) in nl.ports_of(PortRole::State).enumerate() {
        for bit in 0..p.width {
            bit_lit.insert(BitRef { port: i, bit }, 2 * next_var);
            let r = nl
                .reset
                .get(k)
                .and_then(|v| v.get(bit))
                .copied()
                .unwrap_or(false);
            latch_of.push((
                BitRef { port: i, bit },
                2 * next_var,
                r,
                format!("{}[{bit}]", p.name),
            ));
            next_var += 1;
        }
    }
    let constant_assume = e.is_const(&game.assume, true);
    let env_bad = if constant_assume {
        None
    } else {
        let l = 2 * next_var;
        next_var += 1;
        Some(l)
    };
    let (running, init_ok) = if single {
        (None, None)
    } else {
        next_var += 2;
        (Some(2 * (next_var - 2)), Some(2 * (next_var - 1)))
    };
    let mut b = Builder::new(next_var);
    if let Some(run) = running {
        // The state the logic reads: the latch once running, the picked state before.
        for (r, l) in &pick {
            if let Some(q) = bit_lit.get_mut(r) {
                *q = b.mux(run, *q, *l);
            }
        }
    }
    let pick_gates = b.ands.len();
    let leaf = |r: BitRef| bit_lit.get(&r).copied();
    let (mux_lit, ctl) = lower_nets(&nl, &mut b, &leaf)?;
    let controller_gates = b.ands.len() - pick_gates;
    let get = |name: &str| nl.extra.iter().find(|(n, _)| n == name).map(|(_, n)| *n);
    let assume = net_lit(get("assume").ok_or(GenError::Dag)?, &mux_lit, &ctl, &leaf)?;
    let safe = net_lit(get("safe").ok_or(GenError::Dag)?, &mux_lit, &ctl, &leaf)?;
    let mut latches = Vec::new();
    let mut valid = 1u32;
    if let (Some(run), Some(ok)) = (running, init_ok) {
        let init = net_lit(get("init").ok_or(GenError::Dag)?, &mux_lit, &ctl, &leaf)?;
        valid = b.mux(run, ok, init);
        latches.push((run, 1, LatchReset::Zero, "dcs_running".into()));
        latches.push((ok, valid, LatchReset::Zero, "dcs_init_ok".into()));
    }
    for (r, lit, init, name) in &latch_of {
        let a = nl.next.iter().find(|a| a.bit == *r).ok_or(GenError::Dag)?;
        let n = net_lit(a.net, &mux_lit, &ctl, &leaf)?;
        let reset = if *init {
            LatchReset::One
        } else {
            LatchReset::Zero
        };
        latches.push((*lit, n, reset, name.clone()));
    }
    let bad = b.and(assume, safe ^ 1);
    let violated = b.and(bad, valid);
    let out = match env_bad {
        Some(l) => {
            let o = b.and(violated, l ^ 1);
            // The assumption failed once: the environment left its contract, stop reporting.
            let n = b.or(l, assume ^ 1);
            latches.push((l, n, LatchReset::Zero, "dcs_assumption_failed".into()));
            o
        }
        None => violated,
    };
    let total = b.ands.len();
    let c = Circuit {
        max_var: b.next_var - 1,
        inputs,
        latches,
        output: (out, "invariant_violated".into()),
        ands: b.ands,
        comment: format!(
            "controlled system generated by dcsflow hdlgen from {}: {} AND gates ({} in the controller)\n",
            design.path, total, controller_gates
        ),
    };
    let name = format!("{}.aag", crate::design_name(&game.name, Style::Seq));
    Ok((
        total,
        Output {
            files: vec![OutFile {
                name,
                text: write(&c),
            }],
            testbench: Vec::new(),
            report: vec![format!(
                "AND gates: {total} (controller {controller_gates}, {} muxes)",
                nl.muxes.len()
            )],
        },
    ))
}

/// The shape of the AIGER output of a game (`hdlgen --aiger-form`).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum AigerForm {
    /// SYNTCOMP's solution format, as its syntactic checker reads it: every line of the
    /// specification (uncontrollable inputs, latches, output, AND gates) kept verbatim with
    /// its literals, each controllable input redefined as an AND gate (`c r r`) of the
    /// controller's output `r`, and the controller's gates appended (sharing the
    /// specification's gates that read no controllable input). AND count: the
    /// specification's, plus one per controllable input, plus the controller's.
    #[default]
    Syntcomp,
    /// The specification's gates rebuilt with the controller substituted into them and
    /// constant-folded (smaller, but not SYNTCOMP's syntax: the specification's gates are
    /// not kept).
    Folded,
}

impl AigerForm {
    /// `syntcomp` or `folded`.
    pub fn as_str(self) -> &'static str {
        match self {
            AigerForm::Syntcomp => "syntcomp",
            AigerForm::Folded => "folded",
        }
    }
}

/// The controller of a game as a combinational AIG of its own: inputs are the game's
/// uncontrollable inputs then its latches (in file order), outputs its controllable inputs
/// (in file order). Returns the ASCII text, the specification literal of each input and the
/// specification literal of each controllable input.
fn controller_only(
    design: &Design,
    aig: &Aig,
    controller: &Controller<Biodivine>,
) -> Result<(String, Vec<u32>, Vec<u32>), GenError> {
    let nl = lower(&design.game, controller, Style::Comb, &[], &[])?;
    let n_in = aig.inputs().len();
    let mut new_of: HashMap<usize, u32> = HashMap::new(); // signal -> new literal
    let mut spec_lits = Vec::new();
    for (i, x) in aig.inputs().iter().enumerate() {
        if !aig.is_controllable(i) {
            spec_lits.push(x.lit);
            new_of.insert(i, 2 * spec_lits.len() as u32);
        }
    }
    for (l, x) in aig.latches().iter().enumerate() {
        spec_lits.push(x.lit);
        new_of.insert(n_in + l, 2 * spec_lits.len() as u32);
    }
    let mut b = Builder::new(spec_lits.len() as u32 + 1);
    let leaf = |r: BitRef| -> Option<u32> {
        let p = nl.ports.get(r.port)?;
        new_of.get(&p.signal).copied()
    };
    let (_, ctl) = lower_nets(&nl, &mut b, &leaf)?;
    let mut out_of: HashMap<usize, u32> = HashMap::new(); // controllable signal -> literal
    for (r, l) in &ctl {
        let p = nl.ports.get(r.port).ok_or(GenError::Dag)?;
        out_of.insert(p.signal, *l);
    }
    let mut outs = Vec::new();
    let mut ctl_lits = Vec::new();
    for (i, x) in aig.inputs().iter().enumerate() {
        if aig.is_controllable(i) {
            ctl_lits.push(x.lit);
            // A bit the controller leaves unconstrained is free: 0.
            outs.push(out_of.get(&i).copied().unwrap_or(0));
        }
    }
    let mut s = String::new();
    let _ = writeln!(
        s,
        "aag {} {} 0 {} {}",
        b.next_var - 1,
        spec_lits.len(),
        outs.len(),
        b.ands.len()
    );
    for k in 0..spec_lits.len() {
        let _ = writeln!(s, "{}", 2 * (k + 1));
    }
    for o in &outs {
        let _ = writeln!(s, "{o}");
    }
    for (a, b0, b1) in &b.ands {
        let _ = writeln!(s, "{a} {b0} {b1}");
    }
    Ok((s, spec_lits, ctl_lits))
}

/// Each AND gate's variable and its two input literals.
fn gates_of(circuit: &Aig) -> HashMap<u32, (u32, u32)> {
    circuit
        .ands()
        .iter()
        .map(|g| (g.lhs / 2, (g.rhs0, g.rhs1)))
        .collect()
}

/// The value of variable `var`, folding the gates below it bottom-up (iteratively, so deep
/// circuits do not overflow the stack): `val` holds the values of the leaves (and of the
/// gates already folded, which it also receives), and a gate's value is `gate` of its two
/// input literals, each with the value of the literal's variable.
fn fold_gates<T: Copy>(
    gates: &HashMap<u32, (u32, u32)>,
    val: &mut HashMap<u32, T>,
    var: u32,
    gate: &mut impl FnMut((u32, T), (u32, T)) -> T,
) -> Result<T, GenError> {
    let mut stack = vec![var];
    while let Some(v) = stack.last().copied() {
        if val.contains_key(&v) {
            stack.pop();
            continue;
        }
        let (r0, r1) = *gates.get(&v).ok_or(GenError::Dag)?;
        match (val.get(&(r0 / 2)).copied(), val.get(&(r1 / 2)).copied()) {
            (Some(a), Some(c)) => {
                let t = gate((r0, a), (r1, c));
                val.insert(v, t);
                stack.pop();
            }
            (a, c) => {
                if a.is_none() {
                    stack.push(r0 / 2);
                }
                if c.is_none() {
                    stack.push(r1 / 2);
                }
            }
        }
    }
    val.get(&var).copied().ok_or(GenError::Dag)
}

/// The literals of `roots` of `circuit` rebuilt in `b`, with input `k` of `circuit` mapped
/// to `leaf[k]` (structural hashing shares gates `b` already has).
fn rebuild(
    circuit: &Aig,
    leaf: &[u32],
    roots: &[u32],
    b: &mut Builder,
    known: &HashMap<u32, u32>,
) -> Result<Vec<u32>, GenError> {
    // var -> its literal in b; variable 0 is the constant false; `known` gates are not
    // rebuilt (their literals stand for them).
    let mut val: HashMap<u32, u32> = HashMap::from([(0, 0)]);
    for (k, x) in circuit.inputs().iter().enumerate() {
        val.insert(x.lit / 2, *leaf.get(k).ok_or(GenError::Dag)?);
    }
    val.extend(known.iter().map(|(&v, &l)| (v, l)));
    let gates = gates_of(circuit);
    let mut and = |(r0, a): (u32, u32), (r1, c): (u32, u32)| b.and(a ^ (r0 & 1), c ^ (r1 & 1));
    roots
        .iter()
        .map(|&root| Ok(fold_gates(&gates, &mut val, root / 2, &mut and)? ^ (root & 1)))
        .collect()
}

/// Variables of the specification's gates that read a controllable input (directly or
/// through other gates).
fn reads_control(aig: &Aig) -> Result<std::collections::HashSet<u32>, GenError> {
    let mut dep: HashMap<u32, bool> = HashMap::from([(0, false)]);
    for (i, x) in aig.inputs().iter().enumerate() {
        dep.insert(x.lit / 2, aig.is_controllable(i));
    }
    for x in aig.latches() {
        dep.insert(x.lit / 2, false);
    }
    let gates = gates_of(aig);
    let mut or = |(_, a): (u32, bool), (_, c): (u32, bool)| a || c;
    for g in aig.ands() {
        fold_gates(&gates, &mut dep, g.lhs / 2, &mut or)?;
    }
    Ok(dep
        .into_iter()
        .filter(|(_, d)| *d)
        .map(|(v, _)| v)
        .collect())
}

/// Words of the simulation signatures in [`spec_matches`] (64 patterns each).
const SIG_WORDS: usize = 64;
/// Up to this many leaves the signatures enumerate every assignment (2¹² = 64 × 64
/// patterns), so equal signatures are equal functions; beyond it they are seeded random
/// patterns and every match is confirmed with BDDs.
const EXHAUSTIVE_LEAVES: usize = 12;
/// Node budget of the BDDs that confirm the matches of one splice; when it runs out, the
/// remaining controller gates are kept as they are.
const MATCH_NODES: usize = 200_000;

/// A simulation signature: one bit per input pattern.
type Sig = [u64; SIG_WORDS];

/// Controller gates that compute a function some gate of the specification already
/// computes: variable of `circuit` → literal of the specification (a gate that reads no
/// controllable input, a leaf, or the constant), to be used in its place. Structural hashing
/// in [`splice`] reuses only identically built gates; this finds the same function (or its
/// complement) built differently, e.g. `mv4n`'s controller is one of its specification's
/// gates. Candidates come from simulation signatures over the leaves (the uncontrollable
/// inputs and the latches, `leaf` in the order of `circuit`'s inputs); above
/// `exhaustive_leaves` leaves each is confirmed with BDDs before it is used.
fn spec_matches(
    aig: &Aig,
    control: &std::collections::HashSet<u32>,
    circuit: &Aig,
    leaf: &[u32],
    exhaustive_leaves: usize,
) -> Result<HashMap<u32, u32>, GenError> {
    let exhaustive = leaf.len() <= exhaustive_leaves;
    let mut rng = 0x9e37_79b9_7f4a_7c15u64;
    let mut leaf_sig = |k: usize| -> Sig {
        let mut s = [0u64; SIG_WORDS];
        for (w, word) in s.iter_mut().enumerate() {
            *word = if exhaustive {
                // Pattern p = 64 w + b sets leaf k to bit k of p.
                (0..64).fold(0u64, |acc, b| acc | ((((64 * w + b) >> k) & 1) as u64) << b)
            } else {
                rng ^= rng << 13;
                rng ^= rng >> 7;
                rng ^= rng << 17;
                rng
            };
        }
        s
    };
    // Signatures in one arena; `T = usize` indexes it (fold_gates needs `Copy` values).
    let mut arena: Vec<Sig> = vec![[0; SIG_WORDS]];
    let mut spec_val: HashMap<u32, usize> = HashMap::from([(0, 0)]);
    let mut circ_val: HashMap<u32, usize> = HashMap::from([(0, 0)]);
    for (k, &l) in leaf.iter().enumerate() {
        arena.push(leaf_sig(k));
        spec_val.insert(l / 2, arena.len() - 1);
        let x = circuit.inputs().get(k).ok_or(GenError::Dag)?;
        circ_val.insert(x.lit / 2, arena.len() - 1);
    }
    let gate = |arena: &mut Vec<Sig>, (r0, a): (u32, usize), (r1, c): (u32, usize)| {
        let (m0, m1) = (
            0u64.wrapping_sub((r0 & 1) as u64),
            0u64.wrapping_sub((r1 & 1) as u64),
        );
        let mut s = [0u64; SIG_WORDS];
        for (w, word) in s.iter_mut().enumerate() {
            *word = (arena[a][w] ^ m0) & (arena[c][w] ^ m1);
        }
        arena.push(s);
        arena.len() - 1
    };
    // The specification's signals that read no controllable input, first definition kept.
    let spec_gates = gates_of(aig);
    let mut by_sig: HashMap<Sig, u32> = HashMap::new();
    let normal = |s: &Sig| -> (Sig, u32) {
        if s[0] & 1 == 1 {
            let mut n = *s;
            n.iter_mut().for_each(|w| *w = !*w);
            (n, 1)
        } else {
            (*s, 0)
        }
    };
    by_sig.insert([0; SIG_WORDS], 0);
    for &l in leaf {
        let (n, f) = normal(&arena[spec_val[&(l / 2)]]);
        by_sig.entry(n).or_insert((l & !1) ^ f);
    }
    for g in aig.ands() {
        let v = g.lhs / 2;
        if control.contains(&v) {
            continue;
        }
        let i = fold_gates(&spec_gates, &mut spec_val, v, &mut |a, c| {
            gate(&mut arena, a, c)
        })?;
        let (n, f) = normal(&arena[i]);
        by_sig.entry(n).or_insert((2 * v) ^ f);
    }
    // The controller's gates, each looked up.
    let circ_gates = gates_of(circuit);
    let mut out = HashMap::new();
    let mut check = if exhaustive {
        None
    } else {
        Some(Confirm::new(&spec_gates, circuit, &circ_gates, leaf))
    };
    for g in circuit.ands() {
        let v = g.lhs / 2;
        let i = fold_gates(&circ_gates, &mut circ_val, v, &mut |a, c| {
            gate(&mut arena, a, c)
        })?;
        let (n, f) = normal(&arena[i]);
        let Some(&spec) = by_sig.get(&n) else {
            continue;
        };
        let lit = spec ^ f;
        let confirmed = match check.as_mut() {
            None => true,
            Some(c) => match c.equal(2 * v, lit) {
                Some(eq) => eq,
                // Out of BDD nodes: the rest is kept as built.
                None => break,
            },
        };
        if confirmed {
            out.insert(v, lit);
        }
    }
    Ok(out)
}

/// BDD checks of [`spec_matches`]' candidates: each side's cone over the leaves, memoized
/// across checks, within [`MATCH_NODES`] nodes.
struct Confirm<'a> {
    e: Biodivine,
    spec_gates: &'a HashMap<u32, (u32, u32)>,
    circ_gates: &'a HashMap<u32, (u32, u32)>,
    bdds: Vec<<Biodivine as Engine>::Bdd>,
    spec_val: HashMap<u32, usize>,
    circ_val: HashMap<u32, usize>,
}

impl<'a> Confirm<'a> {
    fn new(
        spec_gates: &'a HashMap<u32, (u32, u32)>,
        circuit: &Aig,
        circ_gates: &'a HashMap<u32, (u32, u32)>,
        leaf: &[u32],
    ) -> Self {
        let e = <Biodivine as Engine>::new(
            leaf.len() as u32,
            synth::Budget::new(Some(MATCH_NODES), None),
        );
        let mut bdds = vec![e.ff()];
        let mut spec_val = HashMap::from([(0, 0)]);
        let mut circ_val = HashMap::from([(0, 0)]);
        for (k, &l) in leaf.iter().enumerate() {
            bdds.push(e.var(synth::Var(k as u32)));
            spec_val.insert(l / 2, bdds.len() - 1);
            if let Some(x) = circuit.inputs().get(k) {
                circ_val.insert(x.lit / 2, bdds.len() - 1);
            }
        }
        Confirm {
            e,
            spec_gates,
            circ_gates,
            bdds,
            spec_val,
            circ_val,
        }
    }

    /// Whether circuit literal `c` and specification literal `s` are the same function;
    /// `None` when the BDDs ran out of nodes.
    fn equal(&mut self, c: u32, s: u32) -> Option<bool> {
        let a = self.bdd(c, false)?;
        let b = self.bdd(s, true)?;
        let d = self.e.xor(&a, &b).ok()?;
        Some(self.e.is_const(&d, false))
    }

    fn bdd(&mut self, lit: u32, spec: bool) -> Option<<Biodivine as Engine>::Bdd> {
        let (gates, val) = if spec {
            (self.spec_gates, &mut self.spec_val)
        } else {
            (self.circ_gates, &mut self.circ_val)
        };
        let (e, bdds) = (&self.e, &mut self.bdds);
        let mut failed = false;
        let i = fold_gates(gates, val, lit / 2, &mut |(r0, a), (r1, c)| {
            let x = if r0 & 1 == 1 {
                e.not(&bdds[a])
            } else {
                bdds[a].clone()
            };
            let y = if r1 & 1 == 1 {
                e.not(&bdds[c])
            } else {
                bdds[c].clone()
            };
            match e.and(&x, &y) {
                Ok(z) => bdds.push(z),
                Err(_) => {
                    failed = true;
                    bdds.push(e.ff());
                }
            }
            bdds.len() - 1
        })
        .ok()?;
        if failed {
            return None;
        }
        let r = self.bdds[i].clone();
        Some(if lit & 1 == 1 { self.e.not(&r) } else { r })
    }
}

/// The SYNTCOMP-format solution of an AIGER game ([`AigerForm::Syntcomp`]). With
/// `minimize = Some(max_nodes)` the controller alone is passed through ABC
/// ([`crate::minimize`], proved equal with BDDs) before it is spliced in. Games with
/// invariant constraints or a bad-state property instead of an output get the folded form.
pub fn syntcomp(design: &Design, minimize: Option<usize>) -> Result<Output, GenError> {
    let Some(aig) = design.aig.as_ref() else {
        return generate(design);
    };
    if !aig.constraints().is_empty() || aig.outputs().len() != 1 || !aig.bad().is_empty() {
        let mut out = generate(design)?;
        out.report
            .push("folded form: the game has constraints or properties".into());
        return Ok(out);
    }
    let folded = generate(design).ok();
    let folded_ands = folded
        .as_ref()
        .and_then(|o| o.report.first())
        .and_then(|l| l.strip_prefix("AND gates: "))
        .and_then(|l| l.split(' ').next())
        .map(str::to_string)
        .unwrap_or_else(|| "-".into());
    let flat = flatten(&design.game, &design.controller)?;
    let mut best: Option<(usize, String, &str)> = None;
    for (ctl, how) in [(&design.controller, "chained"), (&flat, "flattened")] {
        let (text, _, _) = controller_only(design, aig, ctl)?;
        let n = text
            .lines()
            .next()
            .and_then(|h| h.split(' ').nth(5))
            .and_then(|a| a.parse::<usize>().ok())
            .unwrap_or(usize::MAX);
        if best.as_ref().is_none_or(|(m, _, _)| n < *m) {
            best = Some((n, text, how));
        }
    }
    let (_, text, how) = best.ok_or(GenError::Dag)?;
    let (_, leaf, ctl_lits) = controller_only(
        design,
        aig,
        if how == "chained" {
            &design.controller
        } else {
            &flat
        },
    )?;
    let extra = format!("{how} controller; folded form {folded_ands}");
    splice(
        aig,
        &design.path,
        &design.game.name,
        &text,
        &leaf,
        &ctl_lits,
        &extra,
        minimize,
        None,
    )
}

/// The SYNTCOMP-format solution from a controller-only circuit `text` (inputs: the
/// specification literals `leaf`, outputs: the controllable inputs `ctl_lits`).
#[allow(clippy::too_many_arguments)]
fn splice(
    aig: &Aig,
    path: &str,
    game_name: &str,
    text: &str,
    leaf: &[u32],
    ctl_lits: &[u32],
    how: &str,
    minimize: Option<usize>,
    deadline: Option<Instant>,
) -> Result<Output, GenError> {
    let name = format!("{game_name}_controller.aag");
    let (circuit_text, note) = match minimize {
        Some(max_nodes) => {
            match crate::minimize::minimize_until(text, &name, max_nodes, deadline) {
                Ok(m) => {
                    let note = format!(
                    "controller minimized by ABC from {} to {} AND gates (proved equal with BDDs)",
                    m.before, m.after
                );
                    (m.text, Some(note))
                }
                // Out of time, or ABC missing or wrong: the unminimized controller (never
                // an unproved one).
                Err(e) => (
                    text.to_string(),
                    Some(format!("controller not minimized: {e}")),
                ),
            }
        }
        None => (text.to_string(), None),
    };
    let circuit = synth::parse_aiger(&name, circuit_text.as_bytes())?;
    // Splice: the specification verbatim, then the controller's gates.
    let mut b = Builder::new(aig.max_var() + 1);
    let control = reads_control(aig)?;
    for g in aig.ands() {
        if !control.contains(&(g.lhs / 2)) {
            let (x, y) = if g.rhs0 > g.rhs1 {
                (g.rhs0, g.rhs1)
            } else {
                (g.rhs1, g.rhs0)
            };
            b.strash.entry((x, y)).or_insert(g.lhs);
        }
    }
    let roots: Vec<u32> = circuit.outputs().iter().map(|o| o.lit).collect();
    let known = spec_matches(aig, &control, &circuit, leaf, EXHAUSTIVE_LEAVES)?;
    let outs = rebuild(&circuit, leaf, &roots, &mut b, &known)?;
    if outs.len() != ctl_lits.len() {
        return Err(GenError::Layout(
            "the controller circuit does not have one output per controllable input".into(),
        ));
    }
    let controller_gates = b.ands.len();
    let spec_ands = aig.ands().len();
    let total = spec_ands + ctl_lits.len() + controller_gates;
    let uncontrollable: Vec<usize> = (0..aig.inputs().len())
        .filter(|i| !aig.is_controllable(*i))
        .collect();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "aag {} {} {} 1 {}",
        b.next_var - 1,
        uncontrollable.len(),
        aig.latches().len(),
        total
    );
    for &i in &uncontrollable {
        let _ = writeln!(s, "{}", aig.inputs()[i].lit);
    }
    for x in aig.latches() {
        match x.reset {
            LatchReset::Zero => {
                let _ = writeln!(s, "{} {}", x.lit, x.next);
            }
            LatchReset::One => {
                let _ = writeln!(s, "{} {} 1", x.lit, x.next);
            }
            LatchReset::Uninitialized => {
                let _ = writeln!(s, "{} {} {}", x.lit, x.next, x.lit);
            }
        }
    }
    let (error, error_name) = aig.error_literal()?;
    let _ = writeln!(s, "{error}");
    for g in aig.ands() {
        let _ = writeln!(s, "{} {} {}", g.lhs, g.rhs0, g.rhs1);
    }
    for (c, r) in ctl_lits.iter().zip(&outs) {
        let _ = writeln!(s, "{c} {r} {r}");
    }
    for (a, b0, b1) in &b.ands {
        let _ = writeln!(s, "{a} {b0} {b1}");
    }
    for (k, &i) in uncontrollable.iter().enumerate() {
        let _ = writeln!(s, "i{k} {}", aig.input_name(i));
    }
    for l in 0..aig.latches().len() {
        let _ = writeln!(s, "l{l} {}", aig.latch_name(l));
    }
    let _ = writeln!(s, "o0 {error_name}");
    let _ = writeln!(
        s,
        "c\nsynthesized by dcsflow hdlgen from {path} (SYNTCOMP form, {how}): {total} AND \
         gates = {spec_ands} of the specification + {} controllable inputs + {controller_gates} \
         of the controller{}",
        ctl_lits.len(),
        note.as_ref().map(|n| format!("; {n}")).unwrap_or_default()
    );
    let mut report = vec![format!(
        "AND gates: {total} (SYNTCOMP form: specification {spec_ands} + controllable inputs {} + \
         controller {controller_gates}, {how})",
        ctl_lits.len()
    )];
    report.extend(note);
    Ok(Output {
        files: vec![OutFile {
            name: format!("{}.aag", crate::design_name(game_name, Style::Comb)),
            text: s,
        }],
        testbench: Vec::new(),
        report,
    })
}

/// The SYNTCOMP-format solution of an AIGER game from its controller as triangulated in the
/// sifting engine's order ([`crate::load_sifted`]): each BDD node becomes one mux, so the
/// circuit keeps the sifted order's size (moving the functions into a static order can make
/// them many times larger).
pub fn syntcomp_sifted(
    s: &SiftedController,
    minimize: Option<usize>,
    deadline: Option<Instant>,
) -> Result<Output, GenError> {
    let aig = &s.aig;
    let n_in = aig.inputs().len();
    let mut leaf = Vec::new();
    let mut new_of: HashMap<u32, u32> = HashMap::new(); // specification literal -> new
    for (i, x) in aig.inputs().iter().enumerate() {
        if !aig.is_controllable(i) {
            leaf.push(x.lit);
            new_of.insert(x.lit, 2 * leaf.len() as u32);
        }
    }
    for x in aig.latches() {
        leaf.push(x.lit);
        new_of.insert(x.lit, 2 * leaf.len() as u32);
    }
    let _ = n_in;
    let mut ctl_lits = Vec::new();
    for (i, x) in aig.inputs().iter().enumerate() {
        if aig.is_controllable(i) {
            ctl_lits.push(x.lit);
        }
    }
    let mut best: Option<(usize, String, &str)> = None;
    let candidates = [
        (Some(&s.funcs), "chained controller in the sifted order"),
        (s.flat.as_ref(), "flattened controller in the sifted order"),
    ];
    for (funcs, how) in candidates {
        let Some(funcs) = funcs else { continue };
        let (n, text) = dag_circuit(s, funcs, &new_of, leaf.len())?;
        if best.as_ref().is_none_or(|(m, _, _)| n < *m) {
            best = Some((n, text, how));
        }
    }
    let (_, text, how) = best.ok_or(GenError::Dag)?;
    if !aig.constraints().is_empty() || aig.outputs().len() != 1 || !aig.bad().is_empty() {
        return Err(GenError::Layout(
            "the SYNTCOMP form needs a game with one output and no constraints".into(),
        ));
    }
    let name = std::path::Path::new(&s.path)
        .file_stem()
        .map(|x| x.to_string_lossy().into_owned())
        .unwrap_or_else(|| "game".into());
    splice(
        aig, &s.path, &name, &text, &leaf, &ctl_lits, how, minimize, deadline,
    )
}

/// The controller-only circuit of one set of sifted functions (see [`syntcomp_sifted`]):
/// its AND count and ASCII text.
fn dag_circuit(
    s: &SiftedController,
    funcs: &[(u32, NodeRef)],
    new_of: &HashMap<u32, u32>,
    n_leaf: usize,
) -> Result<(usize, String), GenError> {
    let mut b = Builder::new(n_leaf as u32 + 1);
    let mut memo: HashMap<u32, u32> = HashMap::new(); // DAG node -> literal
    let mut ctl_new: HashMap<u32, u32> = HashMap::new(); // controllable literal -> literal
    let node_lit = |r: NodeRef, memo: &HashMap<u32, u32>| -> Option<u32> {
        match r {
            NodeRef::False => Some(0),
            NodeRef::True => Some(1),
            NodeRef::Node(i) => memo.get(&i).copied(),
        }
    };
    for (c_lit, root) in funcs {
        let mut stack: Vec<u32> = match root {
            NodeRef::Node(i) => vec![*i],
            _ => vec![],
        };
        while let Some(i) = stack.last().copied() {
            if memo.contains_key(&i) {
                stack.pop();
                continue;
            }
            let n = s.dag.nodes.get(i as usize).ok_or(GenError::Dag)?;
            match (node_lit(n.hi, &memo), node_lit(n.lo, &memo)) {
                (Some(hi), Some(lo)) => {
                    let spec = s
                        .lits
                        .get(n.var.index())
                        .copied()
                        .flatten()
                        .ok_or(GenError::Dag)?;
                    let sel = match (new_of.get(&spec), ctl_new.get(&spec)) {
                        (Some(l), _) | (None, Some(l)) => *l,
                        (None, None) => {
                            return Err(GenError::Layout(
                                "a controller function reads a later controllable bit".into(),
                            ))
                        }
                    };
                    let l = b.mux(sel, hi, lo);
                    memo.insert(i, l);
                    stack.pop();
                }
                (hi, lo) => {
                    for (side, r) in [(hi, n.hi), (lo, n.lo)] {
                        if let (None, NodeRef::Node(j)) = (side, r) {
                            stack.push(j);
                        }
                    }
                }
            }
        }
        let l = node_lit(*root, &memo).ok_or(GenError::Dag)?;
        ctl_new.insert(*c_lit, l);
    }
    let mut outs = Vec::new();
    for (i, x) in s.aig.inputs().iter().enumerate() {
        if s.aig.is_controllable(i) {
            outs.push(ctl_new.get(&x.lit).copied().unwrap_or(0));
        }
    }
    let mut text = String::new();
    let _ = writeln!(
        text,
        "aag {} {} 0 {} {}",
        b.next_var - 1,
        n_leaf,
        outs.len(),
        b.ands.len()
    );
    for k in 0..n_leaf {
        let _ = writeln!(text, "{}", 2 * (k + 1));
    }
    for o in &outs {
        let _ = writeln!(text, "{o}");
    }
    for (a, b0, b1) in &b.ands {
        let _ = writeln!(text, "{a} {b0} {b1}");
    }
    Ok((b.ands.len(), text))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `err = e`, `e' = c ≠ (u0 ⊕ u1)`, with the xor built as `¬(¬u0 ∧ ¬u1) ∧ ¬(u0 ∧ u1)`:
    /// the controller must copy the xor, which it builds another way.
    const XOR_GAME: &str = "aag 10 3 1 1 6\n2\n4\n6\n8 21\n8\n10 3 5\n12 4 2\n14 13 11\n\
16 15 6\n18 14 7\n20 19 17\ni0 u0\ni1 u1\ni2 controllable_c\nl0 e\no0 err\n";
    /// A controller circuit over the leaves `u0, u1, e`: output `¬(u0 ∧ ¬u1) ∧ ¬(¬u0 ∧ u1)`,
    /// the xor's complement, as a mux lowering builds it.
    const XOR_CONTROLLER: &str = "aag 6 3 0 1 3\n2\n4\n6\n12\n8 2 5\n10 3 4\n12 9 11\n";

    fn parts() -> (Aig, std::collections::HashSet<u32>, Aig, Vec<u32>) {
        let spec = synth::parse_aiger("xor.aag", XOR_GAME.as_bytes()).expect("spec");
        let circuit = synth::parse_aiger("c.aag", XOR_CONTROLLER.as_bytes()).expect("circuit");
        let control = reads_control(&spec).expect("control");
        (spec, control, circuit, vec![2, 4, 8])
    }

    /// The controller's output gate is the specification's xor gate, complemented (found
    /// exhaustively and, forced onto random patterns, confirmed by BDDs); its two inner
    /// gates compute functions the specification does not have.
    #[test]
    fn controller_gates_are_matched_to_the_specification_by_function() {
        let (spec, control, circuit, leaf) = parts();
        let want = HashMap::from([(6, 15)]);
        for exhaustive in [EXHAUSTIVE_LEAVES, 0] {
            let m = spec_matches(&spec, &control, &circuit, &leaf, exhaustive).expect("matches");
            assert_eq!(m, want, "exhaustive up to {exhaustive} leaves");
        }
    }

    /// The BDD check that confirms a candidate rejects different functions.
    #[test]
    fn the_bdd_confirmation_rejects_different_functions() {
        let (spec, _, circuit, leaf) = parts();
        let (sg, cg) = (gates_of(&spec), gates_of(&circuit));
        let mut c = Confirm::new(&sg, &circuit, &cg, &leaf);
        assert_eq!(c.equal(13, 14), Some(true));
        assert_eq!(c.equal(12, 14), Some(false));
        assert_eq!(c.equal(8, 14), Some(false));
        assert_eq!(c.equal(8, 10), Some(false));
    }
}
