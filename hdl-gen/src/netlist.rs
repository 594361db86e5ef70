//! The netlist IR: ports named after model variables, one 2:1 mux per BDD node (shared by
//! every output), the controller outputs in triangulation order and, for `seq`, the state
//! registers with their next-state nets and reset values.

use crate::GenError;
use serde::Serialize;
use synth::{BitRole, Controller, Dag, Engine, Game, NodeRef, Var, View};

/// Combinational controller or the whole controlled program.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Style {
    /// The controller function alone: state bits and uncontrollable inputs in, controllable
    /// bits out.
    Comb,
    /// State registers (synchronous reset to the initial state, tick-enable), next-state
    /// logic and the controller: one model tick per enabled clock cycle.
    Seq,
}

impl Style {
    /// `comb` or `seq`.
    pub fn as_str(self) -> &'static str {
        match self {
            Style::Comb => "comb",
            Style::Seq => "seq",
        }
    }
}

/// What a port carries.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PortRole {
    /// A state variable (an input in `comb`, a register shown as an output in `seq`).
    State,
    /// An uncontrollable input.
    Input,
    /// A controllable variable: a controller output.
    Control,
}

/// A model variable as a bit-vector port (bit 0 is the least significant bit of the code).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Port {
    /// The model's name of the variable.
    pub name: String,
    /// Its role.
    pub role: PortRole,
    /// Number of bits.
    pub width: usize,
    /// Value = `offset + unsigned(code)`.
    pub offset: i64,
    /// Largest raw value.
    pub max: i64,
    /// How the model shows a raw value.
    pub view: View,
    /// Index of the variable in the game's signal list.
    pub signal: usize,
    /// The BDD variable of each bit, LSB first.
    #[serde(skip)]
    pub vars: Vec<Var>,
}

/// One bit of a port.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub struct BitRef {
    /// Index into [`Netlist::ports`].
    pub port: usize,
    /// Bit index, 0 = LSB.
    pub bit: usize,
}

/// A signal in the netlist.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Net {
    /// A constant.
    Const(bool),
    /// A port bit (a state register bit in `seq`; a controller output bit reads the
    /// controller's value).
    Bit(BitRef),
    /// The output of [`Netlist::muxes`]`[i]`.
    Mux(usize),
}

/// A 2:1 multiplexer: `sel ? hi : lo` (one BDD node).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub struct Mux {
    /// The decision bit.
    pub sel: BitRef,
    /// Value when `sel` is 0.
    pub lo: Net,
    /// Value when `sel` is 1.
    pub hi: Net,
}

/// A bit driven by a net: a controller output or a next-state value.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub struct Assign {
    /// The driven bit.
    pub bit: BitRef,
    /// Its value.
    pub net: Net,
    /// How many muxes (a prefix of [`Netlist::muxes`]) must be evaluated before this bit can
    /// be (for sequential software targets).
    pub after: usize,
}

/// A lowered design.
#[derive(Clone, Debug)]
pub struct Netlist {
    /// The model's name.
    pub model: String,
    /// Comb or seq.
    pub style: Style,
    /// State ports, then input ports, then control ports, each in model order.
    pub ports: Vec<Port>,
    /// Muxes in evaluation order (every operand comes earlier, or is a controller bit whose
    /// [`Assign::after`] is at most the mux's index).
    pub muxes: Vec<Mux>,
    /// Controller outputs `c_i`, in triangulation order.
    pub controls: Vec<Assign>,
    /// Next-state values of every state bit (`seq` only; empty for `comb`).
    pub next: Vec<Assign>,
    /// Reset value of every state bit (`seq`; the chosen initial state, per state port, LSB
    /// first).
    pub reset: Vec<Vec<bool>>,
    /// Extra named roots lowered with the design (`assume`, `safe` for the AIGER target).
    pub extra: Vec<(String, Net)>,
    /// `comb` only: the controllable outputs are registered (one flip-flop per bit, clocked by
    /// `dcs_clk`, no reset), so they show the controller's choice for the inputs of the
    /// previous rising edge (one cycle of latency). The HDL targets honour it; C and Rust have
    /// no clock and ignore it.
    pub registered: bool,
}

