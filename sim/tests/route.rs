//! Route planning: parsers (small instances written here, and the shared benchmarks'
//! check values when `../shared/benchmarks` exists), error snapshots, the route checker
//! and its mutation test, the explicit DP against brute force, and the baselines.
//! `UPDATE_SNAPSHOTS=1` rewrites the error snapshots.

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sim::route::{
    check_routes, load_instance, parse_sol, parse_tour, parse_tsplib, solve, solve_exact, Instance,
    Meta, Method, RouteProblem, RouteViolation, SolveError,
};
use std::path::{Path, PathBuf};

fn shared() -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/benchmarks");
    if p.is_dir() {
        Some(p)
    } else {
        eprintln!("skipped: {} not found", p.display());
        None
    }
}

fn load(path: &Path) -> Instance {
    let text = std::fs::read_to_string(path).unwrap();
    match load_instance(&path.display().to_string(), &text) {
        Ok(i) => i,
        Err(e) => panic!("{e}"),
    }
}

fn tour_len(p: &RouteProblem, t: &[usize]) -> i64 {
    let mut l = 0;
    for k in 0..t.len() {
        l += p.dist[t[k]][t[(k + 1) % t.len()]];
    }
    l
}

fn meta(seed: u64) -> Meta {
    Meta {
        seed,
        population: 10,
        iterations: 20,
    }
}

fn budget() -> synth::Budget {
    synth::Budget::unlimited()
}

/// A layout name, which cells it lists (row-major), and a spare flag.
type Layout = (&'static str, Box<dyn Fn(usize, usize) -> bool>, bool);

/// A corrupted solution, a length claim, and the name of the corruption.
type Mutation = (Vec<Vec<usize>>, Option<i64>, &'static str);

#[test]
fn every_explicit_layout_gives_the_same_matrix() {
    let n = 5;
    let m: Vec<Vec<i64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    if i == j {
                        0
                    } else {
                        (3 * (i + j) + i * j) as i64
                    }
                })
                .collect()
        })
        .collect();
    let layouts: [Layout; 9] = [
        ("FULL_MATRIX", Box::new(|_, _| true), true),
        ("UPPER_ROW", Box::new(|i, j| j > i), true),
        ("LOWER_ROW", Box::new(|i, j| j < i), true),
        ("UPPER_DIAG_ROW", Box::new(|i, j| j >= i), true),
        ("LOWER_DIAG_ROW", Box::new(|i, j| j <= i), true),
        // Column layouts: listed column by column; for a symmetric matrix the upper
        // triangle by columns is the lower triangle by rows.
        ("UPPER_COL", Box::new(|i, j| j < i), true),
        ("LOWER_COL", Box::new(|i, j| j > i), true),
        ("UPPER_DIAG_COL", Box::new(|i, j| j <= i), true),
        ("LOWER_DIAG_COL", Box::new(|i, j| j >= i), true),
    ];
    for (name, keep, _) in &layouts {
        let mut w = Vec::new();
        for (i, row) in m.iter().enumerate() {
            for (j, x) in row.iter().enumerate() {
                if keep(i, j) {
                    w.push(x.to_string());
                }
            }
        }
        // Spread the weights over lines of 4 to test that line breaks do not matter.
        let body: Vec<String> = w.chunks(4).map(|c| c.join(" ")).collect();
        let text = format!(
            "NAME : t\nTYPE : TSP\nDIMENSION : {n}\nEDGE_WEIGHT_TYPE : EXPLICIT\nEDGE_WEIGHT_FORMAT : {name}\nEDGE_WEIGHT_SECTION\n{}\nEOF\n",
            body.join("\n")
        );
        let inst = parse_tsplib("t.tsp", &text).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(inst.problem.dist, m, "{name}");
    }
}

