//! An explicit dynamic program (Held-Karp over subsets, then a set partition for several
//! routes): the exact reference the symbolic method is compared with. It is exponential
//! in the number of customers and refuses more than [`EXACT_MAX_CUSTOMERS`].

use super::dcs::RouteProblem;
use super::heur::fleet;

/// Largest number of customers the explicit program takes (2^18 · 18 table entries).
pub const EXACT_MAX_CUSTOMERS: usize = 18;

const INF: i64 = i64::MAX / 4;

/// The optimal routes (each from the depot back to the depot) and their length, or
/// `None` when the instance is too large or infeasible.
pub fn solve_exact(p: &RouteProblem) -> Option<(Vec<Vec<usize>>, i64)> {
    let n = p.dist.len();
    let dep = p.depot;
    let cs: Vec<usize> = (0..n).filter(|&v| v != dep).collect();
    let m = cs.len();
    if m == 0 {
        return Some((Vec::new(), 0));
    }
    if m > EXACT_MAX_CUSTOMERS || dep >= n || p.dist.iter().any(|r| r.len() != n) {
        return None;
    }
    let d = |a: usize, b: usize| p.dist[a][b];
    let full = (1usize << m) - 1;
    let cap = p.capacity.unwrap_or(i64::MAX);
    let dem: Vec<i64> = cs
        .iter()
        .map(|&v| p.demand.get(v).copied().unwrap_or(0))
        .collect();
    let mut load = vec![0i64; full + 1];
    for s in 1..=full {
        let low = s.trailing_zeros() as usize;
        load[s] = load[s & (s - 1)] + dem[low];
    }
    // g[s * m + j]: shortest path from the depot through exactly the customers of s,
    // ending at customer j (in s); only loads within the capacity.
    let mut g = vec![INF; (full + 1) * m];
    for j in 0..m {
        if dem[j] <= cap {
            g[(1 << j) * m + j] = d(dep, cs[j]);
        }
    }
    for s in 1..=full {
        if load[s] > cap {
            continue;
        }
        for j in 0..m {
            let gj = g[s * m + j];
            if gj >= INF {
                continue;
            }
            for k in 0..m {
                if s & (1 << k) != 0 {
                    continue;
                }
                let t = s | (1 << k);
                if load[t] > cap {
                    continue;
                }
                let c = gj + d(cs[j], cs[k]);
                if c < g[t * m + k] {
                    g[t * m + k] = c;
                }
            }
        }
    }
    let close = |s: usize| -> (i64, usize) {
        let mut best = (INF, 0);
        for j in 0..m {
            if s & (1 << j) != 0 && g[s * m + j] < INF {
                let c = g[s * m + j] + d(cs[j], dep);
                if c < best.0 {
                    best = (c, j);
                }
            }
        }
        best
    };
    let path = |s: usize| -> Vec<usize> {
        let (_, mut j) = close(s);
        let mut set = s;
        let mut rev = vec![cs[j]];
        while set.count_ones() > 1 {
            let rest = set & !(1 << j);
            let want = g[set * m + j];
            let Some(i) = (0..m).find(|&i| {
                rest & (1 << i) != 0
                    && g[rest * m + i] < INF
                    && g[rest * m + i] + d(cs[i], cs[j]) == want
            }) else {
                break;
            };
            rev.push(cs[i]);
            set = rest;
            j = i;
        }
        let mut r = vec![dep];
        r.extend(rev.into_iter().rev());
        r.push(dep);
        r
    };
    let kmax = fleet(p, m).min(m);
    if kmax == 1 {
        let (c, _) = close(full);
        return (c < INF).then(|| (vec![path(full)], c));
    }
    let cost: Vec<i64> = (0..=full)
        .map(|s| if s == 0 { 0 } else { close(s).0 })
        .collect();
    // f[k][s]: best cover of s by at most k routes; choice 0 = "as with k - 1 routes".
    let mut f_prev = vec![INF; full + 1];
    f_prev[0] = 0;
    let mut choices: Vec<Vec<u32>> = Vec::new();
    for k in 1..=kmax {
        let last = k == kmax;
        let mut f = f_prev.clone();
        let mut ch = vec![0u32; full + 1];
        for s in 1..=full {
            if last && s != full {
                continue;
            }
            let low = s & s.wrapping_neg();
            let rest = s ^ low;
            let mut sub = rest;
            loop {
                let t = sub | low;
                let c = cost[t];
                if c < INF {
                    let r = f_prev[s ^ t];
                    if r < INF && c + r < f[s] {
                        f[s] = c + r;
                        ch[s] = t as u32;
                    }
                }
                if sub == 0 {
                    break;
                }
                sub = (sub - 1) & rest;
            }
        }
        choices.push(ch);
        f_prev = f;
    }
    let total = f_prev[full];
    if total >= INF {
        return None;
    }
    let mut routes = Vec::new();
    let mut s = full;
    let mut k = kmax;
    while s != 0 && k > 0 {
        let t = choices[k - 1][s] as usize;
        if t != 0 {
            routes.push(path(t));
            s ^= t;
        }
        k -= 1;
    }
    Some((routes, total))
}