/// One step of evaluating a netlist in order: a controller bit becomes available, or a mux
/// (with its index) is computed.
#[derive(Copy, Clone, Debug)]
pub enum Step<'a> {
    /// Controller output `c_i` (all the muxes it reads come earlier).
    Control(&'a Assign),
    /// Mux number `i`.
    Mux(usize, &'a Mux),
}

impl Netlist {
    /// Controller bits and muxes interleaved in a valid evaluation order (each controller bit
    /// right after the mux its [`Assign::after`] names), for backends that emit
    /// straight-line code.
    pub fn schedule(&self) -> Vec<Step<'_>> {
        let mut steps = Vec::with_capacity(self.muxes.len() + self.controls.len());
        let mut ci = 0;
        for i in 0..=self.muxes.len() {
            while let Some(a) = self.controls.get(ci).filter(|a| a.after <= i) {
                steps.push(Step::Control(a));
                ci += 1;
            }
            if let Some(m) = self.muxes.get(i) {
                steps.push(Step::Mux(i, m));
            }
        }
        steps
    }

    /// The logic depth in muxes: the longest chain of muxes from a port bit (a state register
    /// or an input) to a controller output or a next-state value, passing through
    /// controller bits that muxes read.
    pub fn depth(&self) -> usize {
        let mut ctl: std::collections::HashMap<BitRef, usize> = std::collections::HashMap::new();
        let mut mux = vec![0usize; self.muxes.len()];
        let of = |n: Net, mux: &[usize]| match n {
            Net::Mux(i) => mux.get(i).copied().unwrap_or(0),
            Net::Const(_) | Net::Bit(_) => 0,
        };
        let mut deepest = 0;
        for step in self.schedule() {
            match step {
                Step::Control(a) => {
                    let d = match a.net {
                        Net::Bit(b) => ctl.get(&b).copied().unwrap_or(0),
                        n => of(n, &mux),
                    };
                    ctl.insert(a.bit, d);
                    deepest = deepest.max(d);
                }
                Step::Mux(i, m) => {
                    let operand = |n: Net| match n {
                        Net::Bit(b) => ctl.get(&b).copied().unwrap_or(0),
                        n => of(n, &mux),
                    };
                    let d = 1 + ctl
                        .get(&m.sel)
                        .copied()
                        .unwrap_or(0)
                        .max(operand(m.lo))
                        .max(operand(m.hi));
                    if let Some(slot) = mux.get_mut(i) {
                        *slot = d;
                    }
                }
            }
        }
        for a in &self.next {
            let d = match a.net {
                Net::Bit(b) => ctl.get(&b).copied().unwrap_or(0),
                n => of(n, &mux),
            };
            deepest = deepest.max(d);
        }
        deepest
    }

    /// Ports of one role, with their indices.
    pub fn ports_of(&self, role: PortRole) -> impl Iterator<Item = (usize, &Port)> {
        self.ports
            .iter()
            .enumerate()
            .filter(move |(_, p)| p.role == role)
    }

    /// Total bits of the ports of one role.
    pub fn bits_of(&self, role: PortRole) -> usize {
        self.ports_of(role).map(|(_, p)| p.width).sum()
    }

    /// The bits read by some mux or assignment (for lint waivers of unused inputs).
    pub fn used_bits(&self) -> std::collections::HashSet<BitRef> {
        let mut used = std::collections::HashSet::new();
        let mut net = |n: &Net| {
            if let Net::Bit(b) = n {
                used.insert(*b);
            }
        };
        for m in &self.muxes {
            net(&m.lo);
            net(&m.hi);
        }
        for a in self.controls.iter().chain(&self.next) {
            net(&a.net);
        }
        for (_, n) in &self.extra {
            net(n);
        }
        for m in &self.muxes {
            used.insert(m.sel);
        }
        used
    }
}

/// The smallest initial state inside `preferred` (the winning region) when there is one,
/// else the smallest initial state: state bits are fixed greedily to 0 in port order (LSB
/// first within a variable) while a state remains. `None` when there is no initial state.
pub fn pick_reset<E: Engine>(
    game: &Game<E>,
    preferred: Option<&E::Bdd>,
) -> Option<Vec<(Var, bool)>> {
    let e = &game.engine;
    let mut set = game.init.clone();
    if let Some(w) = preferred {
        if let Ok(both) = e.and(&set, w) {
            if !e.is_const(&both, false) {
                set = both;
            }
        }
    }
    if e.is_const(&set, false) {
        return None;
    }
    let mut out = Vec::new();
    for s in game.signals.iter().filter(|s| s.role == BitRole::State) {
        for v in &s.bits {
            let zero = e.restrict(&set, &[(*v, false)]);
            if e.is_const(&zero, false) {
                set = e.restrict(&set, &[(*v, true)]);
                out.push((*v, true));
            } else {
                set = zero;
                out.push((*v, false));
            }
        }
    }
    Some(out)
}

