//! Moving a solution from one engine to another: the same game built twice (say, solved
//! under the sifting engine's dynamic order, then triangulated and lowered under a static
//! one). The winning region and the permissive controller are unique functions, so the
//! moved solution is exactly the one the target engine would have computed.

use super::decompose::Parts;
use super::types::Solution;
use crate::bdd::{Engine, Exhausted, Var};
use crate::game::{Control, Game};
use std::collections::HashMap;

/// `sol` (a solution of `from`) as a solution of `to`, matching bits by name. `None` when the
/// two games do not have the same bits (names, one to one).
pub fn transfer<E: Engine, F: Engine>(
    from: &Game<E>,
    sol: &Solution<E>,
    to: &Game<F>,
) -> Result<Option<Solution<F>>, Exhausted> {
    if from.bits.len() != to.bits.len() {
        return Ok(None);
    }
    let target: HashMap<&str, Var> = to
        .bits
        .iter()
        .enumerate()
        .map(|(i, b)| (b.name.as_str(), Var(i as u32)))
        .collect();
    if target.len() != to.bits.len() {
        return Ok(None);
    }
    let mut map = Vec::with_capacity(from.bits.len());
    for b in &from.bits {
        match target.get(b.name.as_str()) {
            Some(v) => map.push(*v),
            None => return Ok(None),
        }
    }
    let var = |v: Var| map.get(v.index()).copied().unwrap_or(v);
    let bdd = |f: &E::Bdd| -> Result<F::Bdd, Exhausted> {
        let mut dag = from.engine.to_dag(std::slice::from_ref(f));
        for n in &mut dag.nodes {
            n.var = var(n.var);
        }
        let root = dag.roots[0];
        to.engine.import_dag(&dag, root)
    };
    let parts = match &sol.parts {
        None => None,
        Some(p) => {
            let mut parts = Vec::with_capacity(p.parts.len());
            for (cs, k) in &p.parts {
                let cs: Vec<Control> = cs
                    .iter()
                    .map(|c| Control {
                        var: var(c.var),
                        prefer: c.prefer,
                    })
                    .collect();
                parts.push((cs, bdd(k)?));
            }
            Some(Parts {
                parts,
                permissive: bdd(&p.permissive)?,
            })
        }
    };
    let permissive = sol.map_permissive(bdd)?;
    Ok(Some(
        Solution::new(
            sol.verdict,
            bdd(&sol.winning)?,
            permissive,
            sol.stats.clone(),
            sol.counter.clone(),
        )
        .with_parts(parts),
    ))
}
