//! Triangulation: from the permissive relation `K(X, U, C)` to one deterministic function
//! per controllable bit, `c_i = f_i(X, U, c_<i)`, honouring the declared order and the
//! preferred values (docs/semantics.md, "Triangulation").

use super::{Controller, Solution};
use crate::bdd::{Engine, Exhausted, Op};
use crate::game::Game;

/// Turn the permissive controller into one deterministic function per controllable bit.
pub fn triangulate<E: Engine>(
    game: &Game<E>,
    sol: &Solution<E>,
) -> Result<Controller<E>, Exhausted> {
    let e = &game.engine;
    let cs = &game.controls;
    // proj[i] = ∃c_{>i}. K, for i = n-1 down to 0.
    let mut proj: Vec<E::Bdd> = vec![e.ff(); cs.len()];
    let mut acc = sol.permissive.clone();
    for i in (0..cs.len()).rev() {
        proj[i] = acc.clone();
        acc = e.exists(&acc, &[cs[i].var])?;
    }
    let mut funcs = Vec::with_capacity(cs.len());
    for (i, c) in cs.iter().enumerate() {
        let g1 = e.restrict(&proj[i], &[(c.var, true)]);
        let g0 = e.restrict(&proj[i], &[(c.var, false)]);
        let f = if c.prefer {
            e.apply(Op::Or, &g1, &e.not(&g0))?
        } else {
            e.apply(Op::AndNot, &g1, &g0)?
        };
        funcs.push((c.var, f));
    }
    Ok(Controller { funcs })
}

impl<E: Engine> Controller<E> {
    /// Evaluate the controller for one tick: reads state and input bits of `assignment` and
    /// writes the controllable bits into it, in order. This is the software step function,
    /// the reference for every generated implementation.
    pub fn apply(&self, engine: &E, assignment: &mut [bool]) {
        for (v, f) in &self.funcs {
            assignment[v.index()] = engine.eval(f, assignment);
        }
    }

    /// Total number of BDD nodes over all output functions (not shared).
    pub fn node_count(&self, engine: &E) -> usize {
        self.funcs.iter().map(|(_, f)| engine.node_count(f)).sum()
    }
}
