//! Loading `hdlgen`'s MODEL argument: a `.ctrln` model or an AIGER game (synthesized here), or
//! a controller file written by `dcs synth -o`.

use crate::GenError;
use std::collections::HashMap;
use std::path::Path;
use std::time::Duration;
use synth::{
    load_input, synthesize, transfer, triangulate_with, Aig, Biodivine, BitRole, Budget,
    Controller, ControllerCare, Dag, Engine, Exhausted, Extraction, Game, NodeRef, Origin,
    Preimage, Sifting, SynthOptions, Var,
};

/// Resource limits for synthesis.
#[derive(Clone, Debug)]
pub struct Limits {
    /// Largest BDD any single operation may build.
    pub max_nodes: usize,
    /// Time budget in seconds.
    pub timeout: Option<f64>,
    /// Solve independent sub-games separately ([`SynthOptions::decompose`], on by default).
    pub decompose: bool,
    /// Where the controller follows the triangulation rule (`--controller-care`):
    /// everywhere, or only on the closed loop's reachable states
    /// ([`synth::confine_to_reachable`]).
    pub care: ControllerCare,
    /// How free controllable bits are chosen (`--extraction`); `None`: the input's own
    /// rule ([`Origin::extraction`]: preferred values for models, care-set minimized for
    /// AIGER games).
    pub extraction: Option<Extraction>,
}

impl Limits {
    /// The extraction for an input of this origin: `--extraction`, or the origin's rule.
    pub fn extraction(&self, origin: &Origin) -> Extraction {
        self.extraction.unwrap_or_else(|| origin.extraction())
    }
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_nodes: 20_000_000,
            timeout: None,
            decompose: true,
            care: ControllerCare::Total,
            extraction: None,
        }
    }
}

/// `--controller-care` on `hdlgen` and `dcs`: [`ControllerCare`].
#[derive(clap::ValueEnum, Copy, Clone, Debug, Default, PartialEq, Eq)]
pub enum CareChoice {
    /// Every state and input (the documented total controller).
    #[default]
    Total,
    /// Only the states the closed loop reaches from the initial states.
    Reachable,
}

/// `--extraction` on `hdlgen` and `dcs`: [`Extraction`].
#[derive(clap::ValueEnum, Copy, Clone, Debug, PartialEq, Eq)]
pub enum ExtractionChoice {
    /// The preferred value wherever the game allows it (the default for `.ctrln` models).
    Preferred,
    /// Care-set minimized: a bit is forced only where one value alone is allowed (the
    /// default for AIGER games; the smallest circuits).
    Minimal,
    /// Preferred, unless that controller has more than `synth::MINIMIZE_ABOVE` BDD nodes:
    /// then minimal (the controllers `dcs sim` flies and the cosimulation harness builds).
    Auto,
    /// Preferred values on the permissive controller projected onto the predicted state:
    /// each control bit reads the next values of the non-latch state bits and the latches
    /// (`kq := k`), the form a block-RAM table needs (`synth::lookahead`); an error for a
    /// model without latched controls.
    Lookahead,
}

impl From<ExtractionChoice> for Extraction {
    fn from(c: ExtractionChoice) -> Self {
        match c {
            ExtractionChoice::Preferred => Extraction::Preferred,
            ExtractionChoice::Minimal => Extraction::Minimal,
            ExtractionChoice::Auto => Extraction::Auto,
            ExtractionChoice::Lookahead => Extraction::Lookahead,
        }
    }
}

impl From<CareChoice> for ControllerCare {
    fn from(c: CareChoice) -> Self {
        match c {
            CareChoice::Total => ControllerCare::Total,
            CareChoice::Reachable => ControllerCare::Reachable,
        }
    }
}

/// A game with its triangulated controller, ready to lower.
pub struct Design {
    /// The game (on the biodivine engine).
    pub game: Game<Biodivine>,
    /// The controller.
    pub controller: Controller<Biodivine>,
    /// The winning region (the reset state is picked inside it).
    pub winning: <Biodivine as Engine>::Bdd,
    /// The AIGER circuit, when the model was an AIGER game.
    pub aig: Option<Aig>,
    /// The file it came from.
    pub path: String,
}