#[test]
fn distance_rules_by_hand() {
    // EUC_2D 3-4-5; ATT: sqrt(100 / 10) = 3.16 -> 3 < 3.16 -> 4; CEIL_2D of sqrt(2) = 2.
    let t = |ty: &str, pts: &str| {
        let text = format!(
            "NAME: t\nTYPE: TSP\nDIMENSION: 2\nEDGE_WEIGHT_TYPE: {ty}\nNODE_COORD_SECTION\n{pts}\nEOF\n"
        );
        parse_tsplib("t.tsp", &text).unwrap().problem.dist[0][1]
    };
    assert_eq!(t("EUC_2D", "1 0 0\n2 3 4"), 5);
    assert_eq!(t("EUC_2D", "1 0 0\n2 1 1.2"), 2); // 1.56 rounds up
    assert_eq!(t("ATT", "1 0 0\n2 10 0"), 4);
    assert_eq!(t("ATT", "1 0 0\n2 0 0"), 0);
    assert_eq!(t("CEIL_2D", "1 0 0\n2 1 1"), 2);
    assert_eq!(t("MAN_2D", "1 0 0\n2 3 4"), 7);
    assert_eq!(t("MAX_2D", "1 0 0\n2 3 4"), 4);
    // GEO truncates the degrees: 10.59 is 10 degrees 59 minutes, not 11 degrees.
    // One minute of latitude along a meridian: 6378.388 * (pi / 10800) = 1.855 -> 2.
    assert_eq!(t("GEO", "1 10.00 20.00\n2 10.01 20.00"), 2);
    // 59 minutes: 6378.388 * 59 * pi / 10800 = 109.46 -> (int)(109.46 + 1) = 110.
    assert_eq!(t("GEO", "1 10.00 20.00\n2 10.59 20.00"), 110);
}

#[test]
fn cvrp_sections_and_fleet() {
    let text = "NAME : A-n4-k2\nTYPE : CVRP\nDIMENSION : 4\nEDGE_WEIGHT_TYPE : EUC_2D\nCAPACITY : 10\nNODE_COORD_SECTION\n1 0 0\n2 3 4\n3 6 8\n4 0 5\nDEMAND_SECTION\n1 0\n2 6\n3 6\n4 3\nDEPOT_SECTION\n 1\n -1\nEOF\n";
    let inst = parse_tsplib("a.vrp", text).unwrap();
    let p = &inst.problem;
    assert_eq!(p.capacity, Some(10));
    assert_eq!(p.demand, vec![0, 6, 6, 3]);
    assert_eq!(p.depot, 0);
    assert_eq!(p.vehicles, Some(2));
    let (routes, len) = solve_exact(p).unwrap();
    assert_eq!(check_routes(p, &routes, Some(len)), Ok(len));
    assert_eq!(routes.len(), 2);
    // VEHICLES overrides the name.
    let t2 = text.replace("CAPACITY : 10", "CAPACITY : 10\nVEHICLES : 3");
    assert_eq!(
        parse_tsplib("a.vrp", &t2).unwrap().problem.vehicles,
        Some(3)
    );
    let sol = parse_sol("a.sol", "Route #1: 1 3\nRoute #2: 2\nCost 27\n").unwrap();
    assert_eq!(sol.routes, vec![vec![1, 3], vec![2]]);
    assert_eq!(sol.cost, Some(27));
}

#[test]
fn shared_check_values() {
    let Some(s) = shared() else { return };
    // The tour 1, 2, ..., n.
    for (name, want) in [("burma14", 4562), ("att48", 49840), ("berlin52", 22205)] {
        let inst = load(&s.join(format!("tsplib/{name}.tsp")));
        let t: Vec<usize> = (0..inst.problem.dist.len()).collect();
        assert_eq!(tour_len(&inst.problem, &t), want, "{name}");
    }
    // The published optimal tours.
    for (name, want) in [
        ("att48", 10628),
        ("berlin52", 7542),
        ("eil51", 426),
        ("gr24", 1272),
    ] {
        let inst = load(&s.join(format!("tsplib/{name}.tsp")));
        let path = s.join(format!("tsplib/{name}.opt.tour"));
        let t = parse_tour("t", &std::fs::read_to_string(path).unwrap()).unwrap();
        assert_eq!(tour_len(&inst.problem, &t), want, "{name}");
    }
    // The published CVRP solutions, through the independent checker.
    for (name, want) in [("E-n13-k4", 247), ("P-n16-k8", 450), ("P-n22-k2", 216)] {
        let inst = load(&s.join(format!("cvrp/{name}.vrp")));
        let p = &inst.problem;
        let sol = parse_sol(
            "s",
            &std::fs::read_to_string(s.join(format!("cvrp/{name}.sol"))).unwrap(),
        )
        .unwrap();
        assert_eq!(sol.cost, Some(want));
        let routes: Vec<Vec<usize>> = sol
            .routes
            .iter()
            .map(|r| [vec![0], r.clone(), vec![0]].concat())
            .collect();
        assert_eq!(check_routes(p, &routes, sol.cost), Ok(want), "{name}");
        assert_eq!(p.vehicles, Some(routes.len()), "{name}");
    }
}

