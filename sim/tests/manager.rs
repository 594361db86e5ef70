//! The free multi-UAV mission manager ([`sim::manager_text`]) against a deliberately simple
//! explicit-state check, on small scenarios built here (2 UAVs, 2 or 3 boxes).
//!
//! The check explores the closed loop of the synthesized controller from the initial state
//! under every arrival input, with its own semantics of the mission (written from the
//! documented meaning of the choice `c[i]`: 0 wait, 1 go on, `j + 1` fetch job `j`) and its
//! own geometry (locations from the scenario, not from the model's tables). It checks:
//!
//! - differential: the model's next-state functions give exactly the explicit successor;
//! - safety: the reservations (location, and destination while flying) of two UAVs never
//!   meet, no two UAVs swap, a UAV only fetches a box nobody holds and nobody delivered,
//!   and a loaded UAV flies to the target of its box's colour;
//! - liveness: no fair cycle avoids the goal (fair: every UAV that flies on the cycle also
//!   arrives on it), so every box is delivered and every UAV comes home whenever flights
//!   end; and the goal is reached.
//!
//! Mutations: the same check catches a manager synthesized without the mutual-exclusion
//! invariant, and a corrupted controller that never sends an empty UAV home.

use sim::{
    jobs, locations, manager_text, mission_model, parse_scenario, ManagerKind, Scenario,
    Synthesized,
};
use std::collections::HashMap;
use synth::{CompiledDag, Packed};

/// Two UAVs; `boxes` are `(colour, x, y)`; targets red and blue.
fn scenario(boxes: &[(&str, f64, f64)]) -> Scenario {
    let mut t = String::from(
        "name = \"small\"\n[arena]\nsize = [16.0, 12.0]\nceiling = 12.0\nhome = [8.0, 1.5]\n\
         [[uav]]\nstart = [4.0, 1.5]\naltitude = 2.0\n[[uav]]\nstart = [8.0, 1.5]\naltitude = 5.75\n\
         [[target]]\ncolor = \"red\"\npos = [8.0, 10.0]\n[[target]]\ncolor = \"blue\"\npos = [13.0, 10.0]\n",
    );
    for (c, x, y) in boxes {
        t.push_str(&format!("[[box]]\ncolor = \"{c}\"\npos = [{x}, {y}]\n"));
    }
    match parse_scenario("small.toml", &t) {
        Ok(sc) => sc,
        Err(e) => panic!("{e:?}"),
    }
}

/// The explicit state: per UAV its job (0 none, `j` = job `j`), where it stands (0 pad, 1 at
/// its box, `2 + k` at end place `k`), whether it flies; per job whether it is done.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
struct St {
    job: Vec<usize>,
    wh: Vec<usize>,
    mv: Vec<bool>,
    dn: Vec<bool>,
}

/// The scenario's geometry as the check sees it (from the scenario, not the model).
struct Geo {
    n: usize,
    /// Per box: its location index and the location of the target of its colour.
    boxes: Vec<(usize, usize)>,
    /// The places a UAV can stand after a delivery: the targets' location indices.
    places: Vec<usize>,
}

impl Geo {
    fn new(sc: &Scenario) -> Geo {
        let loc = locations(sc);
        let boxes = sc
            .boxes
            .iter()
            .enumerate()
            .map(|(b, x)| {
                let t = sc.targets.iter().position(|t| t.color == x.color).unwrap();
                (loc.box0 + b, loc.target0 + t)
            })
            .collect();
        Geo {
            n: sc.uavs.len(),
            boxes,
            places: (loc.target0..loc.waypoint0).collect(),
        }
    }

    fn here(&self, s: &St, i: usize) -> usize {
        match s.wh[i] {
            0 => i,
            1 => self.boxes[s.job[i] - 1].0,
            w => self.places[w - 2],
        }
    }

    fn dst(&self, s: &St, i: usize) -> usize {
        if !s.mv[i] {
            self.here(s, i)
        } else if s.job[i] == 0 {
            i
        } else if s.wh[i] == 1 {
            self.boxes[s.job[i] - 1].1
        } else {
            self.boxes[s.job[i] - 1].0
        }
    }

    fn goal(&self, s: &St) -> bool {
        s.dn.iter().all(|d| *d) && (0..self.n).all(|i| s.job[i] == 0 && s.wh[i] == 0 && !s.mv[i])
    }

