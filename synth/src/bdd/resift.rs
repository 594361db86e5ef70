//! A smaller representation of exported functions: [`Dag::sifted`] rebuilds a DAG's roots in
//! a fresh [`Sifting`] engine that holds nothing else, sifts it, and exports it again. The
//! functions are the same; only the variable order, and so the node count, changes. The
//! code generators lower one mux per node, so this is a pure circuit-size optimization.

use super::{Budget, Dag, Engine, Exhausted, Sifting};

/// Sifting passes at most (each pass moves every variable once).
const MAX_PASSES: usize = 6;

impl Dag {
    /// The same functions (one root per root of `self`, in order) in the variable order
    /// sifting finds for these roots alone; `self` unchanged when that is not smaller.
    /// Passes repeat while one gains at least 1 % (at most six). The budget bounds the
    /// engine's nodes and time, as everywhere.
    ///
    /// ```
    /// use synth::{Biodivine, Budget, Engine, Op, Var};
    /// // x0 x1 ∨ x2 x3 ∨ x4 x5 with the pairs far apart in the index order.
    /// let e = Biodivine::new(6, Budget::default());
    /// let v = |i| e.var(Var(i));
    /// let f = [(0, 3), (1, 4), (2, 5)]
    ///     .iter()
    ///     .map(|&(a, b)| e.apply(Op::And, &v(a), &v(b)).unwrap())
    ///     .reduce(|a, b| e.apply(Op::Or, &a, &b).unwrap())
    ///     .unwrap();
    /// let dag = e.to_dag(&[f.clone()]);
    /// let small = dag.sifted(Budget::default()).unwrap();
    /// assert!(small.len() < dag.len());
    /// assert_eq!(small.len(), 6); // one node per variable, pairs adjacent
    /// for a in 0..64u32 {
    ///     let bits: Vec<bool> = (0..6).map(|i| a >> i & 1 == 1).collect();
    ///     assert_eq!(small.eval(small.roots[0], &bits), dag.eval(dag.roots[0], &bits));
    /// }
    /// ```
    pub fn sifted(&self, budget: Budget) -> Result<Dag, Exhausted> {
        if self.nodes.is_empty() {
            return Ok(self.clone());
        }
        let num_vars = self.nodes.iter().map(|n| n.var.0 + 1).max().unwrap_or(0);
        let e = <Sifting as Engine>::new(num_vars, budget);
        // Reordering only when asked: the import itself keeps the index order; each sift
        // looks as far as CUDD's (the smallest circuit is the goal here, not speed).
        e.set_reordering(false);
        e.set_max_growth(super::sifting::THOROUGH_GROWTH);
        let roots = self
            .roots
            .iter()
            .map(|r| e.import_dag(self, *r))
            .collect::<Result<Vec<_>, _>>()?;
        let mut best = e.to_dag(&roots);
        for _ in 0..MAX_PASSES {
            e.reorder();
            e.budget().check_time()?;
            let now = e.to_dag(&roots);
            let gain = best.len().saturating_sub(now.len());
            let enough = gain * 100 >= best.len();
            if now.len() < best.len() {
                best = now;
            }
            if !enough {
                break;
            }
        }
        Ok(if best.len() < self.len() {
            best
        } else {
            self.clone()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Biodivine, Budget, Dag, Engine, NodeRef, Op, Var};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A random formula over `n` variables (seeded).
    fn formula(
        e: &Biodivine,
        rng: &mut ChaCha8Rng,
        n: u32,
        depth: u32,
    ) -> <Biodivine as Engine>::Bdd {
        if depth == 0 || rng.gen_bool(0.15) {
            return e.literal(Var(rng.gen_range(0..n)), rng.gen_bool(0.5));
        }
        let a = formula(e, rng, n, depth - 1);
        let b = formula(e, rng, n, depth - 1);
        let op = [Op::And, Op::Or, Op::Xor, Op::AndNot][rng.gen_range(0..4)];
        e.apply(op, &a, &b).unwrap()
    }

    fn row(n: u32, r: usize) -> Vec<bool> {
        (0..n).map(|v| (r >> v) & 1 == 1).collect()
    }

    /// Every root of the sifted DAG has the truth table of the original root, the sifted
    /// DAG is never larger, it is children-first, and each of its paths tests a variable at
    /// most once (an ordered BDD in some order).
    #[test]
    fn sifted_dags_keep_their_functions() {
        let n = 8;
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        let mut smaller = 0;
        for _ in 0..60 {
            let e = Biodivine::new(n, Budget::default());
            let k = rng.gen_range(1..5);
            let roots: Vec<_> = (0..k).map(|_| formula(&e, &mut rng, n, 6)).collect();
            let dag = e.to_dag(&roots);
            let s = dag.sifted(Budget::default()).unwrap();
            assert!(s.len() <= dag.len());
            smaller += usize::from(s.len() < dag.len());
            assert_eq!(s.roots.len(), dag.roots.len());
            for (i, n_) in s.nodes.iter().enumerate() {
                for c in [n_.lo, n_.hi] {
                    if let NodeRef::Node(j) = c {
                        assert!((j as usize) < i, "children first");
                    }
                }
            }
            for r in 0..1usize << n {
                let a = row(n, r);
                for (x, y) in dag.roots.iter().zip(&s.roots) {
                    assert_eq!(dag.eval(*x, &a), s.eval(*y, &a));
                }
            }
            // One order for every path: no variable tested twice on a path.
            fn paths(d: &Dag, at: NodeRef, seen: &mut Vec<Var>) {
                if let NodeRef::Node(i) = at {
                    let n = d.nodes[i as usize];
                    assert!(!seen.contains(&n.var));
                    seen.push(n.var);
                    paths(d, n.lo, seen);
                    paths(d, n.hi, seen);
                    seen.pop();
                }
            }
            for r in &s.roots {
                paths(&s, *r, &mut Vec::new());
            }
        }
        assert!(smaller > 0, "sifting should shrink some of the random DAGs");
    }

    #[test]
    fn constants_and_empty_dags_pass_through() {
        let d = Dag {
            nodes: Vec::new(),
            roots: vec![NodeRef::True, NodeRef::False],
        };
        assert_eq!(d.sifted(Budget::default()).unwrap(), d);
    }
}