/// Which variable order the mux network follows (`hdlgen --mux-order`). Every order lowers
/// the same functions; only the number and arrangement of muxes differ.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum MuxOrder {
    /// The order sifting finds for the lowered functions alone ([`synth::Dag::sifted`]):
    /// usually far fewer muxes than the synthesis engine's order (which also had to keep
    /// the transition relation and the fixpoints small).
    #[default]
    Sifted,
    /// The synthesis engine's order, as the controller came out of triangulation.
    Model,
}

/// How the controller functions are lowered (`hdlgen --lowering`; the default is
/// [`Lowering::Direct`], the shallowest on the FPGA, see docs/hdlgen.md).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum Lowering {
    /// The triangulated functions as they are: `c_i = f_i(X, U, c_<i)`, so a mux of `c_i`
    /// may select on an earlier controller bit (a chain through the controller bits).
    Chained,
    /// Every earlier controller bit is substituted into the later ones
    /// ([`Engine::compose`]): `c_i = g_i(X, U)`, no mux selects on a controller bit.
    Flat,
    /// [`Lowering::Flat`], and for [`Style::Seq`] the flattened controller is also
    /// substituted into the next-state functions: `x_i' = t_i(X, U, g(X, U))` is lowered as
    /// one function of the state and input bits, so the register-to-register loop does not
    /// pass through the controller outputs ([`compose_next`]).
    #[default]
    Direct,
}

/// The flattened controller: `g_i = f_i[c_j := g_j for j < i]` in triangulation order, so
/// every function depends only on state and input bits. It computes the same values as the
/// sequential evaluation of the triangulated controller on every state and input.
pub fn flatten<E: Engine>(game: &Game<E>, ctl: &Controller<E>) -> Result<Controller<E>, GenError> {
    let e = &game.engine;
    let mut done: Vec<(Var, E::Bdd)> = Vec::with_capacity(ctl.funcs.len());
    for (v, f) in &ctl.funcs {
        let g = if done.is_empty() {
            f.clone()
        } else {
            e.compose(f, &done)?
        };
        done.push((*v, g));
    }
    Ok(Controller { funcs: done })
}

/// The next-state functions with the (flattened) controller substituted for the controllable
/// bits: `x_i' = t_i[c := g]`, functions of the state and input bits alone, in latch order.
pub fn compose_next<E: Engine>(
    game: &Game<E>,
    flat: &Controller<E>,
) -> Result<Vec<E::Bdd>, GenError> {
    let e = &game.engine;
    game.latches
        .iter()
        .map(|l| Ok(e.compose(&l.func, &flat.funcs)?))
        .collect()
}

/// Lower a game and its controller. `extra` roots (over state, input and control bits) are
/// lowered into the same shared mux network.
pub fn lower<E: Engine>(
    game: &Game<E>,
    ctl: &Controller<E>,
    style: Style,
    reset: &[(Var, bool)],
    extra: &[(String, E::Bdd)],
) -> Result<Netlist, GenError> {
    lower_with(game, ctl, style, reset, extra, None, MuxOrder::Model)
}

