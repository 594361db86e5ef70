//! The baselines: random and left-to-right orders, a genetic algorithm and ant colony
//! optimization. Every method searches over giant tours (an order of the customers) and
//! decodes a tour into routes with an optimal split (Prins' shortest path over the tour,
//! with the capacity and at most `vehicles` routes). All randomness comes from one
//! `ChaCha8Rng` seeded by the caller, so runs are reproducible.

use super::dcs::RouteProblem;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const INF: i64 = i64::MAX / 4;

/// Decodes giant tours into routes.
pub(super) struct Split<'a> {
    p: &'a RouteProblem,
    /// Largest number of routes.
    kmax: usize,
    /// Penalty per route above `kmax` (larger than any tour).
    penalty: i64,
    /// The customers (every node but the depot).
    pub customers: Vec<usize>,
}

fn d(p: &RouteProblem, a: usize, b: usize) -> i64 {
    p.dist.get(a).and_then(|r| r.get(b)).copied().unwrap_or(INF)
}

/// The largest number of routes a problem allows.
pub(super) fn fleet(p: &RouteProblem, customers: usize) -> usize {
    match (p.vehicles, p.capacity) {
        (Some(k), _) => k.max(1),
        (None, None) => 1,
        (None, Some(_)) => customers.max(1),
    }
}

impl<'a> Split<'a> {
    pub fn new(p: &'a RouteProblem) -> Self {
        let n = p.dist.len();
        let customers: Vec<usize> = (0..n).filter(|&v| v != p.depot).collect();
        let maxd = p.dist.iter().flatten().copied().max().unwrap_or(0).max(1);
        Split {
            p,
            kmax: fleet(p, customers.len()),
            penalty: maxd.saturating_mul(n as i64 + 2),
            customers,
        }
    }

    fn dem(&self, v: usize) -> i64 {
        self.p.demand.get(v).copied().unwrap_or(0)
    }

    /// Best split: fitness (length, plus a penalty when more than `kmax` routes are
    /// needed), feasibility, and the cut points.
    fn solve(&self, tour: &[usize]) -> (i64, bool, Vec<usize>) {
        let m = tour.len();
        let p = self.p;
        let dep = p.depot;
        if m == 0 {
            return (0, true, vec![0]);
        }
        if p.capacity.is_none() && self.kmax == 1 {
            let mut c = d(p, dep, tour[0]) + d(p, tour[m - 1], dep);
            for w in tour.windows(2) {
                c += d(p, w[0], w[1]);
            }
            return (c, true, vec![0, m]);
        }
        let cap = p.capacity.unwrap_or(i64::MAX);
        // Arcs i -> j (customers i..j on one route) and their costs.
        let arcs = |i: usize, f: &mut dyn FnMut(usize, i64)| {
            let mut load = 0i64;
            let mut inner = 0i64;
            for j in i + 1..=m {
                load += self.dem(tour[j - 1]);
                if load > cap {
                    break;
                }
                if j > i + 1 {
                    inner += d(p, tour[j - 2], tour[j - 1]);
                }
                f(j, d(p, dep, tour[i]) + inner + d(p, tour[j - 1], dep));
            }
        };
        let cuts_of = |pred: &dyn Fn(usize, usize) -> usize, mut k: usize| {
            let mut cuts = vec![m];
            let mut j = m;
            while j > 0 {
                j = pred(k, j);
                k = k.saturating_sub(1);
                cuts.push(j);
            }
            cuts.reverse();
            cuts
        };
        // Unlimited routes: one Bellman pass, counting routes.
        let mut v1 = vec![(INF, 0usize); m + 1];
        let mut pred1 = vec![0usize; m + 1];
        v1[0] = (0, 0);
        for i in 0..m {
            let (vi, ki) = v1[i];
            if vi >= INF {
                continue;
            }
            arcs(i, &mut |j, c| {
                if vi + c < v1[j].0 {
                    v1[j] = (vi + c, ki + 1);
                    pred1[j] = i;
                }
            });
        }
        if v1[m].1 <= self.kmax {
            return (v1[m].0, true, cuts_of(&|_, j| pred1[j], 0));
        }
        // Fewest routes (greedy filling is optimal for a fixed order).
        let mut need = 1usize;
        let mut load = 0i64;
        for &v in tour {
            load += self.dem(v);
            if load > cap {
                need += 1;
                load = self.dem(v);
            }
        }
        if need > self.kmax {
            let pen = self.penalty.saturating_mul((need - self.kmax) as i64);
            return (
                v1[m].0.saturating_add(pen),
                false,
                cuts_of(&|_, j| pred1[j], 0),
            );
        }
        // Layered: at most kmax routes.
        let k = self.kmax.min(m);
        let mut v = vec![vec![INF; m + 1]; k + 1];
        let mut pred = vec![vec![0usize; m + 1]; k + 1];
        v[0][0] = 0;
        for l in 1..=k {
            for i in 0..m {
                let vi = v[l - 1][i];
                if vi >= INF {
                    continue;
                }
                let row = &mut v[l];
                let prow = &mut pred[l];
                arcs(i, &mut |j, c| {
                    if vi + c < row[j] {
                        row[j] = vi + c;
                        prow[j] = i;
                    }
                });
            }
        }
        let (best_l, best) = (1..=k)
            .map(|l| (l, v[l][m]))
            .min_by_key(|x| x.1)
            .unwrap_or((k, INF));
        (best, true, cuts_of(&|l, j| pred[l][j], best_l))
    }

