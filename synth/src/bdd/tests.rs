//! Structural tests every [`Engine`] must pass: truth tables of seeded random formulas,
//! canonicity, quantification, substitution, DAG round trips and budgets. Each test is a
//! generic function instantiated once per engine by [`engine_tests!`].

use super::{Biodivine, Budget, Engine, Exhausted, Op, Oxidd, Sifting, Var};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::HashMap;

/// A random formula over `n` variables, with its truth table.
fn random_formula<E: Engine>(
    e: &E,
    rng: &mut ChaCha8Rng,
    n: u32,
    depth: u32,
) -> (E::Bdd, Vec<bool>) {
    let rows = 1usize << n;
    if depth == 0 || rng.gen_bool(0.2) {
        let v = rng.gen_range(0..n);
        let pos = rng.gen_bool(0.5);
        let table = (0..rows).map(|r| ((r >> v) & 1 == 1) == pos).collect();
        return (e.literal(Var(v), pos), table);
    }
    let (a, ta) = random_formula(e, rng, n, depth - 1);
    let (b, tb) = random_formula(e, rng, n, depth - 1);
    let op = [Op::And, Op::Or, Op::Xor, Op::Iff, Op::Imp, Op::AndNot][rng.gen_range(0..6)];
    let r = e.apply(op, &a, &b).unwrap();
    let t = ta.iter().zip(&tb).map(|(x, y)| op.apply(*x, *y)).collect();
    (r, t)
}

fn assignment(n: u32, row: usize) -> Vec<bool> {
    (0..n).map(|v| (row >> v) & 1 == 1).collect()
}

fn table<E: Engine>(e: &E, f: &E::Bdd, n: u32) -> Vec<bool> {
    (0..1usize << n)
        .map(|r| e.eval(f, &assignment(n, r)))
        .collect()
}

pub(super) fn truth_tables_and_canonicity<E: Engine>() {
    let n = 5;
    let e = E::new(n, Budget::unlimited());
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut seen: HashMap<Vec<bool>, E::Bdd> = HashMap::new();
    for _ in 0..400 {
        let (f, t) = random_formula(&e, &mut rng, n, 5);
        assert_eq!(table(&e, &f, n), t);
        // Structural equality must coincide with functional equality.
        if let Some(g) = seen.get(&t) {
            assert_eq!(g, &f, "equal functions must be equal diagrams");
        } else {
            seen.insert(t.clone(), f.clone());
        }
        assert_eq!(e.is_const(&f, true), t.iter().all(|b| *b));
        assert_eq!(e.is_const(&f, false), t.iter().all(|b| !*b));
        let ones = t.iter().filter(|b| **b).count();
        assert_eq!(e.sat_count(&f), ones as f64);
        // Negation, ite.
        let nf = e.not(&f);
        assert_eq!(table(&e, &nf, n), t.iter().map(|b| !b).collect::<Vec<_>>());
        let (g, tg) = random_formula(&e, &mut rng, n, 3);
        let (h, th) = random_formula(&e, &mut rng, n, 3);
        let ite = e.ite(&f, &g, &h).unwrap();
        let want: Vec<bool> = (0..t.len())
            .map(|r| if t[r] { tg[r] } else { th[r] })
            .collect();
        assert_eq!(table(&e, &ite, n), want);
        // Support: exactly the variables some row depends on.
        let support: Vec<Var> = (0..n)
            .filter(|v| (0..t.len()).any(|r| t[r] != t[r ^ (1 << v)]))
            .map(Var)
            .collect();
        assert_eq!(e.support(&f), support);
        // A picked cube satisfies the function.
        match e.pick_cube(&f) {
            None => assert_eq!(ones, 0),
            Some(cube) => {
                let c = e.cube(&cube).unwrap();
                assert!(e.implies(&c, &f).unwrap());
            }
        }
        // DAG round trip.
        let dag = e.to_dag(std::slice::from_ref(&f));
        assert_eq!(e.import_dag(&dag, dag.roots[0]).unwrap(), f);
        for (row, want) in t.iter().enumerate() {
            assert_eq!(dag.eval(dag.roots[0], &assignment(n, row)), *want);
        }
        if !e.is_const(&f, true) && !e.is_const(&f, false) {
            assert!(e.node_count(&f) >= support.len());
        }
    }
}

pub(super) fn shared_dag_round_trip<E: Engine>() {
    let n = 6;
    let e = E::new(n, Budget::unlimited());
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..50 {
        let fs: Vec<(E::Bdd, Vec<bool>)> =
            (0..4).map(|_| random_formula(&e, &mut rng, n, 5)).collect();
        let roots: Vec<E::Bdd> = fs.iter().map(|(f, _)| f.clone()).collect();
        let dag = e.to_dag(&roots);
        // Children before parents, no duplicate nodes.
        let mut uniq = std::collections::HashSet::new();
        for (i, node) in dag.nodes.iter().enumerate() {
            assert!(uniq.insert(*node), "duplicate DAG node");
            for c in [node.lo, node.hi] {
                if let super::NodeRef::Node(j) = c {
                    assert!((j as usize) < i, "child after parent");
                }
            }
        }
        for (k, (f, t)) in fs.iter().enumerate() {
            assert_eq!(&e.import_dag(&dag, dag.roots[k]).unwrap(), f);
            for (row, want) in t.iter().enumerate() {
                assert_eq!(dag.eval(dag.roots[k], &assignment(n, row)), *want);
            }
        }
        // A second engine of the same kind reads the DAG back to the same functions.
        let e2 = E::new(n, Budget::unlimited());
        for (k, (_, t)) in fs.iter().enumerate() {
            let g = e2.import_dag(&dag, dag.roots[k]).unwrap();
            assert_eq!(&table(&e2, &g, n), t);
        }
    }
}