#[test]
fn shared_optima_by_explicit_dp() {
    let Some(s) = shared() else { return };
    for (file, want) in [
        ("tsplib/burma14.tsp", 3323),
        ("tsplib/gr17.tsp", 2085),
        ("cvrp/E-n13-k4.vrp", 247),
        ("cvrp/P-n16-k8.vrp", 450),
    ] {
        let inst = load(&s.join(file));
        let (routes, len) = solve_exact(&inst.problem).unwrap();
        assert_eq!(len, want, "{file}");
        assert_eq!(check_routes(&inst.problem, &routes, Some(len)), Ok(want));
    }
}

fn random_problem(rng: &mut ChaCha8Rng, m: usize, cvrp: bool) -> RouteProblem {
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
    RouteProblem {
        dist,
        depot: 0,
        demand,
        capacity: cvrp.then_some(8),
        vehicles: if cvrp {
            Some(rng.gen_range(2..=m.max(2)))
        } else {
            None
        },
    }
}

/// Brute force: every order of the customers and every way to cut it into routes.
fn brute(p: &RouteProblem) -> Option<i64> {
    let cs: Vec<usize> = (1..p.dist.len()).collect();
    let m = cs.len();
    let kmax = match (p.vehicles, p.capacity) {
        (Some(k), _) => k,
        (None, None) => 1,
        (None, Some(_)) => m,
    };
    let mut best: Option<i64> = None;
    let mut perm = cs.clone();
    permute(&mut perm, 0, &mut |t| {
        for cuts in 0u32..(1 << m.saturating_sub(1)) {
            let mut routes = vec![vec![0]];
            for (k, &v) in t.iter().enumerate() {
                if k > 0 && cuts & (1 << (k - 1)) != 0 {
                    routes.last_mut().unwrap().push(0);
                    routes.push(vec![0]);
                }
                routes.last_mut().unwrap().push(v);
            }
            routes.last_mut().unwrap().push(0);
            if routes.len() > kmax {
                continue;
            }
            if let Ok(l) = check_routes(p, &routes, None) {
                best = Some(best.map_or(l, |b: i64| b.min(l)));
            }
        }
    });
    best
}

fn permute(v: &mut Vec<usize>, k: usize, f: &mut dyn FnMut(&[usize])) {
    if k == v.len() {
        f(v);
        return;
    }
    for i in k..v.len() {
        v.swap(k, i);
        permute(v, k + 1, f);
        v.swap(k, i);
    }
}

#[test]
fn explicit_dp_equals_brute_force() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for case in 0..150 {
        let m = rng.gen_range(1..=6);
        let p = random_problem(&mut rng, m, case % 2 == 1);
        let want = brute(&p);
        let got = solve_exact(&p);
        assert_eq!(got.as_ref().map(|g| g.1), want, "case {case}");
        if let Some((routes, len)) = got {
            assert_eq!(check_routes(&p, &routes, Some(len)), Ok(len), "case {case}");
        }
    }
}

#[test]
fn baselines_are_valid_reproducible_and_never_below_the_optimum() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (mut hits, mut tries) = (0usize, 0usize);
    for case in 0..40 {
        let m = rng.gen_range(2..=7);
        let p = random_problem(&mut rng, m, case % 2 == 1);
        let Some((_, opt)) = solve_exact(&p) else {
            continue;
        };
        let coords: Vec<Option<[f64; 2]>> = vec![None; p.dist.len()];
        for method in [Method::Random, Method::LeftToRight, Method::Ga, Method::Aco] {
            let a = match solve(&p, &coords, method, meta(case), budget()) {
                Ok(a) => a,
                // Fixed orders may not fit the fleet; the search methods must.
                Err(SolveError::Infeasible)
                    if matches!(method, Method::LeftToRight | Method::Random) =>
                {
                    continue
                }
                Err(e) => panic!("case {case} {method:?}: {e}"),
            };
            let b = solve(&p, &coords, method, meta(case), budget()).unwrap();
            assert_eq!(
                a.routes, b.routes,
                "case {case} {method:?} is not reproducible"
            );
            assert!(a.length >= opt, "case {case} {method:?} below the optimum");
            assert_eq!(check_routes(&p, &a.routes, Some(a.length)), Ok(a.length));
        }
        // On these tiny instances the searches nearly always reach the optimum.
        for m in [Method::Ga, Method::Aco] {
            let r = solve(
                &p,
                &coords,
                m,
                Meta {
                    seed: 1,
                    population: 20,
                    iterations: 100,
                },
                budget(),
            )
            .unwrap();
            hits += usize::from(r.length == opt);
            tries += 1;
        }
    }
    assert!(
        hits * 10 >= tries * 9,
        "GA/ACO reached the optimum in only {hits} of {tries} runs"
    );
}