    /// Fitness of a tour (lower is better) and whether it is feasible.
    pub fn fitness(&self, tour: &[usize]) -> (i64, bool) {
        let (c, ok, _) = self.solve(tour);
        (c, ok)
    }

    /// The routes of a feasible tour, each from the depot back to the depot.
    pub fn routes(&self, tour: &[usize]) -> Option<(Vec<Vec<usize>>, i64)> {
        let (c, ok, cuts) = self.solve(tour);
        if !ok {
            return None;
        }
        let dep = self.p.depot;
        let mut routes = Vec::new();
        for w in cuts.windows(2) {
            if w[1] > w[0] {
                let mut r = vec![dep];
                r.extend_from_slice(tour.get(w[0]..w[1])?);
                r.push(dep);
                routes.push(r);
            }
        }
        Some((routes, c))
    }
}

/// A uniformly random order (reshuffled until it can be split within the fleet).
pub(super) fn random_tour(s: &Split<'_>, seed: u64) -> Vec<usize> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut t = s.customers.clone();
    for _ in 0..10_000 {
        t.shuffle(&mut rng);
        if s.fitness(&t).1 {
            break;
        }
    }
    t
}

/// Customers by increasing x (then y, then index); index order without coordinates.
pub(super) fn left_to_right(s: &Split<'_>, coords: &[Option<[f64; 2]>]) -> Vec<usize> {
    let mut t = s.customers.clone();
    let key = |v: usize| coords.get(v).copied().flatten();
    t.sort_by(|&a, &b| match (key(a), key(b)) {
        (Some(x), Some(y)) => x[0]
            .total_cmp(&y[0])
            .then(x[1].total_cmp(&y[1]))
            .then(a.cmp(&b)),
        _ => a.cmp(&b),
    });
    t
}

/// Parameters of the metaheuristics (the paper's Table 3 grid: population 10 or 20,
/// 50 or 100 iterations).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Meta {
    /// Random seed.
    pub seed: u64,
    /// Population (GA) or number of ants (ACO).
    pub population: usize,
    /// Generations (GA) or iterations (ACO).
    pub iterations: usize,
}

fn order_crossover(a: &[usize], b: &[usize], rng: &mut ChaCha8Rng, slot: &[usize]) -> Vec<usize> {
    let m = a.len();
    if m < 2 || b.len() != m {
        return a.to_vec();
    }
    let mut i = rng.gen_range(0..m);
    let mut j = rng.gen_range(0..m);
    if i > j {
        std::mem::swap(&mut i, &mut j);
    }
    let mut child = vec![usize::MAX; m];
    let mut used = vec![false; m];
    for k in i..=j {
        child[k] = a[k];
        used[slot[a[k]]] = true;
    }
    let mut pos = (j + 1) % m;
    for k in 0..m {
        let g = b[(j + 1 + k) % m];
        if !used[slot[g]] {
            child[pos] = g;
            used[slot[g]] = true;
            pos = (pos + 1) % m;
        }
    }
    child
}

fn mutate(t: &mut Vec<usize>, rng: &mut ChaCha8Rng) {
    let m = t.len();
    if m < 2 {
        return;
    }
    let mut i = rng.gen_range(0..m);
    let mut j = rng.gen_range(0..m);
    let r = rng.gen::<f64>();
    if r < 0.35 {
        if i > j {
            std::mem::swap(&mut i, &mut j);
        }
        t[i..=j].reverse();
    } else if r < 0.7 {
        let v = t.remove(i);
        t.insert(j, v);
    } else if r < 0.85 {
        t.swap(i, j);
    }
}

