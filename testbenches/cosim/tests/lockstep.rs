//! Lockstep, VCD and registry checks. The software-only tests run everywhere; the tests of
//! the built-in C and Verilated controllers need the `native` feature (`make verilate`).

use cosim::{Choice, Lanes, Lockstep, Log, Setup, SharedLog, SoftwareModel};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sim::{parse_scenario, simulate, Evaluator, SimOptions, SoftwareEvaluator, Synthesized};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use synth::{Packed, Var};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn model(name: &str) -> Synthesized {
    let text = std::fs::read_to_string(root().join("models").join(name)).unwrap();
    Synthesized::build(name, &text).unwrap()
}

fn scenario(name: &str) -> sim::Scenario {
    let p = root().join("scenarios").join(name);
    parse_scenario(name, &std::fs::read_to_string(p).unwrap()).unwrap()
}

/// A corrupted software controller: flips one controllable bit whenever the first input
/// bit is set.
#[derive(Debug)]
struct Corrupt {
    ctl: SoftwareEvaluator,
    input: Var,
    control: Var,
}

impl Corrupt {
    fn of(syn: &Synthesized) -> Self {
        Corrupt {
            ctl: SoftwareEvaluator(syn.compiled.clone()),
            input: syn.game.inputs[0],
            control: syn.game.controls[0].var,
        }
    }
}

impl Evaluator for Corrupt {
    fn name(&self) -> &str {
        "corrupt"
    }
    fn apply(&mut self, a: &mut Packed) {
        self.ctl.apply(a);
        if a.get(self.input) {
            a.set(self.control, !a.get(self.control));
        }
    }
}

/// One implementation in a lockstep.
type Lane = Box<dyn Evaluator>;

fn software(syn: &Synthesized) -> Lane {
    Box::new(SoftwareEvaluator(syn.compiled.clone()))
}

/// Drive a lockstep like the mission manager does (control, software next state, advance)
/// for `ticks`, on seeded random inputs. The loop's state is also drawn at random every tick
/// (a random walk from reset would get stuck outside the winning region, where it no longer
/// reaches every state), so the comb lanes are compared on random states; the seq lanes run
/// their own trajectory beside the shadow from reset, on the same random inputs.
fn drive(ls: &mut Lockstep, syn: &Synthesized, ticks: usize, seed: u64) -> usize {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut model = SoftwareModel::new(syn);
    let mut a = model.reset_state().clone();
    ls.reset();
    for t in 0..ticks {
        for l in &syn.game.latches {
            a.set(l.cur, rng.gen());
        }
        for v in &syn.game.inputs {
            a.set(*v, rng.gen());
        }
        ls.apply(&mut a);
        model.step(&mut a);
        ls.advance(&mut a);
        if ls.halted() {
            return t;
        }
    }
    ticks
}

fn new_log() -> SharedLog {
    Arc::new(Mutex::new(Log::default()))
}

fn comb_only(primary: Box<dyn Evaluator>, comb: Vec<Box<dyn Evaluator>>) -> Lanes {
    Lanes {
        primary,
        primary_seq: false,
        comb,
        seq: vec![],
    }
}

#[test]
fn software_lockstep_agrees_with_itself_and_catches_a_corrupted_lane() {
    let syn = model("counter.ctrln");
    // Identical lanes: no mismatch in 2,000 ticks.
    let log = new_log();
    let lanes = comb_only(software(&syn), vec![software(&syn)]);
    let mut ls = Lockstep::new("mission", &syn, 1, lanes, log.clone());
    assert_eq!(drive(&mut ls, &syn, 2000, 1), 2000);
    assert_eq!(log.lock().unwrap().mismatches, 0);
    // A corrupted comb lane is caught, with tick, inputs and the differing bit.
    let log = new_log();
    let lanes = comb_only(software(&syn), vec![Box::new(Corrupt::of(&syn))]);
    let mut ls = Lockstep::new("mission", &syn, 1, lanes, log.clone());
    let stopped = drive(&mut ls, &syn, 2000, 1);
    assert!(stopped < 2000);
    let log = log.lock().unwrap();
    assert_eq!(log.mismatches, 1);
    let m = log.first.as_ref().unwrap();
    assert_eq!(m.tick, stopped as u64);
    assert_eq!(m.implementation, "corrupt");
    assert_eq!(m.bits.len(), 1);
    assert_eq!(m.bits[0].variable, "flip");
    assert!(m.inputs.iter().any(|(n, v)| n == "tick" && *v == 1));
    let text = m.to_string();
    assert!(
        text.starts_with(&format!("lockstep mismatch at tick {stopped}")),
        "{text}"
    );
    assert!(text.contains("differing bits: flip[0]"), "{text}");
}