#[test]
fn seeds_change_the_search() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let p = random_problem(&mut rng, 12, false);
    let coords = vec![None; p.dist.len()];
    let runs: Vec<Vec<Vec<usize>>> = (0..5)
        .map(|s| {
            solve(&p, &coords, Method::Random, meta(s), budget())
                .unwrap()
                .routes
        })
        .collect();
    assert!(runs.windows(2).any(|w| w[0] != w[1]));
}

#[test]
fn checker_rejects_every_mutation() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut checked = 0;
    for _ in 0..60 {
        let p = random_problem(&mut rng, 6, true);
        let Some((routes, len)) = solve_exact(&p) else {
            continue;
        };
        assert_eq!(check_routes(&p, &routes, Some(len)), Ok(len));
        let n = p.dist.len();
        let r0 = routes[0].clone();
        let mut muts: Vec<Mutation> = Vec::new();
        // Drop a customer.
        let mut m = routes.clone();
        m[0].remove(1);
        if m[0].len() == 2 {
            m.remove(0);
        }
        muts.push((m, None, "missing"));
        // Visit a customer twice.
        let mut m = routes.clone();
        m[0].insert(1, r0[1]);
        muts.push((m, None, "twice"));
        // Not back at the depot.
        let mut m = routes.clone();
        m[0].pop();
        muts.push((m, None, "open"));
        // Start elsewhere.
        let mut m = routes.clone();
        m[0][0] = r0[1];
        muts.push((m, None, "start"));
        // The depot inside a route.
        let mut m = routes.clone();
        m[0].insert(1, 0);
        muts.push((m, None, "depot inside"));
        // A node that does not exist.
        let mut m = routes.clone();
        m[0].insert(1, n + 3);
        muts.push((m, None, "no such node"));
        // An empty extra route.
        let mut m = routes.clone();
        m.push(vec![0, 0]);
        muts.push((m, None, "empty"));
        // A wrong length claim.
        muts.push((routes.clone(), Some(len + 1), "length"));
        // Everything on one route: over capacity (demands total more than 8 here?).
        let all: Vec<usize> = routes
            .iter()
            .flat_map(|r| r[1..r.len() - 1].to_vec())
            .collect();
        let total: i64 = all.iter().map(|&v| p.demand[v]).sum();
        if total > 8 {
            muts.push((
                vec![[vec![0], all.clone(), vec![0]].concat()],
                None,
                "overload",
            ));
        }
        // One route per customer: more routes than vehicles.
        if all.len() > p.vehicles.unwrap_or(usize::MAX) {
            muts.push((all.iter().map(|&v| vec![0, v, 0]).collect(), None, "fleet"));
        }
        for (m, claim, what) in muts {
            assert!(
                check_routes(&p, &m, claim).is_err(),
                "checker accepted mutation `{what}`: {m:?}"
            );
            checked += 1;
        }
    }
    assert!(checked > 300);
    // The variants name the fault.
    let p = RouteProblem {
        dist: vec![vec![0, 1, 1], vec![1, 0, 1], vec![1, 1, 0]],
        depot: 0,
        demand: vec![0, 5, 5],
        capacity: Some(8),
        vehicles: Some(1),
    };
    assert_eq!(
        check_routes(&p, &[vec![0, 1, 2, 0]], None),
        Err(RouteViolation::Overload {
            route: 1,
            load: 10,
            capacity: 8
        })
    );
    assert_eq!(
        check_routes(&p, &[vec![0, 1, 0], vec![0, 2, 0]], None),
        Err(RouteViolation::Fleet {
            routes: 2,
            vehicles: 1
        })
    );
    assert_eq!(
        check_routes(&p, &[vec![0, 1, 0]], None),
        Err(RouteViolation::Missing { node: 2 })
    );
}

#[test]
fn scenario_instances() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let inst = load(&root.join("scenarios/delivery5.toml"));
    assert_eq!(
        inst.labels,
        ["H", "red", "blue", "yellow", "white", "black"]
    );
    let p = &inst.problem;
    // H (1.5, 1.5) -> red box (4, 3) -> red target (3, 9): the first leg and the job.
    let h_red = ((2.5f64).hypot(1.5) * 1000.0).round() as i64;
    assert_eq!(p.dist[0][1], h_red);
    let red_job = ((1.0f64).hypot(6.0) * 1000.0).round() as i64;
    let red_to_blue = ((4.0f64).hypot(7.0) * 1000.0).round() as i64; // (3, 9) -> (7, 2)
    assert_eq!(p.dist[1][2], red_job + red_to_blue);
    assert_ne!(p.dist[1][2], p.dist[2][1], "delivery jobs are asymmetric");
    let coords = inst.coords.clone();
    let ltr = solve(p, &coords, Method::LeftToRight, meta(0), budget()).unwrap();
    assert_eq!(ltr.routes, vec![vec![0, 1, 2, 3, 4, 5, 0]]);
    let (_, opt) = solve_exact(p).unwrap();
    assert!(opt < ltr.length);
    let vrp = load(&root.join("scenarios/vrp10.toml"));
    assert_eq!(vrp.problem.dist.len(), 11);
    assert_eq!(vrp.unit.show(197_400), "197.400");
}

