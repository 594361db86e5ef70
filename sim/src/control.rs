//! Synthesized controllers in the loop: the per-axis controller (sensing = quantization
//! onto the model's grid, actuation = acceleration levels) and the mission manager.

use crate::gen::AxisSpec;
use synth::{
    encode, parse_model, synthesize, triangulate_with, Biodivine, BitRole, Budget, CompiledBdd,
    CompiledController, CompiledDag, Controller, Engine, Error, Extraction, Game, Packed, Signal,
    SynthOptions,
};

type Bdd = <Biodivine as Engine>::Bdd;

/// Errors of building controllers.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum SimError {
    /// Parsing, encoding or a resource limit in the synthesis core.
    #[error(transparent)]
    #[diagnostic(transparent)]
    Synth(#[from] Error),
    /// A generated model has no controller.
    #[error("the generated {which} model is unrealizable: {why}")]
    Unrealizable {
        /// Which model.
        which: String,
        /// The violated objective.
        why: String,
    },
    /// Writing a plot failed.
    #[error("cannot draw {path}: {message}")]
    Plot {
        /// The output file.
        path: String,
        /// What the drawing backend said.
        message: String,
    },
}

impl SimError {
    /// Process exit status for `dcs`: 1 bad input, 3 resource limit, 20 unrealizable.
    pub fn exit_code(&self) -> i32 {
        match self {
            SimError::Synth(e) => e.exit_code(),
            SimError::Unrealizable { .. } => 20,
            SimError::Plot { .. } => 1,
        }
    }
}

/// A synthesized controller with its game: names resolved to signals.
pub struct Synthesized {
    /// The symbolic game.
    pub game: Game<Biodivine>,
    /// The triangulated controller.
    pub ctl: Controller<Biodivine>,
    /// The winning region.
    pub winning: Bdd,
    /// The maximally permissive controller `K(X, U, C)`.
    pub permissive: Bdd,
    /// `ctl` compiled for fast evaluation.
    pub compiled: CompiledController,
    /// `winning` compiled.
    pub winning_compiled: CompiledBdd,
}

/// The evaluation of a controller's step function over a packed assignment: reads the
/// state and input bits, writes the controllable bits. The default is the compiled
/// software controller; other implementations (a generated C or Verilator model) plug in
/// through [`AxisController::set_evaluator`] and [`MissionController::set_evaluator`].
///
/// A controller whose state the loop keeps ([`MissionController`]) calls
/// [`Evaluator::advance`] at the end of every tick, after writing the software next state
/// into `a`: a sequential implementation (registers) clocks there and writes its register
/// state back, and a checking implementation (lockstep) compares.
pub trait Evaluator: std::fmt::Debug {
    /// A short name for reports (`bdd`, ...).
    fn name(&self) -> &str;
    /// One tick.
    fn apply(&mut self, a: &mut Packed);
    /// End of the tick: `a` holds the next state computed by the software step function;
    /// an implementation with its own registers clocks them and writes them into the state
    /// bits of `a` (the default does nothing).
    fn advance(&mut self, _a: &mut Packed) {}
    /// Go back to the initial state (sequential implementations; the default does nothing).
    fn reset(&mut self) {}
    /// True when the implementation asks the run to stop (a lockstep mismatch).
    fn halted(&self) -> bool {
        false
    }
}

/// The compiled software controller as an [`Evaluator`] (named `bdd`).
#[derive(Clone, Debug)]
pub struct SoftwareEvaluator(pub CompiledController);

impl Evaluator for SoftwareEvaluator {
    fn name(&self) -> &str {
        "bdd"
    }
    fn apply(&mut self, a: &mut Packed) {
        self.0.apply(a);
    }
}

impl std::fmt::Debug for Synthesized {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Synthesized")
            .field("game", &self.game.name)
            .finish()
    }
}