/// An AIGER game's controller as triangulated in the sifting engine's order, for the AIGER
/// target ([`crate::syntcomp_sifted`]).
pub struct SiftedController {
    /// The game's circuit.
    pub aig: Aig,
    /// The controller functions as one DAG (the sifting engine's export).
    pub dag: Dag,
    /// The AIGER literal (input, controllable input or latch) of each DAG variable, by
    /// variable index; `None` for next-state variables.
    pub lits: Vec<Option<u32>>,
    /// One root per controllable input, in triangulation order (a function reads only
    /// earlier ones): the input's AIGER literal and its function's root.
    pub funcs: Vec<(u32, NodeRef)>,
    /// The same functions flattened (earlier controllable bits substituted into later
    /// ones, so each reads inputs and latches only), in the same DAG; `None` when that did
    /// not fit the budget.
    pub flat: Option<Vec<(u32, NodeRef)>>,
    /// The file it came from.
    pub path: String,
}

/// For an AIGER game: solve and triangulate under the sifting engine and export the
/// controller as it is, without moving it into biodivine. `Ok(None)` for other inputs, and
/// for games whose symbols do not name every input and latch uniquely.
pub fn load_sifted(path: &Path, limits: &Limits) -> Result<Option<SiftedController>, GenError> {
    let name = path.display().to_string();
    let budget = Budget::new(
        Some(limits.max_nodes),
        limits.timeout.map(Duration::from_secs_f64),
    );
    let input = load_input::<Sifting>(path, budget)?;
    let extraction = limits.extraction(&input.origin);
    let Origin::Aiger(aig) = input.origin else {
        return Ok(None);
    };
    let aig = *aig;
    if !aig.constraints().is_empty() || aig.outputs().len() != 1 || !aig.bad().is_empty() {
        // Constraints are folded into the error output: the folded form (`load`).
        return Ok(None);
    }
    let game = input.game;
    let opts = SynthOptions {
        decompose: limits.decompose,
        preimage: Preimage::Substituted,
        ..SynthOptions::default()
    };
    let sol = synthesize(&game, &opts)?;
    if !sol.realizable {
        return Err(GenError::Unrealizable(name));
    }
    let ctl = limits.care.apply(
        &game,
        triangulate_with(&game, &sol, extraction)?,
        &sol.winning,
    )?;
    // AIGER literal of each symbol; a repeated symbol makes the mapping ambiguous.
    let mut by_name: HashMap<String, u32> = HashMap::new();
    let mut unique = true;
    for (i, x) in aig.inputs().iter().enumerate() {
        unique &= by_name.insert(aig.input_name(i), x.lit).is_none();
    }
    for (l, x) in aig.latches().iter().enumerate() {
        unique &= by_name.insert(aig.latch_name(l), x.lit).is_none();
    }
    if !unique {
        return Ok(None);
    }
    let lits: Vec<Option<u32>> = game
        .bits
        .iter()
        .map(|b| match b.role {
            BitRole::Next => None,
            _ => by_name.get(&b.name).copied(),
        })
        .collect();
    // The flattened controller (earlier bits substituted into later ones), when it fits.
    let e = &game.engine;
    let mut flat: Vec<(Var, <Sifting as Engine>::Bdd)> = Vec::with_capacity(ctl.funcs.len());
    for (v, f) in &ctl.funcs {
        let subst: Vec<(Var, <Sifting as Engine>::Bdd)> = flat.clone();
        match e.compose(f, &subst) {
            Ok(g) => flat.push((*v, g)),
            Err(_) => {
                flat.clear();
                break;
            }
        }
    }
    let mut roots: Vec<<Sifting as Engine>::Bdd> =
        ctl.funcs.iter().map(|(_, f)| f.clone()).collect();
    roots.extend(flat.iter().map(|(_, f)| f.clone()));
    let dag = e.to_dag(&roots);
    let mut funcs = Vec::with_capacity(ctl.funcs.len());
    for ((v, _), root) in ctl.funcs.iter().zip(&dag.roots) {
        let Some(Some(lit)) = lits.get(v.index()) else {
            return Ok(None);
        };
        funcs.push((*lit, *root));
    }
    let flat = (!flat.is_empty()).then(|| {
        funcs
            .iter()
            .zip(dag.roots.iter().skip(funcs.len()))
            .map(|((lit, _), root)| (*lit, *root))
            .collect()
    });
    Ok(Some(SiftedController {
        aig,
        dag,
        lits,
        funcs,
        flat,
        path: name,
    }))
}