#[test]
fn vcd_of_a_run_parses() {
    let sc = scenario("delivery5.toml");
    let setup = Setup {
        controller: Choice::Bdd,
        lockstep: false,
        vcd: true,
    };
    let (mut ctl, session) = cosim::controllers(&sc, "delivery5", &setup).unwrap();
    let opt = SimOptions {
        seed: 2,
        ..SimOptions::default()
    };
    let res = simulate(&sc, &mut ctl, &opt, &mut |_| {});
    assert!(res.mission_complete);
    let text = session.vcd_text().unwrap();
    // Header: timescale, scopes, one $var per variable of each scope, end of definitions.
    let (head, body) = text.split_once("$enddefinitions $end\n").unwrap();
    assert!(head.contains("$timescale 1 ms $end"));
    let scopes: Vec<&str> = head
        .lines()
        .filter_map(|l| l.strip_prefix("$scope module "))
        .collect();
    assert_eq!(scopes.len(), 1 + 3 + 1, "{scopes:?}");
    let axis_vars = ctl.axis.synthesized().game.signals.len();
    let mission_vars = ctl.mission.synthesized().game.signals.len();
    let mut ids = std::collections::HashMap::new();
    for l in head.lines().filter(|l| l.starts_with("$var ")) {
        let f: Vec<&str> = l.split_whitespace().collect();
        assert_eq!(f[1], "wire");
        let w: usize = f[2].parse().unwrap();
        assert!(
            ids.insert(f[3].to_string(), w).is_none(),
            "duplicate id in {l}"
        );
        assert_eq!(*f.last().unwrap(), "$end");
    }
    assert_eq!(ids.len(), 3 * axis_vars + mission_vars);
    for name in ["p", "v", "kq", "ev", "ep", "k"] {
        assert!(head.contains(&format!(" {name} [")), "no $var {name}");
    }
    // Value changes: increasing times, known ids, widths respected.
    let mut last = None;
    let mut changes = 0;
    for l in body.lines() {
        if let Some(t) = l.strip_prefix('#') {
            let t: u64 = t.parse().unwrap();
            assert!(last.is_none_or(|p| t > p));
            last = Some(t);
        } else if let Some(rest) = l.strip_prefix('b') {
            let (bits, id) = rest.split_once(' ').unwrap();
            assert!(bits.chars().all(|c| c == '0' || c == '1'));
            assert!(bits.len() <= ids[id], "{l}");
            changes += 1;
        } else {
            let (v, id) = l.split_at(1);
            assert!(v == "0" || v == "1", "{l}");
            assert_eq!(ids[id], 1, "{l}");
            changes += 1;
        }
    }
    assert!(changes > ids.len());
    let dt_ms = (sc.control.dt * 1000.0).round() as u64;
    assert!(last.unwrap() <= (res.ticks - 1) * dt_ms);
    assert!(last.unwrap() >= dt_ms * res.ticks / 2, "changes stop early");
}

#[test]
fn without_built_in_designs_native_choices_are_refused() {
    if cosim::native_built() {
        return;
    }
    let sc = scenario("delivery5.toml");
    for (controller, lockstep) in [
        (Choice::C, false),
        (Choice::Verilator, false),
        (Choice::Bdd, true),
    ] {
        let setup = Setup {
            controller,
            lockstep,
            vcd: false,
        };
        let err = cosim::controllers(&sc, "delivery5", &setup).unwrap_err();
        assert!(matches!(err, cosim::CosimError::NotBuilt { .. }), "{err}");
        assert_eq!(err.exit_code(), 1);
    }
}

#[cfg(feature = "native")]
mod native {
    use super::*;
    use cosim::{by_design, mutants, Native, NativeImpl};

    fn run(name: &str, controller: Choice, lockstep: bool, seed: u64) -> (sim::SimResult, Log) {
        let sc = scenario(name);
        let setup = Setup {
            controller,
            lockstep,
            vcd: false,
        };
        let (mut ctl, session) = cosim::controllers(&sc, name, &setup).unwrap();
        let opt = SimOptions {
            seed,
            ..SimOptions::default()
        };
        let res = simulate(&sc, &mut ctl, &opt, &mut |_| {});
        (res, session.log())
    }

    #[test]
    fn shipped_scenarios_run_in_lockstep_with_zero_mismatches() {
        for name in ["delivery5.toml", "collab3.toml", "vrp10.toml"] {
            let (res, log) = run(name, Choice::Bdd, true, 1);
            assert_eq!(log.mismatches, 0, "{name}: {:?}", log.first);
            assert!(res.mission_complete, "{name}");
            assert_eq!(res.safety_violations, 0, "{name}");
            for k in [
                "bdd",
                "c-comb",
                "c-seq",
                "verilator-comb",
                "verilator-seq",
                "verilator-composed-comb",
                "verilator-composed-seq",
            ] {
                assert!(log.ns.contains_key(k), "{name}: no timing of {k}");
            }
        }
    }

    #[test]
    fn c_and_verilator_in_the_loop_fly_the_same_mission_as_the_bdd() {
        let (bdd, _) = run("collab3.toml", Choice::Bdd, false, 4);
        for choice in [Choice::C, Choice::Verilator] {
            let (res, log) = run("collab3.toml", choice, true, 4);
            assert_eq!(log.mismatches, 0, "{choice:?}: {:?}", log.first);
            assert_eq!(res.controller, cosim::impl_name_for(choice));
            assert_eq!(res.ticks, bdd.ticks);
            assert_eq!(res.path_length_m, bdd.path_length_m);
            assert_eq!(res.deliveries, bdd.deliveries);
        }
    }