impl Synthesized {
    /// Parse, encode, synthesize and triangulate a model text ([`Extraction::Auto`]: the
    /// preferred values, or the care-set minimized controller when that has more than
    /// [`synth::MINIMIZE_ABOVE`] nodes).
    pub fn build(which: &str, text: &str) -> Result<Self, SimError> {
        let model = parse_model(&format!("<generated {which}>"), text)?;
        let game = encode::<Biodivine>(&model, Budget::unlimited())?;
        let sol = synthesize(&game, &SynthOptions::default()).map_err(Error::from)?;
        if !sol.realizable {
            let why = sol
                .counter
                .as_ref()
                .map(|c| c.violated.clone())
                .unwrap_or_else(|| "no initial state is winning".into());
            return Err(SimError::Unrealizable {
                which: which.into(),
                why,
            });
        }
        // A large controller (collab3's free manager: 207,894 nodes) is care-set minimized
        // instead (38,267 nodes); both make only allowed choices. `hdlgen --extraction auto`
        // lowers the same controller.
        let ctl = triangulate_with(&game, &sol, Extraction::Auto)?;
        let compiled = CompiledController::new(&ctl, &game.engine);
        let winning_compiled = CompiledBdd::new(&game.engine, &sol.winning);
        let permissive = sol.permissive(&game.engine).map_err(Error::from)?.clone();
        Ok(Synthesized {
            game,
            ctl,
            winning: sol.winning,
            permissive,
            compiled,
            winning_compiled,
        })
    }

    /// The signal of a model variable.
    pub fn signal(&self, name: &str) -> Option<&Signal> {
        self.game.signals.iter().find(|s| s.name == name)
    }

    fn need(&self, name: &str) -> Result<Signal, SimError> {
        self.signal(name)
            .cloned()
            .ok_or_else(|| SimError::Unrealizable {
                which: self.game.name.clone(),
                why: format!("no variable `{name}`"),
            })
    }

    /// A fresh all-false assignment over every BDD variable.
    pub fn assignment(&self) -> Vec<bool> {
        vec![false; self.game.bits.len()]
    }

    /// A fresh all-false packed assignment over every BDD variable.
    pub fn packed(&self) -> Packed {
        Packed::new(self.game.bits.len())
    }
}

/// The raw discrete state of one axis (the model's `p, v, kq, settled`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct AxisState {
    /// Position error (raw).
    pub p: i64,
    /// Velocity (raw).
    pub v: i64,
    /// The command acting in the current period.
    pub kq: i64,
    /// Arrived since the last re-target.
    pub settled: bool,
}

/// How the axis command is computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AxisMode {
    /// The synthesized BDD controller.
    Bdd,
    /// A deliberately weakened controller: full acceleration towards the reference, no
    /// braking (for tests that the violation counter counts).
    Weak,
}

/// The per-axis controller: a synthesized controller for [`AxisSpec`]'s model.
#[derive(Debug)]
pub struct AxisController {
    /// The model's numbers.
    pub spec: AxisSpec,
    syn: Synthesized,
    sig: [Signal; 7],
    eval: Box<dyn Evaluator>,
}

/// What one axis step reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AxisStep {
    /// The new command level.
    pub k: i64,
    /// The measured step left the model's error bounds (the abstraction was exceeded).
    pub miss: bool,
}

impl AxisController {
    /// Generate and synthesize the axis model.
    pub fn new(spec: AxisSpec) -> Result<Self, SimError> {
        let syn = Synthesized::build("axis", &spec.model_text())?;
        Self::from_synthesized(spec, syn)
    }

    /// The axis controller of an already synthesized [`AxisSpec::model_text`].
    pub fn from_synthesized(spec: AxisSpec, syn: Synthesized) -> Result<Self, SimError> {
        let sig = [
            syn.need("p")?,
            syn.need("v")?,
            syn.need("kq")?,
            syn.need("settled")?,
            syn.need("ev")?,
            syn.need("ep")?,
            syn.need("k")?,
        ];
        let eval = Box::new(SoftwareEvaluator(syn.compiled.clone()));
        Ok(AxisController {
            spec,
            syn,
            sig,
            eval,
        })
    }

    /// Replace the step function (the compiled software controller by default).
    pub fn set_evaluator(&mut self, eval: Box<dyn Evaluator>) {
        self.eval = eval;
    }

    /// The name of the step function in use.
    pub fn evaluator(&self) -> &str {
        self.eval.name()
    }

    /// True when the step function asks the run to stop (a lockstep mismatch).
    pub fn halted(&self) -> bool {
        self.eval.halted()
    }

    /// The synthesized controller and game.
    pub fn synthesized(&self) -> &Synthesized {
        &self.syn
    }

    /// Quantize a continuous value onto a grid of resolution `r`, clamped to `±bound`.
    pub fn quantize(x: f64, r: f64, bound: i64) -> i64 {
        let q = (x / r).round();
        if q.is_nan() {
            0
        } else {
            (q.clamp(-(bound as f64), bound as f64)) as i64
        }
    }