/// Genetic algorithm: permutation chromosomes, binary tournaments, order crossover (0.9),
/// then one mutation (inversion 0.35, move of one customer 0.35, swap 0.15), one elite;
/// `iterations` generations.
pub(super) fn genetic(s: &Split<'_>, meta: Meta) -> Vec<usize> {
    let mut rng = ChaCha8Rng::seed_from_u64(meta.seed);
    let n = s.customers.iter().copied().max().map_or(0, |x| x + 1);
    let mut slot = vec![0usize; n];
    for (k, &v) in s.customers.iter().enumerate() {
        slot[v] = k;
    }
    let p = meta.population.max(1);
    let mut pop: Vec<(Vec<usize>, i64)> = (0..p)
        .map(|_| {
            let mut t = s.customers.clone();
            t.shuffle(&mut rng);
            let f = s.fitness(&t).0;
            (t, f)
        })
        .collect();
    let best_of = |pop: &[(Vec<usize>, i64)]| {
        pop.iter()
            .min_by_key(|x| x.1)
            .cloned()
            .unwrap_or((Vec::new(), INF))
    };
    let mut best = best_of(&pop);
    for _ in 0..meta.iterations {
        let mut next = vec![best.clone()];
        while next.len() < p {
            let pick = |rng: &mut ChaCha8Rng| {
                let a = &pop[rng.gen_range(0..pop.len())];
                let b = &pop[rng.gen_range(0..pop.len())];
                if a.1 <= b.1 {
                    a.0.clone()
                } else {
                    b.0.clone()
                }
            };
            let a = pick(&mut rng);
            let b = pick(&mut rng);
            let mut child = if rng.gen_bool(0.9) {
                order_crossover(&a, &b, &mut rng, &slot)
            } else {
                a
            };
            mutate(&mut child, &mut rng);
            let f = s.fitness(&child).0;
            next.push((child, f));
        }
        pop = next;
        let b = best_of(&pop);
        if b.1 < best.1 {
            best = b;
        }
    }
    best.0
}

/// Ant colony optimization (MAX-MIN ant system): `population` ants per iteration build
/// giant tours from the depot with probability `tau * (1/d)^3`; pheromone evaporates by
/// 10%, the iteration's best ant deposits `1/length` (the best-so-far tour every fifth
/// iteration), and pheromone stays within `[tau_max / 2n, tau_max]`, `tau_max = 1 / (rho L*)`.
pub(super) fn ant_colony(s: &Split<'_>, meta: Meta) -> Vec<usize> {
    let mut rng = ChaCha8Rng::seed_from_u64(meta.seed);
    let p = s.p;
    let n = p.dist.len();
    let dep = p.depot;
    let rho = 0.1f64;
    let mut best: (Vec<usize>, i64) = (s.customers.clone(), s.fitness(&s.customers).0);
    let bounds = |len: i64| {
        let hi = 1.0 / (rho * len.max(1) as f64);
        (hi / (2.0 * n.max(1) as f64), hi)
    };
    let mut tau = vec![vec![bounds(best.1).1; n]; n];
    let eta: Vec<Vec<f64>> = p
        .dist
        .iter()
        .map(|r| {
            r.iter()
                .map(|&x| (1.0 / (x.max(1) as f64)).powi(3))
                .collect()
        })
        .collect();
    let deposit = |tau: &mut Vec<Vec<f64>>, t: &[usize], amount: f64| {
        let mut prev = dep;
        for &v in t.iter().chain(std::iter::once(&dep)) {
            if let Some(x) = tau.get_mut(prev).and_then(|r| r.get_mut(v)) {
                *x += amount;
            }
            prev = v;
        }
    };
    let ants = meta.population.max(1);
    let mut w = vec![0.0f64; n];
    let get = |m: &Vec<Vec<f64>>, a: usize, b: usize| m.get(a).and_then(|r| r.get(b)).copied();
    for iter in 0..meta.iterations {
        let mut it_best: Option<(Vec<usize>, i64)> = None;
        for _ in 0..ants {
            let mut left = s.customers.clone();
            let mut t = Vec::with_capacity(left.len());
            let mut cur = dep;
            while !left.is_empty() {
                let mut total = 0.0;
                for (k, &v) in left.iter().enumerate() {
                    let x = get(&tau, cur, v).unwrap_or(0.0) * get(&eta, cur, v).unwrap_or(0.0);
                    w[k] = x;
                    total += x;
                }
                let mut r = rng.gen::<f64>() * total;
                let mut pick = left.len() - 1;
                for (k, wk) in w.iter().enumerate().take(left.len()) {
                    if r < *wk {
                        pick = k;
                        break;
                    }
                    r -= wk;
                }
                cur = left.remove(pick);
                t.push(cur);
            }
            let f = s.fitness(&t).0;
            if it_best.as_ref().is_none_or(|b| f < b.1) {
                it_best = Some((t, f));
            }
        }
        for row in tau.iter_mut() {
            for x in row.iter_mut() {
                *x *= 1.0 - rho;
            }
        }
        if let Some((t, f)) = it_best {
            if f < best.1 {
                best = (t.clone(), f);
            }
            if iter % 5 == 4 {
                deposit(&mut tau, &best.0, 1.0 / best.1.max(1) as f64);
            } else {
                deposit(&mut tau, &t, 1.0 / f.max(1) as f64);
            }
        }
        let (lo, hi) = bounds(best.1);
        for row in tau.iter_mut() {
            for x in row.iter_mut() {
                *x = x.clamp(lo, hi);
            }
        }
    }
    best.0
}

