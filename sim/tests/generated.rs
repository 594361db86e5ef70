//! The generated, sound replacements of the hand-written flight models
//! (`sim/generated/uav_altitude.ctrln`, `sim/generated/uav_attitude.ctrln`, from
//! delivery5's parameters): they match the generator (golden files; `UPDATE_SNAPSHOTS=1`
//! rewrites them), they are realizable, and the altitude model's controller is the
//! in-the-loop axis controller (same command on seeded random states).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sim::{axis_spec, parse_scenario, Synthesized};
use std::path::Path;

fn spec() -> sim::AxisSpec {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let path = root.join("../scenarios/delivery5.toml");
    let text = std::fs::read_to_string(&path).expect("scenario");
    axis_spec(&parse_scenario("delivery5", &text).expect("valid"))
}

fn golden(name: &str, text: &str) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("generated/{name}.ctrln"));
    if std::env::var_os("UPDATE_SNAPSHOTS").is_some_and(|v| v == "1") {
        std::fs::write(&path, text).expect("write golden file");
    }
    let want = std::fs::read_to_string(&path).unwrap_or_default();
    assert_eq!(
        want,
        text,
        "{} drifted (UPDATE_SNAPSHOTS=1)",
        path.display()
    );
}

#[test]
fn generated_flight_models_are_current_and_realizable() {
    let s = spec();
    let alt = s.model_text_axes("altitude control (thrust), sound for the plant", &["z"]);
    let att = s.model_text_axes(
        "attitude control (roll and pitch set the horizontal accelerations), sound for the plant",
        &["x", "y"],
    );
    golden("uav_altitude", &alt);
    golden("uav_attitude", &att);
    let alt_syn = Synthesized::build("altitude", &alt).expect("altitude realizable");
    Synthesized::build("attitude", &att).expect("attitude realizable");
    // The altitude controller is the axis controller of the loop.
    let axis = Synthesized::build("axis", &s.model_text()).expect("axis realizable");
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut a, mut b) = (axis.packed(), alt_syn.packed());
    let sig = |syn: &Synthesized, n: &str| syn.signal(n).cloned().expect("signal");
    let names = ["p", "v", "kq", "settled", "ev", "ep"];
    let bounds = [s.pmax, s.vmax, s.levels, 1, s.ev, s.ep];
    for _ in 0..5000 {
        for (n, m) in names.iter().zip(bounds) {
            let lo = if *n == "settled" { 0 } else { -m };
            let x = rng.gen_range(lo..=m);
            a.encode(&sig(&axis, n), x);
            b.encode(&sig(&alt_syn, &format!("{n}_z")), x);
        }
        axis.compiled.apply(&mut a);
        alt_syn.compiled.apply(&mut b);
        assert_eq!(a.decode(&sig(&axis, "k")), b.decode(&sig(&alt_syn, "k_z")));
    }
}
