//! The ASCII `aag` writer.

use super::{Aig, LatchReset};
use std::fmt::Write;

/// The header line `FORMAT M I L O A [B C J F]` (the 1.9 fields only when one is non-zero).
fn header(aig: &Aig, format: &str, max_var: u32) -> String {
    let mut s = String::new();
    let _ = write!(
        s,
        "{format} {} {} {} {} {}",
        max_var,
        aig.inputs.len(),
        aig.latches.len(),
        aig.outputs.len(),
        aig.ands.len()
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
    s
}

pub(super) fn write_aag(aig: &Aig) -> String {
    let mut s = header(aig, "aag", aig.max_var);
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

/// The binary `aig` writer. Binary AIGER fixes the numbering (inputs `1..=I`, latches next,
/// AND gates last in topological order, each `lhs > rhs0 >= rhs1`), so the circuit is
/// renumbered first; inputs and latches keep their file order, symbols and comments are kept.
pub(super) fn write_aig(aig: &Aig) -> Vec<u8> {
    let ni = aig.inputs.len() as u32;
    let nl = aig.latches.len() as u32;
    // Old variable -> new variable.
    let mut map: std::collections::HashMap<u32, u32> = std::collections::HashMap::new();
    map.insert(0, 0);
    for (k, x) in aig.inputs.iter().enumerate() {
        map.insert(x.lit / 2, 1 + k as u32);
    }
    for (k, x) in aig.latches.iter().enumerate() {
        map.insert(x.lit / 2, 1 + ni + k as u32);
    }
    // Topological order of the AND gates (iterative depth-first search).
    let by_var: std::collections::HashMap<u32, usize> = aig
        .ands
        .iter()
        .enumerate()
        .map(|(k, g)| (g.lhs / 2, k))
        .collect();
    let mut next_var = 1 + ni + nl;
    let mut order: Vec<usize> = Vec::with_capacity(aig.ands.len());
    for root in 0..aig.ands.len() {
        let mut stack = vec![(root, false)];
        while let Some((k, expanded)) = stack.pop() {
            let g = aig.ands[k];
            if map.contains_key(&(g.lhs / 2)) {
                continue;
            }
            if expanded {
                map.insert(g.lhs / 2, next_var);
                next_var += 1;
                order.push(k);
            } else {
                stack.push((k, true));
                for r in [g.rhs1, g.rhs0] {
                    if let Some(c) = by_var.get(&(r / 2)) {
                        if !map.contains_key(&(r / 2)) {
                            stack.push((*c, false));
                        }
                    }
                }
            }
        }
    }
    let lit = |l: u32| -> u32 { 2 * map.get(&(l / 2)).copied().unwrap_or(0) + (l & 1) };
    let mut s = header(aig, "aig", next_var - 1);
    for l in &aig.latches {
        match l.reset {
            LatchReset::Zero => {
                let _ = writeln!(s, "{}", lit(l.next));
            }
            LatchReset::One => {
                let _ = writeln!(s, "{} 1", lit(l.next));
            }
            LatchReset::Uninitialized => {
                let _ = writeln!(s, "{} {}", lit(l.next), lit(l.lit));
            }
        }
    }
    for o in aig.outputs.iter().chain(&aig.bad).chain(&aig.constraints) {
        let _ = writeln!(s, "{}", lit(o.lit));
    }
    for j in &aig.justice {
        let _ = writeln!(s, "{}", j.lits.len());
    }
    for j in &aig.justice {
        for l in &j.lits {
            let _ = writeln!(s, "{}", lit(*l));
        }
    }
    for f in &aig.fairness {
        let _ = writeln!(s, "{}", lit(f.lit));
    }
    let mut out = s.into_bytes();
    let put = |mut x: u32, out: &mut Vec<u8>| {
        while x & !0x7f != 0 {
            out.push((x & 0x7f) as u8 | 0x80);
            x >>= 7;
        }
        out.push(x as u8);
    };
    for k in order {
        let g = aig.ands[k];
        let lhs = lit(g.lhs);
        let (a, b) = (lit(g.rhs0), lit(g.rhs1));
        let (r0, r1) = if a >= b { (a, b) } else { (b, a) };
        put(lhs - r0, &mut out);
        put(r0 - r1, &mut out);
    }
    // Symbols and comments exactly as the ASCII writer prints them.
    let text = write_aag(aig);
    let tail = text
        .lines()
        .position(|l| {
            l.starts_with(['i', 'l', 'o', 'b', 'c', 'j', 'f'])
                && !l.starts_with("aag")
                && !l.chars().next().is_some_and(|c| c.is_ascii_digit())
        })
        .map(|p| text.lines().skip(p).collect::<Vec<_>>().join("\n"));
    if let Some(t) = tail {
        out.extend_from_slice(t.as_bytes());
        out.push(b'\n');
    }
    out
}