/// The symbolic method (optimal controller in the closed loop) against the explicit dynamic
/// program on random TSP and CVRP instances; its routes pass the independent checker.
#[test]
fn dcs_method_matches_the_explicit_optimum() {
    let mut rng = ChaCha8Rng::seed_from_u64(0xDC5);
    for k in 0..16 {
        let p = random_problem(&mut rng, 3 + k % 4, k % 2 == 1);
        let Some((_, want)) = solve_exact(&p) else {
            assert!(solve(&p, &[], Method::Dcs, meta(0), budget()).is_err());
            continue;
        };
        let s = solve(&p, &[], Method::Dcs, meta(0), budget()).expect("dcs solves");
        assert_eq!(s.length, want, "instance {k}: {p:?}");
        assert_eq!(check_routes(&p, &s.routes, Some(s.length)), Ok(want));
    }
}

fn render(e: &synth::Error) -> String {
    let mut out = String::new();
    let handler =
        miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
            .with_width(100);
    if let Err(err) = handler.render_report(&mut out, e) {
        out = format!("<render failed: {err}>");
    }
    out
}

#[test]
fn bad_instances_have_stable_diagnostics() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/route");
    let update = std::env::var_os("UPDATE_SNAPSHOTS").is_some_and(|v| v == "1");
    let mut files: Vec<PathBuf> = std::fs::read_dir(root.join("bad"))
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    files.sort();
    assert!(files.len() >= 15);
    let mut failures = Vec::new();
    for path in &files {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let text = std::fs::read_to_string(path).unwrap();
        let err = match load_instance(&name, &text) {
            Ok(_) => {
                failures.push(format!("{name}: accepted"));
                continue;
            }
            Err(e) => e,
        };
        let first = err.to_string();
        let loc_ok = first
            .strip_prefix(&format!("{name}:"))
            .and_then(|r| r.split_once(':'))
            .is_some_and(|(l, r)| {
                l.parse::<usize>().is_ok()
                    && r.split_once(':')
                        .is_some_and(|(c, _)| c.parse::<usize>().is_ok())
            });
        if !loc_ok {
            failures.push(format!("{name}: no file:line:col: {first}"));
        }
        let got = format!("{first}\n\n{}", render(&err));
        let snap = root.join("snapshots").join(format!("{name}.txt"));
        if update {
            std::fs::write(&snap, &got).unwrap();
            continue;
        }
        match std::fs::read_to_string(&snap) {
            Ok(want) if want == got => {}
            Ok(want) => failures.push(format!("{name}: changed\n--- want\n{want}\n--- got\n{got}")),
            Err(_) => failures.push(format!("{name}: no snapshot (UPDATE_SNAPSHOTS=1)")),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn fuzzed_instances_never_panic() {
    let base = "NAME : A-n4-k2\nTYPE : CVRP\nDIMENSION : 4\nEDGE_WEIGHT_TYPE : EXPLICIT\nEDGE_WEIGHT_FORMAT : LOWER_ROW\nCAPACITY : 10\nEDGE_WEIGHT_SECTION\n3 4 5 6 7 8\nDEMAND_SECTION\n1 0\n2 6\n3 6\n4 3\nDEPOT_SECTION\n 1\n -1\nEOF\n";
    assert!(parse_tsplib("a.vrp", base).is_ok());
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let toks: Vec<&str> = base.split_whitespace().collect();
    for _ in 0..2000 {
        let mut t: Vec<String> = toks.iter().map(|s| s.to_string()).collect();
        match rng.gen_range(0..4) {
            0 => {
                let k = rng.gen_range(0..t.len());
                t.truncate(k);
            }
            1 => {
                let k = rng.gen_range(0..t.len());
                t[k] = ["-1", "0", "x", "99999999999", ":", "EOF", "1.5"]
                    .choose(&mut rng)
                    .unwrap()
                    .to_string();
            }
            2 => {
                let k = rng.gen_range(0..t.len());
                t.remove(k);
            }
            _ => t.shuffle(&mut rng),
        }
        let _ = parse_tsplib("f.vrp", &t.join("\n"));
    }
}
