//! Lockstep: every implementation of one controller gets the same inputs every tick, and
//! their outputs must be bit-identical.
//!
//! * The *primary* implementation drives the loop. Combinational *lanes* are evaluated on a
//!   copy of the same assignment (state and inputs) and their controllable bits compared.
//!   When the primary is sequential, its register state after every tick is compared with
//!   the software step function of the state it started from.
//! * Sequential lanes run their own trajectory beside a software *shadow* (the compiled
//!   controller plus the compiled next-state functions, from the design's reset state): both
//!   get the loop's uncontrollable inputs every tick; controllable bits and register state
//!   must equal the shadow's, before and after the clock edge.
//!
//! The first mismatch is recorded (tick, inputs, differing bits) and halts the run.

use sim::{Evaluator, Synthesized};
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::Instant;
use synth::{BitRole, CompiledController, CompiledDag, Packed, Signal, Var};

/// One differing bit.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct BitDiff {
    /// Model variable.
    pub variable: String,
    /// Bit (0 = LSB).
    pub bit: usize,
    /// The reference's value.
    pub expected: bool,
    /// The implementation's value.
    pub got: bool,
}

/// The first mismatch of a run.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Mismatch {
    /// Control tick of the closed loop.
    pub tick: u64,
    /// `axis` or `mission`.
    pub controller: String,
    /// Which evaluation within the tick (`uav 0 axis y`, or `manager`).
    pub instance: String,
    /// The implementation that differs.
    pub implementation: String,
    /// What it was compared with.
    pub reference: String,
    /// `controls`, `controls or state` or `next state`.
    pub what: String,
    /// Every state and uncontrollable input variable with its code (as the implementations
    /// saw them).
    pub inputs: Vec<(String, i64)>,
    /// The differing bits.
    pub bits: Vec<BitDiff>,
}

impl std::fmt::Display for Mismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "lockstep mismatch at tick {} ({} controller, {}): {} {} differ from {}",
            self.tick,
            self.controller,
            self.instance,
            self.implementation,
            self.what,
            self.reference
        )?;
        let ins: Vec<String> = self
            .inputs
            .iter()
            .map(|(n, v)| format!("{n}={v}"))
            .collect();
        writeln!(f, "  inputs: {}", ins.join(" "))?;
        let bits: Vec<String> = self
            .bits
            .iter()
            .map(|b| {
                format!(
                    "{}[{}] expected {} got {}",
                    b.variable,
                    b.bit,
                    u8::from(b.expected),
                    u8::from(b.got)
                )
            })
            .collect();
        write!(f, "  differing bits: {}", bits.join(", "))
    }
}

/// What the lockstep runs of one `dcs sim` found, shared by the axis and mission lockstep.
#[derive(Clone, Debug, Default)]
pub struct Log {
    /// Mismatching evaluations (the run stops at the first one).
    pub mismatches: u64,
    /// The first mismatch.
    pub first: Option<Mismatch>,
    /// Nanoseconds spent in each implementation (timer overhead subtracted).
    pub ns: BTreeMap<String, f64>,
}

/// A shared handle on a [`Log`].
pub type SharedLog = Arc<Mutex<Log>>;

/// The software model of one synthesized controller, on packed assignments: the compiled
/// controller, the compiled next-state functions, and the variable layout. It is the
/// reference every lane is compared with.
#[derive(Clone, Debug)]
pub struct SoftwareModel {
    ctl: CompiledController,
    next: CompiledDag,
    latches: Vec<Var>,
    inputs: Vec<Var>,
    signals: Vec<Signal>,
    reset: Packed,
    tmp: Vec<bool>,
}

impl SoftwareModel {
    /// The model of `syn`; the reset state is `hdl_gen::pick_reset`'s (the sequential
    /// designs' reset), else all-false.
    pub fn new(syn: &Synthesized) -> Self {
        let g = &syn.game;
        let roots: Vec<_> = g.latches.iter().map(|l| l.func.clone()).collect();
        let mut reset = syn.packed();
        if let Some(r) = hdl_gen::pick_reset(g, Some(&syn.winning)) {
            for (v, b) in r {
                reset.set(v, b);
            }
        }
        SoftwareModel {
            ctl: syn.compiled.clone(),
            next: CompiledDag::new(&g.engine, &roots),
            latches: g.latches.iter().map(|l| l.cur).collect(),
            inputs: g.inputs.clone(),
            signals: g.signals.clone(),
            reset,
            tmp: vec![false; g.latches.len()],
        }
    }

    /// The reset state as a full assignment.
    pub fn reset_state(&self) -> &Packed {
        &self.reset
    }

    /// The model-level variables.
    pub fn signals(&self) -> &[Signal] {
        &self.signals
    }

    /// Write the controllable bits of `a`.
    pub fn control(&self, a: &mut Packed) {
        self.ctl.apply(a);
    }

    /// Replace the state bits of `a` by the next state (after [`SoftwareModel::control`]).
    pub fn step(&mut self, a: &mut Packed) {
        for (k, b) in self.tmp.iter_mut().enumerate() {
            *b = self.next.eval(k, a);
        }
        for (v, b) in self.latches.iter().zip(&self.tmp) {
            a.set(*v, *b);
        }
    }