/// Load and, for models and games, synthesize and triangulate.
pub fn load(path: &Path, limits: &Limits) -> Result<Design, GenError> {
    let name = path.display().to_string();
    let budget = Budget::new(
        Some(limits.max_nodes),
        limits.timeout.map(Duration::from_secs_f64),
    );
    let input = load_input::<Biodivine>(path, budget)?;
    let extraction = limits.extraction(&input.origin);
    let aig = match input.origin {
        Origin::Aiger(aig) => Some(*aig),
        Origin::Model | Origin::Controller => None,
    };
    let game = input.game;
    if let (Some(controller), Some(winning)) = (input.controller, input.winning) {
        return Ok(Design {
            // Taken as written (`dcs synth -o --controller-care` confined it, or not).
            game,
            controller,
            winning,
            aig,
            path: name,
        });
    }
    let opts = SynthOptions {
        decompose: limits.decompose,
        ..SynthOptions::default()
    };
    if aig.is_some() {
        // AIGER games: solve under the sifting engine's dynamic order (it solves far more
        // SYNTCOMP games), then move the winning region and the permissive controller
        // (unique functions, so exactly what biodivine would have computed) into the
        // biodivine game, which triangulates and lowers as before.
        let fast = load_input::<Sifting>(path, budget)?;
        let fast_opts = SynthOptions {
            preimage: Preimage::Substituted,
            ..opts.clone()
        };
        let sol = synthesize(&fast.game, &fast_opts)?;
        if !sol.realizable {
            return Err(GenError::Unrealizable(name));
        }
        // The controller is triangulated in the sifted order too (the permissive
        // controller can be far larger in biodivine's static order: amba4c20y), and only
        // its functions move.
        let fast_ctl = limits.care.apply(
            &fast.game,
            triangulate_with(&fast.game, &sol, extraction)?,
            &sol.winning,
        )?;
        if let (Some(controller), Some(winning)) = (
            move_controller(&fast.game, &fast_ctl, &game)?,
            move_bdd(&fast.game, &sol.winning, &game)?,
        ) {
            return Ok(Design {
                winning,
                game,
                controller,
                aig,
                path: name,
            });
        }
        if let Some(sol) = transfer(&fast.game, &sol, &game)? {
            let controller = triangulate_with(&game, &sol, extraction)?;
            let controller = limits.care.apply(&game, controller, &sol.winning)?;
            return Ok(Design {
                winning: sol.winning.clone(),
                game,
                controller,
                aig,
                path: name,
            });
        }
    }
    let sol = synthesize(&game, &opts)?;
    if !sol.realizable {
        return Err(GenError::Unrealizable(name));
    }
    let controller = triangulate_with(&game, &sol, extraction)?;
    let controller = limits.care.apply(&game, controller, &sol.winning)?;
    Ok(Design {
        winning: sol.winning.clone(),
        game,
        controller,
        aig,
        path: name,
    })
}

/// The variable of `to` named like each variable of `from` (bits matched by name), or `None`
/// when the two games do not have the same bits.
fn var_map<E: Engine, F: Engine>(from: &Game<E>, to: &Game<F>) -> Option<Vec<Var>> {
    if from.bits.len() != to.bits.len() {
        return None;
    }
    let target: HashMap<&str, Var> = to
        .bits
        .iter()
        .enumerate()
        .map(|(i, b)| (b.name.as_str(), Var(i as u32)))
        .collect();
    from.bits
        .iter()
        .map(|b| target.get(b.name.as_str()).copied())
        .collect()
}

/// One diagram of `from` rebuilt in `to` (same function, bits matched by name).
fn move_bdd<E: Engine, F: Engine>(
    from: &Game<E>,
    f: &E::Bdd,
    to: &Game<F>,
) -> Result<Option<F::Bdd>, Exhausted> {
    let Some(map) = var_map(from, to) else {
        return Ok(None);
    };
    let mut dag = from.engine.to_dag(std::slice::from_ref(f));
    for n in &mut dag.nodes {
        n.var = map.get(n.var.index()).copied().unwrap_or(n.var);
    }
    match dag.roots.first() {
        Some(root) => Ok(Some(to.engine.import_dag(&dag, *root)?)),
        None => Ok(None),
    }
}

/// A controller of `from` rebuilt in `to`: the same functions of the same bits.
fn move_controller<E: Engine, F: Engine>(
    from: &Game<E>,
    ctl: &Controller<E>,
    to: &Game<F>,
) -> Result<Option<Controller<F>>, Exhausted> {
    let Some(map) = var_map(from, to) else {
        return Ok(None);
    };
    let mut funcs = Vec::with_capacity(ctl.funcs.len());
    for (v, f) in &ctl.funcs {
        let (Some(&w), Some(g)) = (map.get(v.index()), move_bdd(from, f, to)?) else {
            return Ok(None);
        };
        funcs.push((w, g));
    }
    Ok(Some(Controller { funcs }))
}