    /// The state invariants; `Err` says which one failed.
    fn check_state(&self, s: &St) -> Result<(), String> {
        for i in 0..self.n {
            for j in i + 1..self.n {
                let a = [self.here(s, i), self.dst(s, i)];
                let b = [self.here(s, j), self.dst(s, j)];
                if a.iter().any(|x| b.contains(x)) {
                    return Err(format!("UAVs {i} and {j} share a location: {a:?} {b:?}"));
                }
                if s.job[i] > 0 && s.job[i] == s.job[j] {
                    return Err(format!("UAVs {i} and {j} both hold job {}", s.job[i]));
                }
            }
            if s.job[i] > 0 && s.dn[s.job[i] - 1] {
                return Err(format!("UAV {i} holds the delivered box {}", s.job[i]));
            }
        }
        Ok(())
    }

    /// The explicit successor under choices `c` and arrivals `arr`; `Err` for a choice the
    /// manager must never make.
    fn next(&self, s: &St, c: &[usize], arr: &[bool]) -> Result<St, String> {
        let mut t = s.clone();
        for i in 0..self.n {
            if s.mv[i] {
                if !arr[i] {
                    continue;
                }
                t.mv[i] = false;
                if s.job[i] == 0 {
                    t.wh[i] = 0;
                } else if s.wh[i] == 1 {
                    let (_, target) = self.boxes[s.job[i] - 1];
                    t.dn[s.job[i] - 1] = true;
                    t.job[i] = 0;
                    t.wh[i] = 2 + self.places.iter().position(|p| *p == target).unwrap();
                } else {
                    t.wh[i] = 1;
                }
            } else {
                match c[i] {
                    0 => {}
                    1 => t.mv[i] = !(s.job[i] == 0 && s.wh[i] == 0),
                    j => {
                        let b = j - 1;
                        if s.job[i] != 0 {
                            return Err(format!("UAV {i} holds job {} and picks {b}", s.job[i]));
                        }
                        let held = (0..self.n).any(|k| k != i && s.job[k] == b);
                        if b > self.boxes.len() || s.dn[b - 1] || held {
                            return Err(format!("UAV {i} picks box {b}, which is not waiting"));
                        }
                        t.job[i] = b;
                        t.mv[i] = true;
                    }
                }
            }
        }
        // No swaps: UAV i flies to where j is while j flies to where i is.
        for i in 0..self.n {
            for j in 0..self.n {
                if i != j
                    && t.mv[i]
                    && t.mv[j]
                    && self.dst(&t, i) == self.here(&t, j)
                    && self.dst(&t, j) == self.here(&t, i)
                {
                    return Err(format!("UAVs {i} and {j} swap"));
                }
            }
        }
        Ok(t)
    }
}

/// The synthesized manager as a step function over explicit states.
struct Manager {
    syn: Synthesized,
    next: CompiledDag,
}

impl Manager {
    fn new(text: &str) -> Manager {
        let syn = Synthesized::build("manager", text).unwrap();
        let funcs: Vec<_> = syn.game.latches.iter().map(|l| l.func.clone()).collect();
        let next = CompiledDag::new(&syn.game.engine, &funcs);
        Manager { syn, next }
    }

    fn put(&self, a: &mut Packed, name: &str, v: i64) {
        a.encode(self.syn.signal(name).unwrap(), v);
    }

    fn get(&self, a: &Packed, name: &str) -> i64 {
        a.decode(self.syn.signal(name).unwrap())
    }

    fn bits(&self, name: &str) -> usize {
        (0..)
            .take_while(|k| self.syn.signal(&format!("{name}[{k}]")).is_some())
            .count()
    }

    fn encode(&self, s: &St, a: &mut Packed) {
        let (bj, bw) = (self.bits("jb[0]"), self.bits("wb[0]"));
        for i in 0..s.job.len() {
            for k in 0..bj {
                self.put(a, &format!("jb[{i}][{k}]"), ((s.job[i] >> k) & 1) as i64);
            }
            for k in 0..bw {
                self.put(a, &format!("wb[{i}][{k}]"), ((s.wh[i] >> k) & 1) as i64);
            }
            self.put(a, &format!("mv[{i}]"), i64::from(s.mv[i]));
        }
        for (j, d) in s.dn.iter().enumerate() {
            self.put(a, &format!("dn[{j}]"), i64::from(*d));
        }
    }

    fn decode(&self, a: &Packed, n: usize, nj: usize) -> St {
        let num = |name: String, w: usize| {
            (0..w)
                .map(|k| (self.get(a, &format!("{name}[{k}]")) as usize) << k)
                .sum()
        };
        let (bj, bw) = (self.bits("jb[0]"), self.bits("wb[0]"));
        St {
            job: (0..n).map(|i| num(format!("jb[{i}]"), bj)).collect(),
            wh: (0..n).map(|i| num(format!("wb[{i}]"), bw)).collect(),
            mv: (0..n)
                .map(|i| self.get(a, &format!("mv[{i}]")) != 0)
                .collect(),
            dn: (0..nj)
                .map(|j| self.get(a, &format!("dn[{j}]")) != 0)
                .collect(),
        }
    }