    /// The differing bits between `want` and `got`: controllable bits, and state bits when
    /// `state`.
    pub fn diff(&self, state: bool, want: &Packed, got: &Packed) -> Vec<BitDiff> {
        let mut out = Vec::new();
        for s in &self.signals {
            let take = match s.role {
                BitRole::Control => true,
                BitRole::State => state,
                _ => false,
            };
            if !take {
                continue;
            }
            for (i, v) in s.bits.iter().enumerate() {
                let (w, g) = (want.get(*v), got.get(*v));
                if w != g {
                    out.push(BitDiff {
                        variable: s.name.clone(),
                        bit: i,
                        expected: w,
                        got: g,
                    });
                }
            }
        }
        out
    }

    /// Every state and uncontrollable input variable with its code in `a`.
    pub fn inputs_of(&self, a: &Packed) -> Vec<(String, i64)> {
        self.signals
            .iter()
            .filter(|s| s.role != BitRole::Control)
            .map(|s| (s.name.clone(), a.decode(s)))
            .collect()
    }
}

/// The implementations a [`Lockstep`] runs.
#[derive(Debug)]
pub struct Lanes {
    /// Drives the loop.
    pub primary: Box<dyn Evaluator>,
    /// The primary keeps its own register state (a seq design driving the manager).
    pub primary_seq: bool,
    /// Combinational lanes, evaluated on what the primary saw.
    pub comb: Vec<Box<dyn Evaluator>>,
    /// Sequential lanes, each beside the software shadow.
    pub seq: Vec<Box<dyn Evaluator>>,
}

#[derive(Debug)]
struct Lane {
    imp: Box<dyn Evaluator>,
    name: String,
    ns: f64,
}

impl Lane {
    fn new(imp: Box<dyn Evaluator>) -> Self {
        Lane {
            name: imp.name().to_string(),
            imp,
            ns: 0.0,
        }
    }
}

/// The lockstep of one controller (see the module documentation); an [`Evaluator`] itself,
/// so it goes into the loop in place of the primary.
#[derive(Debug)]
pub struct Lockstep {
    controller: String,
    per_tick: u64,
    model: SoftwareModel,
    primary: Lane,
    primary_seq: bool,
    comb: Vec<Lane>,
    seq: Vec<Lane>,
    shadow: Packed,
    seen: Packed,
    scratch: Packed,
    expect_next: Packed,
    calls: u64,
    overhead_ns: f64,
    halted: bool,
    log: SharedLog,
}

/// The cost of one `Instant` pair, to subtract from every timed call.
fn timer_overhead() -> f64 {
    let mut best = f64::MAX;
    for _ in 0..5 {
        let t = Instant::now();
        let mut acc = 0u128;
        for _ in 0..1000 {
            let s = Instant::now();
            acc += s.elapsed().as_nanos();
        }
        std::hint::black_box(acc);
        best = best.min(t.elapsed().as_nanos() as f64 / 1000.0);
    }
    best
}

impl Lockstep {
    /// A lockstep of `lanes` for the controller `syn`. `controller` names it in reports
    /// (`axis` or `mission`), `per_tick` is the number of evaluations per loop tick (3 per
    /// UAV for the axis controller, 1 for the manager).
    pub fn new(
        controller: &str,
        syn: &Synthesized,
        per_tick: u64,
        lanes: Lanes,
        log: SharedLog,
    ) -> Self {
        let model = SoftwareModel::new(syn);
        let reset = model.reset_state().clone();
        Lockstep {
            controller: controller.to_string(),
            per_tick: per_tick.max(1),
            model,
            primary: Lane::new(lanes.primary),
            primary_seq: lanes.primary_seq,
            comb: lanes.comb.into_iter().map(Lane::new).collect(),
            seq: lanes.seq.into_iter().map(Lane::new).collect(),
            shadow: reset.clone(),
            seen: reset.clone(),
            scratch: reset.clone(),
            expect_next: reset,
            calls: 0,
            overhead_ns: timer_overhead(),
            halted: false,
            log,
        }
    }

    fn instance(&self) -> String {
        if self.controller == "axis" {
            let k = self.calls % self.per_tick;
            format!("uav {} axis {}", k / 3, ["x", "y", "z"][(k % 3) as usize])
        } else {
            "manager".into()
        }
    }

    fn record(
        &mut self,
        who: &str,
        reference: &str,
        what: &str,
        seen: &Packed,
        bits: Vec<BitDiff>,
    ) {
        let m = Mismatch {
            tick: self.calls / self.per_tick,
            controller: self.controller.clone(),
            instance: self.instance(),
            implementation: who.to_string(),
            reference: reference.to_string(),
            what: what.to_string(),
            inputs: self.model.inputs_of(seen),
            bits,
        };
        self.halted = true;
        if let Ok(mut log) = self.log.lock() {
            log.mismatches += 1;
            if log.first.is_none() {
                log.first = Some(m);
            }
        }
    }