/// [`lower`] with the next-state functions given (`next`, in latch order, e.g. from
/// [`compose_next`]) instead of the game's own; `None` uses the game's. `order` chooses the
/// variable order of the mux network.
pub fn lower_with<E: Engine>(
    game: &Game<E>,
    ctl: &Controller<E>,
    style: Style,
    reset: &[(Var, bool)],
    extra: &[(String, E::Bdd)],
    next: Option<&[E::Bdd]>,
    order: MuxOrder,
) -> Result<Netlist, GenError> {
    if let Some(n) = next {
        if n.len() != game.latches.len() {
            return Err(GenError::Layout(format!(
                "{} next-state functions for {} latches",
                n.len(),
                game.latches.len()
            )));
        }
    }
    let nvars = game.bits.len();
    let mut ports: Vec<Port> = Vec::new();
    let mut where_: Vec<Option<BitRef>> = vec![None; nvars];
    for (role, prole) in [
        (BitRole::State, PortRole::State),
        (BitRole::Input, PortRole::Input),
        (BitRole::Control, PortRole::Control),
    ] {
        for (si, s) in game
            .signals
            .iter()
            .enumerate()
            .filter(|(_, s)| s.role == role)
        {
            let port = ports.len();
            for (bit, v) in s.bits.iter().enumerate() {
                let slot = where_
                    .get_mut(v.index())
                    .ok_or_else(|| GenError::Layout(format!("variable {} out of range", v.0)))?;
                *slot = Some(BitRef { port, bit });
            }
            ports.push(Port {
                name: s.name.clone(),
                role: prole,
                width: s.bits.len(),
                offset: s.offset,
                max: s.max,
                view: s.view.clone(),
                signal: si,
                vars: s.bits.clone(),
            });
        }
    }
    let bit_of = |v: Var| -> Result<BitRef, GenError> {
        where_.get(v.index()).copied().flatten().ok_or_else(|| {
            GenError::Layout(format!(
                "BDD variable {} (`{}`) belongs to no model variable",
                v.0,
                game.bits.get(v.index()).map_or("?", |b| b.name.as_str())
            ))
        })
    };

    // Roots: controller functions in order, then next-state functions, then extras.
    let mut roots: Vec<E::Bdd> = ctl.funcs.iter().map(|(_, f)| f.clone()).collect();
    if style == Style::Seq {
        match next {
            Some(n) => roots.extend(n.iter().cloned()),
            None => roots.extend(game.latches.iter().map(|l| l.func.clone())),
        }
    }
    roots.extend(extra.iter().map(|(_, b)| b.clone()));
    let mut dag: Dag = game.engine.to_dag(&roots);
    if order == MuxOrder::Sifted {
        dag = dag.sifted(*game.engine.budget())?;
    }

    // Emit the nodes reachable from each root in turn (DAG order is children first), so
    // that a mux reading controller bit c_j comes after c_j's own cone.
    let mut mux_of: Vec<Option<usize>> = vec![None; dag.nodes.len()];
    let mut muxes: Vec<Mux> = Vec::new();
    let mut emit_root = |root: NodeRef, muxes: &mut Vec<Mux>| -> Result<Net, GenError> {
        let mut reach: Vec<usize> = Vec::new();
        let mut stack: Vec<NodeRef> = vec![root];
        let mut seen = std::collections::HashSet::new();
        while let Some(r) = stack.pop() {
            if let NodeRef::Node(i) = r {
                let i = i as usize;
                if mux_of.get(i).copied().flatten().is_some() || !seen.insert(i) {
                    continue;
                }
                reach.push(i);
                let n = dag.nodes.get(i).ok_or(GenError::Dag)?;
                stack.push(n.lo);
                stack.push(n.hi);
            }
        }
        reach.sort_unstable();
        let net = |r: NodeRef, mux_of: &[Option<usize>]| -> Result<Net, GenError> {
            Ok(match r {
                NodeRef::False => Net::Const(false),
                NodeRef::True => Net::Const(true),
                NodeRef::Node(i) => Net::Mux(
                    mux_of
                        .get(i as usize)
                        .copied()
                        .flatten()
                        .ok_or(GenError::Dag)?,
                ),
            })
        };
        for i in reach {
            let n = dag.nodes.get(i).ok_or(GenError::Dag)?;
            let m = Mux {
                sel: bit_of(n.var)?,
                lo: net(n.lo, &mux_of)?,
                hi: net(n.hi, &mux_of)?,
            };
            mux_of[i] = Some(muxes.len());
            muxes.push(m);
        }
        net(root, &mux_of)
    };

    let mut k = 0;
    let mut controls = Vec::new();
    for (v, _) in &ctl.funcs {
        let root = *dag.roots.get(k).ok_or(GenError::Dag)?;
        k += 1;
        let net = emit_root(root, &mut muxes)?;
        controls.push(Assign {
            bit: bit_of(*v)?,
            net,
            after: muxes.len(),
        });
    }
    let mut next = Vec::new();
    if style == Style::Seq {
        for l in &game.latches {
            let root = *dag.roots.get(k).ok_or(GenError::Dag)?;
            k += 1;
            let net = emit_root(root, &mut muxes)?;
            next.push(Assign {
                bit: bit_of(l.cur)?,
                net,
                after: muxes.len(),
            });
        }
    }
    let mut extras = Vec::new();
    for (name, _) in extra {
        let root = *dag.roots.get(k).ok_or(GenError::Dag)?;
        k += 1;
        extras.push((name.clone(), emit_root(root, &mut muxes)?));
    }
    // Controller outputs read by muxes must be computed first: check the order invariant.
    for (i, m) in muxes.iter().enumerate() {
        if let Some(a) = controls.iter().find(|a| a.bit == m.sel) {
            if a.after > i {
                return Err(GenError::Layout(format!(
                    "controller bit `{}` is read before it is computed",
                    ports[m.sel.port].name
                )));
            }
        }
    }
    let mut reset_bits: Vec<Vec<bool>> = Vec::new();
    if style == Style::Seq {
        for p in ports.iter().filter(|p| p.role == PortRole::State) {
            reset_bits.push(
                p.vars
                    .iter()
                    .map(|v| reset.iter().any(|(r, b)| r == v && *b))
                    .collect(),
            );
        }
    }
    Ok(Netlist {
        model: game.name.clone(),
        style,
        ports,
        muxes,
        controls,
        next,
        reset: reset_bits,
        extra: extras,
        registered: false,
    })
}