    /// The controller's choices, and the model's own successor.
    fn step(&self, s: &St, arr: &[bool]) -> (Vec<usize>, St) {
        let mut a = self.syn.packed();
        self.encode(s, &mut a);
        for (i, x) in arr.iter().enumerate() {
            self.put(&mut a, &format!("arr[{i}]"), i64::from(*x));
        }
        self.syn.compiled.apply(&mut a);
        let c = (0..arr.len())
            .map(|i| self.get(&a, &format!("c[{i}]")) as usize)
            .collect();
        let mut b = a.clone();
        for (k, l) in self.syn.game.latches.iter().enumerate() {
            b.set(l.cur, self.next.eval(k, &a));
        }
        (c, self.decode(&b, arr.len(), s.dn.len()))
    }
}

/// How the controller is corrupted for the mutation tests.
#[derive(Clone, Copy, PartialEq)]
enum Corrupt {
    None,
    /// An empty UAV away from its pad never flies home (waits instead).
    NeverHome,
}

/// Explore the closed loop; `Err` describes the first failure. Returns the number of
/// reachable states.
fn check(sc: &Scenario, m: &Manager, corrupt: Corrupt) -> Result<usize, String> {
    let g = Geo::new(sc);
    let n = g.n;
    let nj = jobs(sc).fetch.len();
    let init = St {
        job: vec![0; n],
        wh: vec![0; n],
        mv: vec![false; n],
        dn: vec![false; nj],
    };
    let mut index: HashMap<St, usize> = HashMap::new();
    let mut states = vec![init.clone()];
    index.insert(init, 0);
    // Edges: (from, to, arrivals).
    let mut edges: Vec<(usize, usize, Vec<bool>)> = Vec::new();
    let mut k = 0;
    while k < states.len() {
        let s = states[k].clone();
        g.check_state(&s).map_err(|e| format!("{e} in {s:?}"))?;
        if g.goal(&s) {
            k += 1;
            continue;
        }
        for bits in 0..1u32 << n {
            let arr: Vec<bool> = (0..n).map(|i| bits >> i & 1 == 1).collect();
            let (mut c, model_next) = m.step(&s, &arr);
            if corrupt == Corrupt::NeverHome {
                for (i, ci) in c.iter_mut().enumerate() {
                    if !s.mv[i] && s.job[i] == 0 && s.wh[i] != 0 && *ci == 1 {
                        *ci = 0;
                    }
                }
            }
            let t = g
                .next(&s, &c, &arr)
                .map_err(|e| format!("{e} in {s:?} with {arr:?}"))?;
            if corrupt == Corrupt::None && t != model_next {
                return Err(format!(
                    "model successor {model_next:?} != explicit {t:?} from {s:?}, c {c:?}, arr {arr:?}"
                ));
            }
            let id = *index.entry(t.clone()).or_insert_with(|| {
                states.push(t);
                states.len() - 1
            });
            edges.push((k, id, arr));
        }
        k += 1;
    }
    if !states.iter().any(|s| g.goal(s)) {
        return Err("the goal is never reached".into());
    }
    // Fair cycles avoiding the goal: within each strongly connected set of non-goal states
    // (mutual reachability), every UAV is idle somewhere or arrives on an inner edge.
    let v = states.len();
    let mut succ = vec![Vec::new(); v];
    for (a, b, _) in &edges {
        if !g.goal(&states[*b]) {
            succ[*a].push(*b);
        }
    }
    let reach: Vec<Vec<bool>> = (0..v)
        .map(|s| {
            let mut seen = vec![false; v];
            let mut stack = succ[s].clone();
            while let Some(x) = stack.pop() {
                if !std::mem::replace(&mut seen[x], true) {
                    stack.extend(&succ[x]);
                }
            }
            seen
        })
        .collect();
    for s in 0..v {
        if g.goal(&states[s]) || !reach[s][s] {
            continue;
        }
        let scc: Vec<usize> = (0..v).filter(|&t| reach[s][t] && reach[t][s]).collect();
        let fair = (0..n).all(|i| {
            scc.iter().any(|&t| !states[t].mv[i])
                || edges.iter().any(|(a, b, arr)| {
                    arr[i] && states[*a].mv[i] && scc.contains(a) && scc.contains(b)
                })
        });
        if fair {
            return Err(format!(
                "a fair cycle avoids the goal through {:?}",
                states[s]
            ));
        }
    }
    Ok(v)
}