    #[test]
    fn a_changed_scenario_is_not_built_in_and_says_how_to_add_it() {
        let p = root().join("scenarios/delivery5.toml");
        let text = std::fs::read_to_string(p).unwrap();
        let changed = text.replacen(
            "[[box]]",
            "[[box]]\ncolor = \"red\"\npos = [3.0, 3.0]\n\n[[box]]",
            1,
        );
        assert_ne!(changed, text);
        let sc = parse_scenario("changed.toml", &changed).unwrap();
        let setup = Setup {
            controller: Choice::Verilator,
            lockstep: false,
            vcd: false,
        };
        let err = cosim::controllers(&sc, "changed.toml", &setup).unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, cosim::CosimError::NotBuiltIn { .. }), "{msg}");
        assert!(msg.contains("mission controller of changed.toml"), "{msg}");
        assert_eq!(err.exit_code(), 1);
    }

    #[test]
    fn every_rtl_design_is_built_in_and_agrees_with_the_software_controller() {
        for m in ["counter", "uav_altitude", "uav_mutex", "uav_attitude"] {
            let syn = model(&format!("{m}.ctrln"));
            for backend in [Native::C, Native::Verilator] {
                let comb = by_design(&format!("dcs_{m}_comb"), backend).unwrap();
                let seq = by_design(&format!("dcs_{m}_seq"), backend).unwrap();
                let log = new_log();
                let lanes = Lanes {
                    primary: software(&syn),
                    primary_seq: false,
                    comb: vec![Box::new(NativeImpl::bind(comb, &syn).unwrap())],
                    seq: vec![Box::new(NativeImpl::bind(seq, &syn).unwrap())],
                };
                let mut ls = Lockstep::new("mission", &syn, 1, lanes, log.clone());
                assert_eq!(
                    drive(&mut ls, &syn, 3000, 7),
                    3000,
                    "{m} {backend:?}: {:?}",
                    log.lock().unwrap().first
                );
            }
        }
    }

    #[test]
    fn node_table_and_composed_c_and_composed_verilog_agree_with_the_software_controller() {
        for (m, backend, lowering, name) in [
            (
                "counter",
                Native::C,
                hdl_gen::CLowering::Walk,
                "c-walk-comb",
            ),
            ("counter", Native::C, hdl_gen::CLowering::Composed, "c-comb"),
            (
                "counter",
                Native::Verilator,
                hdl_gen::CLowering::Composed,
                "verilator-composed-comb",
            ),
            (
                "uav_mutex",
                Native::Verilator,
                hdl_gen::CLowering::Composed,
                "verilator-composed-comb",
            ),
        ] {
            let syn = model(&format!("{m}.ctrln"));
            let origin = format!("models/{m}.ctrln");
            let find = |style: hdl_gen::Style| {
                cosim::entries()
                    .find(|e| {
                        !e.is_mutant()
                            && e.backend == backend
                            && e.lowering == lowering
                            && e.style == style
                            && e.origin.starts_with(&origin)
                    })
                    .unwrap()
            };
            let comb = find(hdl_gen::Style::Comb);
            let seq = find(hdl_gen::Style::Seq);
            assert_eq!(cosim::impl_name(comb), name);
            let log = new_log();
            let lanes = Lanes {
                primary: software(&syn),
                primary_seq: false,
                comb: vec![Box::new(NativeImpl::bind(comb, &syn).unwrap())],
                seq: vec![Box::new(NativeImpl::bind(seq, &syn).unwrap())],
            };
            let mut ls = Lockstep::new("mission", &syn, 1, lanes, log.clone());
            assert_eq!(
                drive(&mut ls, &syn, 3000, 11),
                3000,
                "{m} {backend:?} {lowering:?}: {:?}",
                log.lock().unwrap().first
            );
        }
    }

    #[test]
    fn lockstep_catches_every_corrupted_build() {
        let syn = model("counter.ctrln");
        let list: Vec<_> = mutants().collect();
        // Four of rtl/ (straight-line C and Verilog), two of the node-table C, one of the
        // composed C, one of the composed Verilog.
        assert_eq!(
            list.len(),
            8,
            "{:?}",
            list.iter().map(|e| e.origin).collect::<Vec<_>>()
        );
        for e in list {
            let lane = Box::new(NativeImpl::bind(e, &syn).unwrap());
            let (comb, seq): (Vec<Lane>, Vec<Lane>) = match e.style {
                hdl_gen::Style::Comb => (vec![lane], vec![]),
                hdl_gen::Style::Seq => (vec![], vec![lane]),
            };
            let log = new_log();
            let lanes = Lanes {
                primary: software(&syn),
                primary_seq: false,
                comb,
                seq,
            };
            let mut ls = Lockstep::new("mission", &syn, 1, lanes, log.clone());
            let stopped = drive(&mut ls, &syn, 3000, 3);
            assert!(stopped < 3000, "{} not caught", e.origin);
            let log = log.lock().unwrap();
            assert_eq!(log.mismatches, 1, "{}", e.origin);
            assert!(!log.first.as_ref().unwrap().bits.is_empty());
        }
    }
}
