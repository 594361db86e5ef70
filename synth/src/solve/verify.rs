//! The independent check: forward reachability over the closed loop (model plus
//! triangulated controller), in code separate from the synthesis fixpoints. It uses the
//! transition *relation* and images, where synthesis uses substituted pre-images.

use super::explain::show;
use super::{Check, Controller, VerifyReport};
use crate::bdd::{Engine, Exhausted, Op, Var};
use crate::game::{BitRole, Game, Goal};

/// Re-check the closed loop of `game` and `ctl`: deadlock-freedom, every safety conjunct,
/// and every liveness objective, over the states reachable from the initial states.
pub fn verify<E: Engine>(game: &Game<E>, ctl: &Controller<E>) -> Result<VerifyReport, Exhausted> {
    let e = &game.engine;
    let us = game.inputs.clone();
    let cs: Vec<Var> = ctl.funcs.iter().map(|(v, _)| *v).collect();
    let lp = ClosedLoop::new(game, ctl)?;
    let cl = &lp.cl;
    let (reach, iterations) = lp.reachable(&game.init)?;

    let witness = |set: &E::Bdd| -> Option<String> {
        let cube = e.pick_cube(set)?;
        let mut a = vec![false; e.num_vars() as usize];
        for (v, b) in cube {
            a[v.index()] = b;
        }
        let fmt = |vals: Vec<(String, String)>| {
            vals.iter()
                .map(|(n, v)| format!("{n}={v}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let mut s = format!("state {}", fmt(show(game, &a, BitRole::State)));
        let u = show(game, &a, BitRole::Input);
        if !u.is_empty() && e.support(set).iter().any(|v| us.contains(v)) {
            s += &format!("; inputs {}", fmt(u));
        }
        if e.support(set).iter().any(|v| cs.contains(v)) {
            s += &format!("; controls {}", fmt(show(game, &a, BitRole::Control)));
        }
        Some(s)
    };
    let mut checks = Vec::new();
    let mut check = |name: String, bad: &E::Bdd| {
        let ok = e.is_const(bad, false);
        checks.push(Check {
            name,
            ok,
            detail: if ok { None } else { witness(bad) },
        });
    };

    // Deadlock-freedom: every reachable state has an admissible input.
    let adm = e.exists(&game.assume, &us)?;
    check(
        "deadlock-freedom".into(),
        &e.apply(Op::AndNot, &reach, &adm)?,
    );
    // Safety: every conjunct holds on every reachable closed-loop tick.
    let live = e.and(&reach, cl)?;
    for g in &game.safe {
        check(
            format!("invariant {}", g.label),
            &e.apply(Op::AndNot, &live, &g.bdd)?,
        );
    }
    // Liveness on the explicit closed-loop graph, symbolically.
    let fair_cycle = |region: &E::Bdd| -> Result<E::Bdd, Exhausted> {
        // States of `region` from which some run stays in `region` forever.
        let mut z = region.clone();
        loop {
            e.budget().check_time()?;
            let nz = e.and(&z, &lp.pre(&z)?)?;
            if nz == z {
                return Ok(z);
            }
            z = nz;
        }
    };
    for obj in &game.objectives {
        let t = &obj.target.bdd;
        let name = format!(
            "{} {}",
            match obj.goal {
                Goal::Reachable => "reachable",
                Goal::Attractive => "attractive",
                Goal::Recurrent => "recurrent",
            },
            obj.target.label
        );
        let bad = match obj.goal {
            Goal::Attractive => {
                // States reachable without having visited the target yet.
                let mut s = e.apply(Op::AndNot, &game.init, t)?;
                loop {
                    e.budget().check_time()?;
                    let n = e.or(&s, &e.apply(Op::AndNot, &lp.image(&s)?, t)?)?;
                    if n == s {
                        break;
                    }
                    s = n;
                }
                fair_cycle(&s)?
            }
            Goal::Recurrent => fair_cycle(&e.apply(Op::AndNot, &reach, t)?)?,
            Goal::Reachable => {
                let mut y = e.and(t, &reach)?;
                loop {
                    e.budget().check_time()?;
                    let n = e.or(&y, &e.and(&lp.pre(&y)?, &reach)?)?;
                    if n == y {
                        break;
                    }
                    y = n;
                }
                e.apply(Op::AndNot, &reach, &y)?
            }
        };
        check(name, &bad);
    }
    Ok(VerifyReport {
        checks,
        reachable_states: game.count_states(&reach),
        iterations,
    })
}

/// The closed loop of a game and a controller over `X, U, C`: admissible inputs and the
/// controller's choices, with its transition relation, images and pre-images.
pub(crate) struct ClosedLoop<'a, E: Engine> {
    game: &'a Game<E>,
    /// `assume ∧ ⋀ (c_i ↔ f_i)`.
    pub(crate) cl: E::Bdd,
    rel: E::Bdd,
    /// Current-state, input and control variables (quantified by the image).
    xuc: Vec<Var>,
    /// Input, control and next-state variables (quantified by the pre-image).
    ucn: Vec<Var>,
}

impl<'a, E: Engine> ClosedLoop<'a, E> {
    pub(crate) fn new(game: &'a Game<E>, ctl: &Controller<E>) -> Result<Self, Exhausted> {
        let e = &game.engine;
        let us = game.inputs.clone();
        let cs: Vec<Var> = ctl.funcs.iter().map(|(v, _)| *v).collect();
        let mut cl = game.assume.clone();
        for (v, f) in &ctl.funcs {
            cl = e.and(&cl, &e.iff(&e.var(*v), f)?)?;
        }
        let rel = game.relation(&cl)?;
        let mut xuc = game.state_vars();
        xuc.extend(&us);
        xuc.extend(&cs);
        let mut ucn = us;
        ucn.extend(&cs);
        ucn.extend(game.next_vars());
        Ok(ClosedLoop {
            game,
            cl,
            rel,
            xuc,
            ucn,
        })
    }

    /// The successors of the states `s`.
    pub(crate) fn image(&self, s: &E::Bdd) -> Result<E::Bdd, Exhausted> {
        let n = self
            .game
            .engine
            .apply_exists(Op::And, s, &self.rel, &self.xuc)?;
        self.game.to_cur(&n)
    }

    /// The states with some successor in `s`.
    fn pre(&self, s: &E::Bdd) -> Result<E::Bdd, Exhausted> {
        let n = self.game.to_next(s)?;
        self.game
            .engine
            .apply_exists(Op::And, &self.rel, &n, &self.ucn)
    }

    /// The states reachable from `from`, and the number of image steps.
    pub(crate) fn reachable(&self, from: &E::Bdd) -> Result<(E::Bdd, usize), Exhausted> {
        let e = &self.game.engine;
        let mut reach = from.clone();
        let mut frontier = reach.clone();
        let mut iterations = 0;
        while !e.is_const(&frontier, false) {
            e.budget().check_time()?;
            iterations += 1;
            let img = self.image(&frontier)?;
            frontier = e.apply(Op::AndNot, &img, &reach)?;
            reach = e.or(&reach, &frontier)?;
        }
        Ok((reach, iterations))
    }
}
