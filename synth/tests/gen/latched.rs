//! Seeded random models whose controls act through latches (`q := k`, the shape of the
//! generated UAV axis models), as `.ctrln` text: for the lookahead extraction
//! (synth/tests/lookahead.rs) and the table lowering (dcs/tests/equiv_table.rs). A few are
//! built to be refused: a state that reads a control directly, a control no latch copies.

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// What the generator built a model to exercise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// Every control latched, only latches read controls.
    Latched,
    /// `x`'s next value reads control `k0` directly.
    ReadsControl,
    /// A control `z` that no latch copies.
    NotLatched,
}

/// A random latched model in `.ctrln` text, with the names of its latches.
pub struct Case {
    /// The model text.
    pub text: String,
    /// The latch variables.
    pub latches: Vec<String>,
    /// What it exercises.
    pub shape: Shape,
}

/// A random integer expression over `vars`: a small affine sum, sometimes inside an
/// `if`, clamped to `0..=hi` unless `raw` (then leaving the range is unsafe).
fn affine(r: &mut ChaCha8Rng, vars: &[&str], hi: i64, raw: bool) -> String {
    let mut terms = vec![];
    for v in vars {
        match r.gen_range(0..5) {
            0 => terms.push(format!("- {v}")),
            1 | 2 => terms.push(format!("+ {v}")),
            _ => {}
        }
    }
    let c = r.gen_range(-1..=1);
    let mut s = format!("{c}");
    for t in terms {
        s = format!("{s} {t}");
    }
    if raw {
        s
    } else {
        format!("min(max({s}, 0), {hi})")
    }
}

/// The model of one seed.
pub fn case(seed: u64) -> Case {
    let r = &mut ChaCha8Rng::seed_from_u64(seed ^ 0x6c6f_6f6b_6168_6561);
    let shape = *[
        Shape::Latched,
        Shape::Latched,
        Shape::Latched,
        Shape::Latched,
        Shape::Latched,
        Shape::Latched,
        Shape::ReadsControl,
        Shape::NotLatched,
    ]
    .choose(r)
    .unwrap_or(&Shape::Latched);
    let xh = r.gen_range(2..=4);
    let with_y = r.gen_bool(0.5);
    let two = r.gen_bool(0.35);
    let k0 = r.gen_range(1..=2);
    let eh = r.gen_range(1..=2);
    let mut state = vec![format!("x : int[0..{xh}]")];
    let mut latches = vec!["q0".to_string()];
    if with_y {
        state.push("y : int[0..2]".into());
    }
    state.push(format!("q0 : int[0..{k0}]"));
    let mut controls = vec![format!("k0 : int[0..{k0}] = {}", r.gen_range(0..=k0))];
    if two {
        state.push("q1 : int[0..1]".into());
        latches.push("q1".into());
        controls.push(format!("k1 : int[0..1] = {}", r.gen_range(0..=1)));
    }
    if shape == Shape::NotLatched {
        controls.push("z : int[0..1] = 0".into());
    }
    let mut reads: Vec<&str> = vec!["x", "q0", "e"];
    if with_y {
        reads.push("y");
    }
    if two {
        reads.push("q1");
    }
    let raw = r.gen_bool(0.25);
    let mut x_next = affine(r, &reads, xh, raw);
    if r.gen_bool(0.3) {
        let cond = format!(
            "{} = {}",
            reads.choose(r).unwrap_or(&"x"),
            r.gen_range(0..=1)
        );
        x_next = format!(
            "if {cond} then {} else {x_next}",
            affine(r, &reads, xh, false)
        );
    }
    if shape == Shape::ReadsControl {
        x_next = format!("if k0 = 0 then min(x + 1, {xh}) else 0");
    }
    let mut trans = vec![format!("x := {x_next}")];
    if with_y {
        trans.push(format!("y := {}", affine(r, &reads, 2, false)));
    }
    trans.push("q0 := k0".into());
    if two {
        trans.push("q1 := k1".into());
    }
    let mut inv = vec![];
    let atoms = [
        format!("x != {}", r.gen_range(1..=xh)),
        format!("x + q0 <= {}", r.gen_range(2..=xh + 1)),
        format!("abs(k0 - q0) <= {}", r.gen_range(0..=1)),
        format!("not (x = {} and e = {eh})", r.gen_range(0..=xh)),
        format!("x != {} or q0 = 0", r.gen_range(0..=xh)),
        // Controls against the current non-latch state and the inputs: states that share a
        // prediction may then allow different moves.
        format!(
            "x != {} or k0 = {}",
            r.gen_range(0..=xh),
            r.gen_range(0..=k0)
        ),
        format!("e = 0 or k0 != {}", r.gen_range(0..=k0)),
        format!(
            "x < {} or k0 != {}",
            r.gen_range(1..=xh),
            r.gen_range(0..=k0)
        ),
    ];
    for _ in 0..r.gen_range(1..=3) {
        inv.push(atoms.choose(r).cloned().unwrap_or_default());
    }
    if r.gen_bool(0.25) {
        // Two states that must move differently: a conflict when they share a prediction.
        let (a, b) = (r.gen_range(0..xh), r.gen_range(0..=k0));
        inv.push(format!("x != {a} or k0 = {b}"));
        inv.push(format!("x != {} or k0 != {b}", r.gen_range(a + 1..=xh)));
    }
    if with_y && r.gen_bool(0.4) {
        inv.push(format!(
            "y != {} or x != {}",
            r.gen_range(0..=2),
            r.gen_range(0..=xh)
        ));
    }
    if two && r.gen_bool(0.5) {
        inv.push("q1 = 0 or k0 = q0".into());
    }
    if shape == Shape::NotLatched {
        inv.push("z = 0 or x != 0".into());
    }
    let mut text = format!(
        "!state {};\n!input e : int[0..{eh}];\n!controllable {};\n!transition {};\n\
         !initial x = {}; q0 = 0;\n!invariant {};\n",
        state.join("; "),
        controls.join("; "),
        trans.join("; "),
        r.gen_range(0..=xh),
        inv.join("; ")
    );
    if r.gen_bool(0.4) {
        text.push_str(&format!("!attractive x = {};\n", r.gen_range(0..=xh)));
    }
    Case {
        text,
        latches,
        shape,
    }
}