    fn put_state(&self, st: &AxisState, a: &mut Packed) {
        a.encode(&self.sig[0], st.p.clamp(-self.spec.pmax, self.spec.pmax));
        a.encode(&self.sig[1], st.v.clamp(-self.spec.vmax, self.spec.vmax));
        a.encode(
            &self.sig[2],
            st.kq.clamp(-self.spec.levels, self.spec.levels),
        );
        a.encode(&self.sig[3], i64::from(st.settled));
    }

    /// Whether a discrete state lies in the winning region.
    pub fn winning(&self, st: &AxisState, a: &mut Packed) -> bool {
        if st.p.abs() > self.spec.pmax || st.v.abs() > self.spec.vmax {
            return false;
        }
        self.put_state(st, a);
        self.syn.winning_compiled.eval(a)
    }

    /// Resynchronize an axis whose motion the ground stopped: the discrete state becomes
    /// the quantized measurement `err` (m) at rest with no command acting, so the next
    /// [`step`](Self::step) infers no error from the ground reaction.
    pub fn grounded(&self, st: &mut AxisState, err: f64) {
        st.p = Self::quantize(err, self.spec.rp(), self.spec.pmax);
        st.v = 0;
        st.kq = 0;
    }

    /// One control tick: from the previous discrete state `st` and the new measurements
    /// (`err` = position minus reference, `vel`, both in m), infer the model's inputs,
    /// evaluate the controller, and advance `st` to the new discrete state.
    pub fn step(
        &mut self,
        st: &mut AxisState,
        err: f64,
        vel: f64,
        mode: AxisMode,
        a: &mut Packed,
    ) -> AxisStep {
        let s = &self.spec;
        let pq = Self::quantize(err, s.rp(), s.pmax);
        let vq = Self::quantize(vel, s.rv(), s.vmax);
        let ev = vq - (st.v + st.kq);
        let ep = pq - (st.p + 2 * st.v + st.kq);
        let miss = ev.abs() > s.ev || ep.abs() > s.ep;
        let settled = st.settled || (st.p.abs() <= s.arrive && st.v.abs() <= 1 && st.kq == 0);
        let k = match mode {
            AxisMode::Bdd => {
                self.put_state(st, a);
                a.encode(&self.sig[4], ev.clamp(-s.ev, s.ev));
                a.encode(&self.sig[5], ep.clamp(-s.ep, s.ep));
                self.eval.apply(a);
                a.decode(&self.sig[6]).clamp(-s.levels, s.levels)
            }
            AxisMode::Weak => {
                if pq > s.arrive {
                    -s.levels
                } else if pq < -s.arrive {
                    s.levels
                } else {
                    0
                }
            }
        };
        *st = AxisState {
            p: pq,
            v: vq,
            kq: k,
            settled,
        };
        AxisStep { k, miss }
    }
}

/// The mission manager: the synthesized mutual-exclusion controller.
#[derive(Debug)]
pub struct MissionController {
    syn: Synthesized,
    kind: Kind,
    arr: Vec<Signal>,
    state: Vec<Signal>,
    init: Packed,
    assign: Packed,
    eval: Box<dyn Evaluator>,
    /// Roots: the safety guards, then the latch functions, then the objective targets,
    /// then the winning region.
    logic: CompiledDag,
    next: Vec<bool>,
}

#[derive(Debug)]
enum Kind {
    Free {
        pos: Vec<Signal>,
        dst: Vec<Signal>,
        load: Vec<Signal>,
    },
    Manager {
        jobs: crate::gen::Jobs,
        /// Per UAV: the bits of `job` and of `wh` (LSB first), and `mv`.
        job: Vec<Vec<Signal>>,
        wh: Vec<Vec<Signal>>,
        mv: Vec<Signal>,
    },
    Routes {
        routes: Vec<Vec<usize>>,
        /// Location index → box index, for boxes.
        boxes: Vec<Option<usize>>,
        step: Vec<Signal>,
        mv: Vec<Signal>,
    },
}

/// The mission's discrete state, as the model sees it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MissionView {
    /// Location index per UAV.
    pub pos: Vec<usize>,
    /// Reserved destination per UAV (equal to `pos` when idle).
    pub dst: Vec<usize>,
    /// Load per UAV (0 empty, `b + 1` carrying box `b`).
    pub load: Vec<usize>,
}

impl MissionController {
    /// Synthesize the free mission model text ([`crate::mission_text`]) for `n` UAVs.
    pub fn new(text: &str, n: usize) -> Result<Self, SimError> {
        Self::free(Synthesized::build("mission", text)?, n)
    }

