//! The Wilcoxon rank-sum (Mann-Whitney) test, two-sided, with midranks for ties: the
//! exact permutation distribution of the rank sum (also with ties, counted over the
//! doubled midranks) for up to [`EXACT_MAX_N`] observations, and the normal approximation
//! with tie and continuity correction (as R's `wilcox.test(exact = FALSE)`).

/// Largest combined sample size for the exact distribution.
pub const EXACT_MAX_N: usize = 60;

/// The result of a rank-sum test.
#[derive(Clone, Debug, PartialEq)]
pub struct RankSum {
    /// Sum of the (mid)ranks of the first sample.
    pub w: f64,
    /// Mann-Whitney `U = W - n1 (n1 + 1) / 2` (R's `W` statistic).
    pub u: f64,
    /// Normal score with tie and continuity correction (0 when every value ties).
    pub z: f64,
    /// Two-sided p-value of the normal approximation.
    pub p_normal: f64,
    /// Two-sided exact p-value (permutation distribution given the ties).
    pub p_exact: Option<f64>,
}

impl RankSum {
    /// The exact p-value when computed, else the normal approximation.
    pub fn p(&self) -> f64 {
        self.p_exact.unwrap_or(self.p_normal)
    }
}

/// Midranks (1-based) of `v`, and the sizes of the groups of ties.
pub fn midranks(v: &[f64]) -> (Vec<f64>, Vec<usize>) {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut ranks = vec![0.0; v.len()];
    let mut ties = Vec::new();
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && v[idx[j + 1]] == v[idx[i]] {
            j += 1;
        }
        let r = (i + j) as f64 / 2.0 + 1.0;
        for &k in &idx[i..=j] {
            ranks[k] = r;
        }
        ties.push(j - i + 1);
        i = j + 1;
    }
    (ranks, ties)
}

/// Standard normal upper tail `P(Z > x)`.
pub fn normal_sf(x: f64) -> f64 {
    0.5 * erfc(x / std::f64::consts::SQRT_2)
}

/// Complementary error function (the Numerical Recipes Chebyshev fit, relative error
/// below 1.2e-7 everywhere: enough for p-values).
pub fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let r = t
        * (-z * z - 1.265_512_23
            + t * (1.000_023_68
                + t * (0.374_091_96
                    + t * (0.096_784_18
                        + t * (-0.186_288_06
                            + t * (0.278_868_07
                                + t * (-1.135_203_98
                                    + t * (1.488_515_87
                                        + t * (-0.822_152_23 + t * 0.170_872_77)))))))))
            .exp();
    if x >= 0.0 {
        r
    } else {
        2.0 - r
    }
}