/// Improve a giant tour by local search under the optimal split: 2-opt (reverse a segment)
/// and or-opt (move a segment of one to three customers), first improvement, until no move
/// improves the fitness (or a round limit).
fn local_search(s: &Split<'_>, mut t: Vec<usize>) -> (Vec<usize>, i64) {
    let m = t.len();
    let mut best = s.fitness(&t).0;
    for _ in 0..200 {
        let mut improved = false;
        for i in 0..m {
            for j in i + 1..m {
                t[i..=j].reverse();
                let f = s.fitness(&t).0;
                if f < best {
                    best = f;
                    improved = true;
                } else {
                    t[i..=j].reverse();
                }
            }
        }
        for len in 1..=3usize.min(m) {
            for i in 0..=m - len {
                for at in 0..=m - len {
                    if at == i {
                        continue;
                    }
                    let mut c = t.clone();
                    let seg: Vec<usize> = c.drain(i..i + len).collect();
                    for (k, x) in seg.into_iter().enumerate() {
                        c.insert(at + k, x);
                    }
                    let f = s.fitness(&c).0;
                    if f < best {
                        best = f;
                        t = c;
                        improved = true;
                    }
                }
            }
        }
        if !improved {
            break;
        }
    }
    (t, best)
}

/// The giant tour of nearest neighbours from the depot.
fn nearest_neighbour(s: &Split<'_>) -> Vec<usize> {
    let p = s.p;
    let mut left = s.customers.clone();
    let mut at = p.depot;
    let mut t = Vec::with_capacity(left.len());
    while !left.is_empty() {
        let k = (0..left.len())
            .min_by_key(|&k| (d(p, at, left[k]), left[k]))
            .unwrap_or(0);
        at = left.swap_remove(k);
        t.push(at);
    }
    t
}

/// A good feasible solution: local search from the nearest-neighbour tour and from a few
/// seeded random tours; the best feasible routes and their length, `None` when no start
/// fits the fleet. Used as the upper bound of the symbolic method's bound pruning.
pub(crate) fn good_solution(p: &RouteProblem) -> Option<(Vec<Vec<usize>>, i64)> {
    let s = Split::new(p);
    let mut starts = vec![nearest_neighbour(&s)];
    starts.extend((0..4).map(|seed| random_tour(&s, 0x5eed + seed)));
    starts
        .into_iter()
        .map(|t| local_search(&s, t).0)
        .filter_map(|t| s.routes(&t))
        .min_by_key(|r| r.1)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The split of the concatenated optimal routes is the optimum again.
    #[test]
    fn split_recovers_the_optimum() {
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        for case in 0..300 {
            let m = rng.gen_range(1..=7);
            let n = m + 1;
            let dist: Vec<Vec<i64>> = (0..n)
                .map(|i| {
                    (0..n)
                        .map(|j| if i == j { 0 } else { rng.gen_range(1..50) })
                        .collect()
                })
                .collect();
            let mut demand: Vec<i64> = (0..n).map(|_| rng.gen_range(1..6)).collect();
            demand[0] = 0;
            let cvrp = case % 2 == 0;
            let p = RouteProblem {
                dist,
                depot: 0,
                demand,
                capacity: cvrp.then_some(8),
                vehicles: cvrp.then(|| rng.gen_range(2..=m.max(2))),
            };
            let Some((routes, opt)) = super::super::solve_exact(&p) else {
                continue;
            };
            let tour: Vec<usize> = routes
                .iter()
                .flat_map(|r| r[1..r.len() - 1].to_vec())
                .collect();
            let s = Split::new(&p);
            let (_, c) = s
                .routes(&tour)
                .unwrap_or_else(|| panic!("case {case}: infeasible"));
            assert_eq!(c, opt, "case {case}");
        }
    }
}