    /// The free mission controller of an already synthesized [`crate::mission_text`].
    pub fn free(syn: Synthesized, n: usize) -> Result<Self, SimError> {
        let mut pos = Vec::new();
        let mut dst = Vec::new();
        let mut load = Vec::new();
        for i in 0..n {
            pos.push(syn.need(&format!("pos[{i}]"))?);
            dst.push(syn.need(&format!("dst[{i}]"))?);
            load.push(syn.need(&format!("load[{i}]"))?);
        }
        Self::finish(syn, Kind::Free { pos, dst, load }, n)
    }

    /// The free multi-UAV manager of an already synthesized [`crate::manager_text`] for
    /// `jobs` ([`crate::jobs`] of the same scenario) and `n` UAVs.
    pub fn manager(syn: Synthesized, jobs: crate::gen::Jobs, n: usize) -> Result<Self, SimError> {
        let bits = |name: &str, max: usize| -> Result<Vec<Signal>, SimError> {
            let w = (usize::BITS - max.leading_zeros()) as usize;
            (0..w).map(|k| syn.need(&format!("{name}[{k}]"))).collect()
        };
        let (mut job, mut wh, mut mv) = (Vec::new(), Vec::new(), Vec::new());
        for i in 0..n {
            job.push(bits(&format!("jb[{i}]"), jobs.fetch.len())?);
            wh.push(bits(&format!("wb[{i}]"), jobs.places.len() + 1)?);
            mv.push(syn.need(&format!("mv[{i}]"))?);
        }
        let kind = Kind::Manager { jobs, job, wh, mv };
        Self::finish(syn, kind, n)
    }

    /// Synthesize the route mission model ([`crate::routes_text`]); `boxes[l]` is the box
    /// at location `l`, if any.
    pub fn with_routes(
        text: &str,
        routes: Vec<Vec<usize>>,
        boxes: Vec<Option<usize>>,
    ) -> Result<Self, SimError> {
        Self::routes(Synthesized::build("mission", text)?, routes, boxes)
    }

    /// The route mission controller of an already synthesized [`crate::routes_text`].
    pub fn routes(
        syn: Synthesized,
        routes: Vec<Vec<usize>>,
        boxes: Vec<Option<usize>>,
    ) -> Result<Self, SimError> {
        let n = routes.len();
        let mut step = Vec::new();
        let mut mv = Vec::new();
        for i in 0..n {
            step.push(syn.need(&format!("s[{i}]"))?);
            mv.push(syn.need(&format!("mv[{i}]"))?);
        }
        let kind = Kind::Routes {
            routes,
            boxes,
            step,
            mv,
        };
        Self::finish(syn, kind, n)
    }

    fn finish(syn: Synthesized, kind: Kind, n: usize) -> Result<Self, SimError> {
        let mut arr = Vec::new();
        for i in 0..n {
            arr.push(syn.need(&format!("arr[{i}]"))?);
        }
        let state: Vec<Signal> = syn
            .game
            .signals
            .iter()
            .filter(|s| s.role == BitRole::State)
            .cloned()
            .collect();
        // Start in the initial state: pick one (it is unique by construction).
        let mut assign = syn.packed();
        if let Some(cube) = syn.game.engine.pick_cube(&syn.game.init) {
            for (v, b) in cube {
                assign.set(v, b);
            }
        }
        let g = &syn.game;
        let mut roots: Vec<Bdd> = g.safe.iter().map(|x| x.bdd.clone()).collect();
        roots.extend(g.latches.iter().map(|l| l.func.clone()));
        roots.extend(g.objectives.iter().map(|o| o.target.bdd.clone()));
        roots.push(syn.winning.clone());
        let logic = CompiledDag::new(&g.engine, &roots);
        let eval = Box::new(SoftwareEvaluator(syn.compiled.clone()));
        let next = vec![false; g.latches.len()];
        Ok(MissionController {
            syn,
            kind,
            arr,
            state,
            init: assign.clone(),
            assign,
            eval,
            logic,
            next,
        })
    }

    /// Replace the step function (the compiled software controller by default); the new
    /// one is reset.
    pub fn set_evaluator(&mut self, mut eval: Box<dyn Evaluator>) {
        eval.reset();
        self.eval = eval;
    }

    /// The name of the step function in use.
    pub fn evaluator(&self) -> &str {
        self.eval.name()
    }

    /// True when the step function asks the run to stop (a lockstep mismatch).
    pub fn halted(&self) -> bool {
        self.eval.halted()
    }