pub(super) fn quantification<E: Engine>() {
    let n = 6;
    let e = E::new(n, Budget::unlimited());
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for _ in 0..200 {
        let (f, tf) = random_formula(&e, &mut rng, n, 5);
        let (g, tg) = random_formula(&e, &mut rng, n, 5);
        let vars: Vec<Var> = (0..n).filter(|_| rng.gen_bool(0.4)).map(Var).collect();
        let mask: usize = vars.iter().map(|v| 1usize << v.0).sum();
        // Rows that agree with `r` outside `vars`.
        let class = |r: usize| (0..1usize << n).filter(move |s| s & !mask == r & !mask);
        let ex = e.exists(&f, &vars).unwrap();
        let fa = e.forall(&f, &vars).unwrap();
        for r in 0..1usize << n {
            let a = assignment(n, r);
            assert_eq!(e.eval(&ex, &a), class(r).any(|s| tf[s]));
            assert_eq!(e.eval(&fa, &a), class(r).all(|s| tf[s]));
        }
        for op in [Op::And, Op::Or, Op::Xor, Op::Iff, Op::Imp, Op::AndNot] {
            let ae = e.apply_exists(op, &f, &g, &vars).unwrap();
            let af = e.apply_forall(op, &f, &g, &vars).unwrap();
            for r in 0..1usize << n {
                let a = assignment(n, r);
                assert_eq!(e.eval(&ae, &a), class(r).any(|s| op.apply(tf[s], tg[s])));
                assert_eq!(e.eval(&af, &a), class(r).all(|s| op.apply(tf[s], tg[s])));
            }
        }
        // Cofactors.
        let asg: Vec<(Var, bool)> = vars.iter().map(|v| (*v, rng.gen_bool(0.5))).collect();
        let c = e.restrict(&f, &asg);
        for r in 0..1usize << n {
            let mut a = assignment(n, r);
            let want = {
                for (v, b) in &asg {
                    a[v.index()] = *b;
                }
                tf[(0..n as usize).map(|i| (a[i] as usize) << i).sum::<usize>()]
            };
            assert_eq!(e.eval(&c, &assignment(n, r)), want);
        }
    }
}

pub(super) fn compose_is_simultaneous<E: Engine>() {
    let n = 6;
    let e = E::new(n, Budget::unlimited());
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..200 {
        let (f, _) = random_formula(&e, &mut rng, n, 4);
        // Substitute v0 and v1 by formulas that may mention v0/v1 themselves.
        let (g0, _) = random_formula(&e, &mut rng, n, 3);
        let (g1, _) = random_formula(&e, &mut rng, n, 3);
        let r = e
            .compose(&f, &[(Var(0), g0.clone()), (Var(1), g1.clone())])
            .unwrap();
        for row in 0..(1usize << n) {
            let a = assignment(n, row);
            let mut b = a.clone();
            b[0] = e.eval(&g0, &a);
            b[1] = e.eval(&g1, &a);
            assert_eq!(e.eval(&r, &a), e.eval(&f, &b));
        }
    }
}

pub(super) fn rename_matches_compose<E: Engine>() {
    let n = 6;
    let e = E::new(n, Budget::unlimited());
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..200 {
        // Functions over even variables, renamed to the odd neighbours (monotone), and a
        // swap (not monotone) that must take the slow path.
        let (f, _) = random_formula(&e, &mut rng, n, 4);
        let f = e.exists(&f, &[Var(1), Var(3), Var(5)]).unwrap();
        let map = [(Var(0), Var(1)), (Var(2), Var(3)), (Var(4), Var(5))];
        let subst: Vec<(Var, E::Bdd)> = map.iter().map(|(a, b)| (*a, e.var(*b))).collect();
        assert_eq!(e.rename(&f, &map).unwrap(), e.compose(&f, &subst).unwrap());
        let swap = [(Var(0), Var(4)), (Var(4), Var(0))];
        let subst: Vec<(Var, E::Bdd)> = swap.iter().map(|(a, b)| (*a, e.var(*b))).collect();
        let renamed = e.rename(&f, &swap).unwrap();
        assert_eq!(renamed, e.compose(&f, &subst).unwrap());
        for row in 0..(1usize << n) {
            let a = assignment(n, row);
            let mut b = a.clone();
            b.swap(0, 4);
            assert_eq!(e.eval(&renamed, &a), e.eval(&f, &b));
        }
    }
}