/// Two-sided Wilcoxon rank-sum test of `x` against `y`.
pub fn rank_sum(x: &[f64], y: &[f64]) -> RankSum {
    let n1 = x.len();
    let n2 = y.len();
    let n = n1 + n2;
    let all: Vec<f64> = x.iter().chain(y).copied().collect();
    let (ranks, ties) = midranks(&all);
    let w: f64 = ranks.iter().take(n1).sum();
    let u = w - (n1 * (n1 + 1)) as f64 / 2.0;
    let (nf, n1f, n2f) = (n as f64, n1 as f64, n2 as f64);
    let mean = n1f * (nf + 1.0) / 2.0;
    let tie: f64 = ties.iter().map(|&t| (t * t * t - t) as f64).sum();
    let var = if n > 1 {
        n1f * n2f / 12.0 * ((nf + 1.0) - tie / (nf * (nf - 1.0)))
    } else {
        0.0
    };
    let (z, p_normal) = if var > 0.0 {
        let diff = w - mean;
        let corr = 0.5 * diff.signum();
        let z = (diff - corr) / var.sqrt();
        (z, (2.0 * normal_sf(z.abs())).min(1.0))
    } else {
        (0.0, 1.0)
    };
    let p_exact = (n1 > 0 && n2 > 0 && n <= EXACT_MAX_N).then(|| {
        // Doubled midranks are integers; count the n1-subsets by doubled rank sum.
        let r2: Vec<usize> = ranks.iter().map(|r| (r * 2.0).round() as usize).collect();
        let smax: usize = r2.iter().sum();
        let mut ways = vec![vec![0.0f64; smax + 1]; n1 + 1];
        ways[0][0] = 1.0;
        for &r in &r2 {
            for k in (1..=n1).rev() {
                let (lo, hi) = ways.split_at_mut(k);
                let (prev, cur) = (&lo[k - 1], &mut hi[0]);
                for s in (r..=smax).rev() {
                    cur[s] += prev[s - r];
                }
            }
        }
        let total: f64 = ways[n1].iter().sum();
        let w2 = (w * 2.0).round() as usize;
        let le: f64 = ways[n1].iter().take(w2 + 1).sum();
        let ge: f64 = ways[n1].iter().skip(w2).sum();
        (2.0 * le.min(ge) / total).min(1.0)
    });
    RankSum {
        w,
        u,
        z,
        p_normal,
        p_exact,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force: every n1-subset of the pooled midranks.
    fn brute(x: &[f64], y: &[f64]) -> f64 {
        let all: Vec<f64> = x.iter().chain(y).copied().collect();
        let (ranks, _) = midranks(&all);
        let n = all.len();
        let w: f64 = ranks.iter().take(x.len()).sum();
        let (mut le, mut ge, mut total) = (0u64, 0u64, 0u64);
        for mask in 0u32..(1 << n) {
            if mask.count_ones() as usize != x.len() {
                continue;
            }
            let s: f64 = (0..n)
                .filter(|i| mask & (1 << i) != 0)
                .map(|i| ranks[i])
                .sum();
            total += 1;
            if s <= w + 1e-9 {
                le += 1;
            }
            if s >= w - 1e-9 {
                ge += 1;
            }
        }
        (2.0 * le.min(ge) as f64 / total as f64).min(1.0)
    }

    #[test]
    fn textbook_values() {
        // Complete separation of 3 and 3: P(W <= 6) = 1/20, two-sided 0.1.
        let r = rank_sum(&[1.0, 2.0, 3.0], &[4.0, 5.0, 6.0]);
        assert_eq!(r.w, 6.0);
        assert!((r.p_exact.unwrap() - 0.1).abs() < 1e-12);
        // R's documentation example (Hollander & Wolfe, p. 69): W = 35, one-sided
        // p = 0.1272, so two-sided 0.2544.
        let x = [0.80, 0.83, 1.89, 1.04, 1.45, 1.38, 1.91, 1.64, 0.73, 1.46];
        let y = [1.15, 0.88, 0.90, 0.74, 1.21];
        let r = rank_sum(&x, &y);
        assert_eq!(r.u, 35.0);
        assert!((r.p_exact.unwrap() - 0.2544).abs() < 1e-3, "{r:?}");
        // Normal approximation by hand: 1..4 against 5..8, W = 10, mean 18, var 12,
        // z = (10 - 18 + 0.5) / sqrt(12) = -2.1651, p = 0.03038 (R, exact = FALSE).
        let r = rank_sum(&[1.0, 2.0, 3.0, 4.0], &[5.0, 6.0, 7.0, 8.0]);
        assert!((r.z + 2.1651).abs() < 1e-4);
        assert!((r.p_normal - 0.03038).abs() < 1e-4, "{r:?}");
        // 10 against 10 completely separated: exact 2 / C(20, 10).
        let a: Vec<f64> = (0..10).map(f64::from).collect();
        let b: Vec<f64> = (10..20).map(f64::from).collect();
        let r = rank_sum(&a, &b);
        assert!((r.p_exact.unwrap() - 2.0 / 184_756.0).abs() < 1e-15);
    }

    #[test]
    fn ties() {
        // Midranks: 1, 2.5, 2.5, 4 with one tie group of 2.
        let (r, t) = midranks(&[3.0, 5.0, 5.0, 7.0]);
        assert_eq!(r, vec![1.0, 2.5, 2.5, 4.0]);
        assert_eq!(t, vec![1, 2, 1]);
        // Everything tied: no evidence at all.
        let r = rank_sum(&[2.0, 2.0, 2.0], &[2.0, 2.0]);
        assert_eq!(r.p_normal, 1.0);
        assert_eq!(r.p_exact, Some(1.0));
        // Tie-corrected variance by hand: x = 1,2,2 y = 2,3 -> ranks 1, 3, 3 | 3, 5,
        // W = 7, mean 9, var = 3*2/12 * (6 - (27 - 3) / 20) = 2.4.
        let r = rank_sum(&[1.0, 2.0, 2.0], &[2.0, 3.0]);
        assert_eq!(r.w, 7.0);
        assert!((r.z - (-1.5 / 2.4f64.sqrt())).abs() < 1e-12);
    }

    #[test]
    fn exact_matches_brute_force() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for _ in 0..300 {
            let n1 = rng.gen_range(1..=6);
            let n2 = rng.gen_range(1..=6);
            let x: Vec<f64> = (0..n1).map(|_| f64::from(rng.gen_range(0..5))).collect();
            let y: Vec<f64> = (0..n2).map(|_| f64::from(rng.gen_range(0..5))).collect();
            let r = rank_sum(&x, &y);
            let b = brute(&x, &y);
            assert!((r.p_exact.unwrap() - b).abs() < 1e-12, "{x:?} {y:?}");
        }
    }

    #[test]
    fn erfc_values() {
        assert!((erfc(0.0) - 1.0).abs() < 1e-7);
        assert!((erfc(1.0) - 0.157_299_207).abs() < 1e-7);
        assert!((erfc(-1.0) - 1.842_700_793).abs() < 1e-7);
        assert!((normal_sf(1.959_964) - 0.025).abs() < 1e-7);
    }
}