    /// The synthesized controller and game.
    pub fn synthesized(&self) -> &Synthesized {
        &self.syn
    }

    /// Go back to the initial state.
    pub fn reset(&mut self) {
        self.assign.clone_from(&self.init);
        self.eval.reset();
    }

    /// The current discrete state.
    pub fn view(&self) -> MissionView {
        let mut v = MissionView {
            pos: Vec::new(),
            dst: Vec::new(),
            load: Vec::new(),
        };
        self.view_into(&mut v);
        v
    }

    /// The current discrete state, written into `view` (no allocation once it has grown).
    pub fn view_into(&self, view: &mut MissionView) {
        let d = |s: &Signal| self.assign.decode(s).max(0) as usize;
        view.pos.clear();
        view.dst.clear();
        view.load.clear();
        match &self.kind {
            Kind::Free { pos, dst, load } => {
                view.pos.extend(pos.iter().map(d));
                view.dst.extend(dst.iter().map(d));
                view.load.extend(load.iter().map(d));
            }
            Kind::Manager { jobs, job, wh, mv } => {
                let num = |bits: &[Signal]| {
                    bits.iter()
                        .enumerate()
                        .map(|(k, b)| usize::from(self.assign.decode(b) != 0) << k)
                        .sum::<usize>()
                };
                for (i, ((jb, wb), m)) in job.iter().zip(wh).zip(mv).enumerate() {
                    let (j, w) = (num(jb), num(wb));
                    let job_loc = |t: &[usize]| j.checked_sub(1).and_then(|x| t.get(x)).copied();
                    let here = match w {
                        0 => i,
                        1 => job_loc(&jobs.fetch).unwrap_or(i),
                        _ => jobs.places.get(w - 2).copied().unwrap_or(i),
                    };
                    let to = if j == 0 {
                        i
                    } else if w == 1 {
                        job_loc(&jobs.end).unwrap_or(i)
                    } else {
                        job_loc(&jobs.fetch).unwrap_or(i)
                    };
                    view.pos.push(here);
                    view.dst
                        .push(if self.assign.decode(m) != 0 { to } else { here });
                    view.load.push(if w == 1 { j } else { 0 });
                }
            }
            Kind::Routes {
                routes,
                boxes,
                step,
                mv,
            } => {
                for ((r, s), m) in routes.iter().zip(step).zip(mv) {
                    let k = d(s);
                    let here = r.get(k).copied().unwrap_or(0);
                    let next = if self.assign.decode(m) != 0 {
                        r.get(k + 1).copied().unwrap_or(here)
                    } else {
                        here
                    };
                    // Carrying from a box until the following target.
                    let load = boxes
                        .get(here)
                        .copied()
                        .flatten()
                        .map(|b| b + 1)
                        .unwrap_or(0);
                    view.pos.push(here);
                    view.dst.push(next);
                    view.load.push(load);
                }
            }
        }
    }

    /// True in the goal state (every `!reachable` target holds).
    pub fn done(&self) -> bool {
        let g = &self.syn.game;
        let first = g.safe.len() + g.latches.len();
        (first..first + g.objectives.len()).all(|i| self.logic.eval(i, &self.assign))
    }

    /// Whether the current state is in the winning region.
    pub fn winning(&self) -> bool {
        let g = &self.syn.game;
        let i = g.safe.len() + g.latches.len() + g.objectives.len();
        self.logic.eval(i, &self.assign)
    }

    /// One mission tick: the plant says which UAVs arrived; the controller picks new
    /// destinations; the state advances. Returns whether every safety conjunct held.
    pub fn step(&mut self, arrived: &[bool]) -> bool {
        for (s, &b) in self.arr.iter().zip(arrived) {
            self.assign.encode(s, i64::from(b));
        }
        self.eval.apply(&mut self.assign);
        let g = &self.syn.game;
        let nsafe = g.safe.len();
        let safe = (0..nsafe).all(|i| self.logic.eval(i, &self.assign));
        for (k, b) in self.next.iter_mut().enumerate() {
            *b = self.logic.eval(nsafe + k, &self.assign);
        }
        for (l, b) in g.latches.iter().zip(&self.next) {
            self.assign.set(l.cur, *b);
        }
        self.eval.advance(&mut self.assign);
        safe
    }

    /// Names and raw values of every state variable (for messages).
    pub fn describe(&self) -> String {
        self.state
            .iter()
            .map(|s| format!("{}={}", s.name, s.show(self.assign.decode(s))))
            .collect::<Vec<_>>()
            .join(" ")
    }
}