/// `simplify(f, care)` agrees with `f` wherever `care` holds (any function does that on an
/// empty care set; the default `simplify` returns `f` itself).
pub(super) fn simplify_agrees_on_the_care_set<E: Engine>() {
    let n = 6;
    let e = E::new(n, Budget::unlimited());
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for _ in 0..200 {
        let (f, tf) = random_formula(&e, &mut rng, n, 4);
        let (c, tc) = random_formula(&e, &mut rng, n, 3);
        let r = e.simplify(&f, &c).unwrap();
        let tr = table(&e, &r, n);
        for row in 0..(1usize << n) {
            if tc[row] {
                assert_eq!(tr[row], tf[row], "row {row}");
            }
        }
        assert_eq!(e.simplify(&f, &e.tt()).unwrap(), f);
    }
}

/// A function whose diagram needs many nodes under the identity order:
/// `(x0 & x8) | (x1 & x9) | ...` (exponential in the number of pairs).
fn grow<E: Engine>(e: &E) -> Result<E::Bdd, Exhausted> {
    let mut acc = e.ff();
    for i in 0..8 {
        let t = e.and(&e.var(Var(i)), &e.var(Var(i + 8)))?;
        acc = e.or(&acc, &t)?;
    }
    Ok(acc)
}

pub(super) fn node_limit_is_reported<E: Engine>() {
    let e = E::new(16, Budget::new(Some(20), None));
    assert_eq!(grow(&e).unwrap_err(), Exhausted::Nodes { limit: 20 });
    // Without a limit the same function builds, and stays correct.
    let e = E::new(16, Budget::unlimited());
    let f = grow(&e).unwrap();
    assert!(e.node_count(&f) > 20);
    assert!(e.peak_nodes() >= e.node_count(&f));
}

pub(super) fn node_limit_keeps_the_engine_usable<E: Engine>() {
    // After an exhausted operation the engine still computes correct small results.
    let e = E::new(16, Budget::new(Some(20), None));
    assert!(grow(&e).is_err());
    let a = e.and(&e.var(Var(0)), &e.var(Var(1))).unwrap();
    assert!(e.eval(&a, &[true; 16]));
    assert!(!e.eval(&a, &[false; 16]));
}

pub(super) fn timeout_is_reported<E: Engine>() {
    let e = E::new(16, Budget::new(None, Some(std::time::Duration::ZERO)));
    std::thread::sleep(std::time::Duration::from_millis(2));
    assert!(matches!(grow(&e), Err(Exhausted::Time { .. })));
}

pub(super) fn many_variables_and_threads<E: Engine>() {
    // Wide conjunctions and a two-thread budget still give canonical, correct results.
    let n = 200;
    let e = E::new(n, Budget::unlimited().with_threads(2));
    assert_eq!(e.num_vars(), n);
    let lits: Vec<E::Bdd> = (0..n).map(|v| e.var(Var(v))).collect();
    let all = e.and_all(&lits).unwrap();
    assert_eq!(e.sat_count(&all), 1.0);
    assert_eq!(e.node_count(&all), n as usize);
    let any = e.or_all(&lits).unwrap();
    assert_eq!(
        e.not(&any),
        e.and_all(&lits.iter().map(|l| e.not(l)).collect::<Vec<_>>())
            .unwrap()
    );
    let evens: Vec<Var> = (0..n).filter(|v| v % 2 == 0).map(Var).collect();
    let odd_all = e.exists(&all, &evens).unwrap();
    assert_eq!(e.support(&odd_all).len(), (n / 2) as usize);
}

/// Instantiate every generic engine test for one engine.
macro_rules! engine_tests {
    ($name:ident, $engine:ty) => {
        mod $name {
            use super::*;
            #[test]
            fn truth_tables_and_canonicity() {
                super::truth_tables_and_canonicity::<$engine>();
            }
            #[test]
            fn shared_dag_round_trip() {
                super::shared_dag_round_trip::<$engine>();
            }
            #[test]
            fn quantification() {
                super::quantification::<$engine>();
            }
            #[test]
            fn compose_is_simultaneous() {
                super::compose_is_simultaneous::<$engine>();
            }
            #[test]
            fn rename_matches_compose() {
                super::rename_matches_compose::<$engine>();
            }
            #[test]
            fn simplify_agrees_on_the_care_set() {
                super::simplify_agrees_on_the_care_set::<$engine>();
            }
            #[test]
            fn node_limit_is_reported() {
                super::node_limit_is_reported::<$engine>();
            }
            #[test]
            fn node_limit_keeps_the_engine_usable() {
                super::node_limit_keeps_the_engine_usable::<$engine>();
            }
            #[test]
            fn timeout_is_reported() {
                super::timeout_is_reported::<$engine>();
            }
            #[test]
            fn many_variables_and_threads() {
                super::many_variables_and_threads::<$engine>();
            }
        }
    };
}

engine_tests!(biodivine, Biodivine);
engine_tests!(oxidd, Oxidd);
engine_tests!(sifting, Sifting);
// The same suite with a reordering before almost every operation.
engine_tests!(sifting_eager, Sifting<8>);
