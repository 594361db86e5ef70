//! CVRPLIB specifics: capacity, demands, the depot, the fleet size, and `.sol` files.
//!
//! The fleet size is the `VEHICLES` keyword when present, else the `k` of a CVRPLIB name
//! such as `P-n16-k8` (the shared benchmarks fix it: with an unlimited fleet some
//! instances have cheaper solutions), else unlimited.

use super::dcs::RouteProblem;
use super::tsplib::{tokens, Cursor, Parsed, Tok};
use synth::{Error, Source, Span};

/// The CVRP sections and keywords of a TSPLIB-format file.
#[derive(Default)]
pub(super) struct CvrpData {
    pub capacity: Option<(i64, Span)>,
    pub vehicles: Option<usize>,
    pub demand: Option<Vec<(i64, Span)>>,
    pub depots: Vec<(usize, Span)>,
}

pub(super) fn demand_section(
    c: &mut Cursor<'_>,
    d: &mut CvrpData,
    n: usize,
    key: &str,
    kt: Tok<'_>,
) -> Result<(), Error> {
    let mut v: Vec<Option<(i64, Span)>> = vec![None; n];
    for _ in 0..n {
        let (id, it) = c.node(key, n)?;
        let (dem, t) = c.int(key, "a demand")?;
        if dem < 0 {
            return Err(c.err(t.span(), format!("negative demand {dem}"), "negative"));
        }
        match v.get_mut(id) {
            Some(slot @ None) => *slot = Some((dem, t.span())),
            _ => {
                return Err(c.err(
                    it.span(),
                    format!("node {} has a demand twice", id + 1),
                    "duplicate node",
                ))
            }
        }
    }
    let mut out = Vec::with_capacity(n);
    for (i, x) in v.into_iter().enumerate() {
        match x {
            Some(x) => out.push(x),
            None => {
                return Err(c.err(
                    kt.span(),
                    format!("node {} has no demand", i + 1),
                    "incomplete",
                ))
            }
        }
    }
    d.demand = Some(out);
    Ok(())
}

pub(super) fn depot_section(
    c: &mut Cursor<'_>,
    d: &mut CvrpData,
    n: usize,
    key: &str,
) -> Result<(), Error> {
    loop {
        let (v, t) = c.int(key, "a depot id or -1")?;
        if v == -1 {
            return Ok(());
        }
        if v < 1 || v as u64 > n as u64 {
            return Err(c.err(
                t.span(),
                format!("depot id {v} is out of range: DIMENSION is {n}"),
                "no such node",
            ));
        }
        d.depots.push(((v - 1) as usize, t.span()));
    }
}

/// The `k` of a CVRPLIB name (`E-n13-k4` → 4).
pub fn fleet_from_name(name: &str) -> Option<usize> {
    let pos = name.rfind("-k")?;
    let digits = name.get(pos + 2..)?;
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok().filter(|&k| k > 0)
}

pub(super) fn finish(
    src: &Source,
    p: &Parsed,
    dist: Vec<Vec<i64>>,
    name: &str,
) -> Result<RouteProblem, Error> {
    let d = &p.cvrp;
    let at0 = p.kind.as_ref().map(|k| k.1).unwrap_or(Span::new(0, 0));
    let Some((cap, _)) = d.capacity else {
        return Err(src.error(at0, "a CVRP instance needs CAPACITY", "TYPE CVRP"));
    };
    let Some(dem) = &d.demand else {
        return Err(src.error(at0, "a CVRP instance needs a DEMAND_SECTION", "TYPE CVRP"));
    };
    if let Some((_, sp)) = d.depots.get(1) {
        return Err(src.error(*sp, "only one depot is supported", "second depot"));
    }
    let depot = d.depots.first().map(|x| x.0).unwrap_or(0);
    for (i, (q, sp)) in dem.iter().enumerate() {
        if i == depot && *q != 0 {
            return Err(src.error(
                *sp,
                format!("the depot (node {}) has demand {q}; it must be 0", i + 1),
                "depot demand",
            ));
        }
        if *q > cap {
            return Err(src.error(
                *sp,
                format!(
                    "node {} has demand {q}, more than the capacity {cap}: no vehicle can serve it",
                    i + 1
                ),
                "exceeds capacity",
            ));
        }
    }
    Ok(RouteProblem {
        dist,
        depot,
        demand: dem.iter().map(|x| x.0).collect(),
        capacity: Some(cap),
        vehicles: d.vehicles.or_else(|| fleet_from_name(name)),
    })
}

/// A CVRPLIB `.sol` file: routes of customer numbers (node id minus 1, the depot is not
/// listed) and the stated cost.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CvrpSolution {
    /// Routes as 0-based node indices of the `.vrp` (depot 0 not included).
    pub routes: Vec<Vec<usize>>,
    /// The `Cost` line.
    pub cost: Option<i64>,
}

/// Parse a `.sol` file (`Route #1: 8 5 3`, ..., `Cost 247`).
pub fn parse_sol(file: &str, text: &str) -> Result<CvrpSolution, Error> {
    let src = Source::new(file, text);
    let toks = tokens(text);
    let mut routes = Vec::new();
    let mut cost = None;
    let mut i = 0;
    while let Some(t) = toks.get(i) {
        i += 1;
        if t.s.eq_ignore_ascii_case("route") {
            // `#k:` then customer numbers to the end of the line.
            let mut r = Vec::new();
            while let Some(v) = toks.get(i) {
                if v.line != t.line {
                    break;
                }
                i += 1;
                if v.s.starts_with('#') {
                    continue;
                }
                match v.s.parse::<usize>() {
                    Ok(x) => r.push(x),
                    Err(_) => {
                        return Err(src.error(
                            v.span(),
                            format!("expected a customer number, found `{}`", v.s),
                            "not a number",
                        ))
                    }
                }
            }
            routes.push(r);
        } else if t.s.eq_ignore_ascii_case("cost") {
            match toks.get(i).map(|v| (v, v.s.parse::<i64>())) {
                Some((_, Ok(x))) => {
                    cost = Some(x);
                    i += 1;
                }
                Some((v, Err(_))) => {
                    return Err(src.error(v.span(), "expected the cost", "not an integer"))
                }
                None => return Err(src.error(t.span(), "Cost without a value", "here")),
            }
        } else {
            return Err(src.error(
                t.span(),
                format!("expected `Route #k:` or `Cost`, found `{}`", t.s),
                "unexpected",
            ));
        }
    }
    Ok(CvrpSolution { routes, cost })
}