fn small_scenarios() -> Vec<Scenario> {
    vec![
        // Two red boxes: both UAVs want the one red target.
        scenario(&[("red", 4.0, 5.0), ("red", 12.0, 5.0)]),
        // Three boxes, two colours.
        scenario(&[("red", 4.0, 5.0), ("blue", 8.0, 5.0), ("red", 12.0, 5.0)]),
    ]
}

#[test]
fn free_manager_is_safe_and_live_on_small_scenarios() {
    for sc in small_scenarios() {
        let m = Manager::new(&manager_text(&sc));
        let states = check(&sc, &m, Corrupt::None).unwrap_or_else(|e| panic!("{e}"));
        eprintln!("{} boxes: {states} reachable states", sc.boxes.len());
        assert!(states >= 8, "{states} states");
    }
}

#[test]
fn the_check_catches_a_manager_without_mutual_exclusion() {
    let sc = &small_scenarios()[0];
    let text = manager_text(sc);
    let clause = "forall i in 0..NQ : forall j in i + 1..NQ : forall l in 0..NL : not (holds[i][l] and holds[j][l]);";
    assert!(text.contains(clause));
    let m = Manager::new(&text.replace(clause, ""));
    let e = check(sc, &m, Corrupt::None).expect_err("must be caught");
    assert!(e.contains("share a location"), "{e}");
}

#[test]
fn the_check_catches_a_controller_that_never_flies_home() {
    let sc = &small_scenarios()[0];
    let m = Manager::new(&manager_text(sc));
    let e = check(sc, &m, Corrupt::NeverHome).expect_err("must be caught");
    assert!(
        e.contains("fair cycle") || e.contains("never reached"),
        "{e}"
    );
}

#[test]
fn waypoints_are_jobs_too() {
    // One box and two waypoints for two UAVs: the model is realizable, and its closed loop
    // from the initial state reaches the goal when every flight ends at once.
    let mut sc = scenario(&[("red", 4.0, 5.0)]);
    sc.waypoints = vec![[4.0, 8.0], [12.0, 8.0]];
    let syn = Synthesized::build("manager", &manager_text(&sc)).unwrap();
    let mut m = sim::MissionController::manager(syn, jobs(&sc), 2).unwrap();
    for _ in 0..60 {
        if m.done() {
            break;
        }
        let v = m.view();
        let arr: Vec<bool> = v.pos.iter().zip(&v.dst).map(|(p, d)| p != d).collect();
        assert!(m.step(&arr), "{}", m.describe());
    }
    assert!(m.done(), "{}", m.describe());
}

#[test]
fn the_manager_kind_selects_the_model() {
    let sc = &small_scenarios()[0];
    assert_eq!(sc.manager, ManagerKind::Free);
    assert!(mission_model(sc).contains("the free mission manager"));
    let path = format!("{}/../scenarios/collab3.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(path).unwrap() + "\n[manager]\nkind = \"routes\"\n";
    let routes = parse_scenario("r.toml", &text).unwrap();
    assert_eq!(routes.manager, ManagerKind::Routes);
    assert!(mission_model(&routes).contains("over fixed routes"));
    let bad = parse_scenario("b.toml", &text.replace("\"routes\"", "\"fast\"")).unwrap_err();
    assert!(format!("{bad:?}").contains("fast"), "{bad:?}");
}

/// Sizes and times of the free manager's synthesis (`SCEN=path MODEL=path`, prints only).
#[test]
#[ignore]
fn measure() {
    use synth::{encode, parse_model, synthesize, triangulate_with, Budget, Extraction};
    let path = std::env::var("SCEN").unwrap_or("../scenarios/collab3.toml".into());
    let text = std::fs::read_to_string(&path).unwrap();
    let sc = parse_scenario(&path, &text).unwrap();
    let m = std::env::var("MODEL")
        .map(|p| std::fs::read_to_string(p).unwrap())
        .unwrap_or_else(|_| manager_text(&sc));
    let model = parse_model("m", &m).unwrap();
    let game = encode::<synth::Biodivine>(&model, Budget::unlimited()).unwrap();
    let t = std::time::Instant::now();
    let sol = synthesize(&game, &synth::SynthOptions::default()).unwrap();
    eprintln!(
        "realizable {} in {:.2} s: {:?}",
        sol.realizable,
        t.elapsed().as_secs_f64(),
        sol.stats
    );
    for how in [Extraction::Preferred, Extraction::Minimal] {
        let t = std::time::Instant::now();
        let ctl = triangulate_with(&game, &sol, how).unwrap();
        let c = synth::CompiledController::new(&ctl, &game.engine);
        eprintln!(
            "{how:?}: {} nodes in {:.2} s",
            c.node_count(),
            t.elapsed().as_secs_f64()
        );
    }
}
