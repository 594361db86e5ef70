//! The ASCII `aag` writer.

use super::{Aig, LatchReset};
use std::fmt::Write;

pub(super) fn write_aag(aig: &Aig) -> String {
    let mut s = String::new();
    let a = aig.ands.len();
    let _ = write!(
        s,
        "aag {} {} {} {} {}",
        aig.max_var,
        aig.inputs.len(),
        aig.latches.len(),
        aig.outputs.len(),
        a
    );
    if !(aig.bad.is_empty()
        && aig.constraints.is_empty()
        && aig.justice.is_empty()
        && aig.fairness.is_empty())
    {
        let _ = write!(
            s,
            " {} {} {} {}",
            aig.bad.len(),
            aig.constraints.len(),
            aig.justice.len(),
            aig.fairness.len()
        );
    }
    s.push('\n');
    for i in &aig.inputs {
        let _ = writeln!(s, "{}", i.lit);
    }
    for l in &aig.latches {
        match l.reset {
            LatchReset::Zero => {
                let _ = writeln!(s, "{} {}", l.lit, l.next);
            }
            LatchReset::One => {
                let _ = writeln!(s, "{} {} 1", l.lit, l.next);
            }
            LatchReset::Uninitialized => {
                let _ = writeln!(s, "{} {} {}", l.lit, l.next, l.lit);
            }
        }
    }
    for o in aig.outputs.iter().chain(&aig.bad).chain(&aig.constraints) {
        let _ = writeln!(s, "{}", o.lit);
    }
    for j in &aig.justice {
        let _ = writeln!(s, "{}", j.lits.len());
    }
    for j in &aig.justice {
        for l in &j.lits {
            let _ = writeln!(s, "{l}");
        }
    }
    for f in &aig.fairness {
        let _ = writeln!(s, "{}", f.lit);
    }
    for g in &aig.ands {
        let _ = writeln!(s, "{} {} {}", g.lhs, g.rhs0, g.rhs1);
    }
    let mut sym = |kind: char, k: usize, name: &Option<String>| {
        if let Some(n) = name {
            let _ = writeln!(s, "{kind}{k} {n}");
        }
    };
    for (k, x) in aig.inputs.iter().enumerate() {
        sym('i', k, &x.name);
    }
    for (k, x) in aig.latches.iter().enumerate() {
        sym('l', k, &x.name);
    }
    for (k, x) in aig.outputs.iter().enumerate() {
        sym('o', k, &x.name);
    }
    for (k, x) in aig.bad.iter().enumerate() {
        sym('b', k, &x.name);
    }
    for (k, x) in aig.constraints.iter().enumerate() {
        sym('c', k, &x.name);
    }
    for (k, x) in aig.justice.iter().enumerate() {
        sym('j', k, &x.name);
    }
    for (k, x) in aig.fairness.iter().enumerate() {
        sym('f', k, &x.name);
    }
    if let Some(c) = &aig.comments {
        s.push_str("c\n");
        s.push_str(c);
    }
    s
}