    fn flush_times(&mut self) {
        if let Ok(mut log) = self.log.lock() {
            for l in std::iter::once(&mut self.primary)
                .chain(self.comb.iter_mut())
                .chain(self.seq.iter_mut())
            {
                *log.ns.entry(l.name.clone()).or_default() += l.ns;
                l.ns = 0.0;
            }
        }
    }

    /// Every combinational lane on what the primary saw (`self.seen`), against `out`.
    fn check_comb(&mut self, out: &Packed) {
        let oh = self.overhead_ns;
        for k in 0..self.comb.len() {
            self.scratch.clone_from(&self.seen);
            let t = Instant::now();
            self.comb[k].imp.apply(&mut self.scratch);
            self.comb[k].ns += (t.elapsed().as_nanos() as f64 - oh).max(0.0);
            let d = self.model.diff(false, out, &self.scratch);
            if !d.is_empty() {
                let (who, reference) = (self.comb[k].name.clone(), self.primary.name.clone());
                let seen = self.seen.clone();
                self.record(&who, &reference, "controls", &seen, d);
                return;
            }
        }
    }

    /// Every sequential lane one tick beside the shadow, on the loop's inputs.
    fn check_seq(&mut self) {
        let oh = self.overhead_ns;
        for &v in &self.model.inputs {
            self.shadow.set(v, self.seen.get(v));
        }
        self.model.control(&mut self.shadow);
        let shadow_before = self.shadow.clone();
        self.model.step(&mut self.shadow);
        for k in 0..self.seq.len() {
            // Before the edge: the lane's controls and registers equal the shadow's.
            self.scratch.clone_from(&shadow_before);
            let t = Instant::now();
            self.seq[k].imp.apply(&mut self.scratch);
            self.seq[k].ns += (t.elapsed().as_nanos() as f64 - oh).max(0.0);
            let d = self.model.diff(true, &shadow_before, &self.scratch);
            if !d.is_empty() {
                let who = self.seq[k].name.clone();
                self.record(
                    &who,
                    "bdd (software model)",
                    "controls or state",
                    &shadow_before,
                    d,
                );
                return;
            }
            // After the edge: the registers equal the software next state.
            self.expect_next.clone_from(&self.shadow);
            let t = Instant::now();
            self.seq[k].imp.advance(&mut self.scratch);
            self.seq[k].ns += (t.elapsed().as_nanos() as f64 - oh).max(0.0);
            let d = self.model.diff(true, &self.expect_next, &self.scratch);
            let d: Vec<BitDiff> = d
                .into_iter()
                .filter(|b| self.is_state(&b.variable))
                .collect();
            if !d.is_empty() {
                let who = self.seq[k].name.clone();
                self.record(
                    &who,
                    "bdd (software model)",
                    "next state",
                    &shadow_before,
                    d,
                );
                return;
            }
        }
    }

    fn is_state(&self, name: &str) -> bool {
        self.model
            .signals
            .iter()
            .any(|s| s.name == name && s.role == BitRole::State)
    }
}

impl Evaluator for Lockstep {
    fn name(&self) -> &str {
        &self.primary.name
    }

    fn reset(&mut self) {
        self.primary.imp.reset();
        for l in self.comb.iter_mut().chain(self.seq.iter_mut()) {
            l.imp.reset();
        }
        self.shadow.clone_from(self.model.reset_state());
        self.calls = 0;
        self.halted = false;
    }

    fn apply(&mut self, a: &mut Packed) {
        let oh = self.overhead_ns;
        self.seen.clone_from(a);
        let t = Instant::now();
        self.primary.imp.apply(a);
        self.primary.ns += (t.elapsed().as_nanos() as f64 - oh).max(0.0);
        if !self.halted {
            if self.primary_seq {
                // What the primary saw: the loop's inputs and its own register state.
                for &v in &self.model.latches {
                    self.seen.set(v, a.get(v));
                }
            }
            let out = a.clone();
            self.check_comb(&out);
            if !self.seq.is_empty() && !self.halted {
                self.check_seq();
            }
        }
        self.calls += 1;
        if self.calls % self.per_tick == 0 {
            self.flush_times();
        }
    }

    fn advance(&mut self, a: &mut Packed) {
        // `a` holds the software next state of what the primary saw.
        let want = a.clone();
        let t = Instant::now();
        self.primary.imp.advance(a);
        self.primary.ns += (t.elapsed().as_nanos() as f64 - self.overhead_ns).max(0.0);
        if self.primary_seq && !self.halted {
            let d = self.model.diff(true, &want, a);
            let d: Vec<BitDiff> = d
                .into_iter()
                .filter(|b| self.is_state(&b.variable))
                .collect();
            if !d.is_empty() {
                self.calls = self.calls.saturating_sub(1);
                let who = self.primary.name.clone();
                let seen = self.seen.clone();
                self.record(&who, "bdd (software step function)", "next state", &seen, d);
                self.calls += 1;
            }
        }
        self.flush_times();
    }

    fn halted(&self) -> bool {
        self.halted
    }
}
