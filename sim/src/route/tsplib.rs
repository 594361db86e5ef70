//! TSPLIB files (`.tsp`, `.atsp`, `.vrp`, `.tour`): one reader for the keyword/section
//! format shared by TSPLIB and CVRPLIB; CVRP sections are read in [`super::cvrplib`].
//!
//! Distances follow the rules that reproduce the published optima (see
//! `../shared/benchmarks/README.md`; the TSPLIB document is wrong on GEO): EUC_2D
//! `nint(sqrt(dx²+dy²))`, CEIL_2D, MAN_2D, MAX_2D, ATT (pseudo-Euclidean), GEO (degrees and
//! minutes, `deg` truncated, `PI = 3.141592`, `RRR = 6378.388`), and EXPLICIT matrices in
//! every TSPLIB layout.

use super::cvrplib;
use super::dcs::RouteProblem;
use super::{Format, Instance, Unit};
use synth::{Error, Source, Span};

/// Largest DIMENSION accepted (the distance matrix is dense).
pub const MAX_NODES: usize = 2000;

/// A whitespace-separated token with its byte offset and line.
#[derive(Clone, Copy, Debug)]
pub(super) struct Tok<'a> {
    pub s: &'a str,
    pub at: usize,
    pub line: usize,
}

impl Tok<'_> {
    pub fn span(&self) -> Span {
        Span::new(self.at, self.s.len())
    }
}

pub(super) fn tokens(text: &str) -> Vec<Tok<'_>> {
    let mut out = Vec::new();
    let mut line = 1;
    let mut start: Option<usize> = None;
    for (i, c) in text.char_indices() {
        if c.is_whitespace() {
            if let Some(s) = start.take() {
                out.push(Tok {
                    s: &text[s..i],
                    at: s,
                    line,
                });
            }
            if c == '\n' {
                line += 1;
            }
        } else if start.is_none() {
            start = Some(i);
        }
    }
    if let Some(s) = start {
        out.push(Tok {
            s: &text[s..],
            at: s,
            line,
        });
    }
    out
}

/// A cursor over the tokens with the source for errors.
pub(super) struct Cursor<'a> {
    pub src: &'a Source,
    pub toks: Vec<Tok<'a>>,
    pub i: usize,
}

impl<'a> Cursor<'a> {
    pub fn err(&self, span: Span, msg: impl Into<String>, label: impl Into<String>) -> Error {
        self.src.error(span, msg, label)
    }

    /// The span just after the last token (for "ends early" errors).
    pub fn end_span(&self) -> Span {
        match self.toks.last() {
            Some(t) => Span::new(t.at + t.s.len(), 0),
            None => Span::new(0, 0),
        }
    }

    /// The next token, or an error saying what `section` still needed.
    pub fn next(&mut self, section: &str, want: &str) -> Result<Tok<'a>, Error> {
        match self.toks.get(self.i) {
            Some(t) => {
                self.i += 1;
                Ok(*t)
            }
            None => Err(self.err(
                self.end_span(),
                format!("the file ends inside {section}: expected {want}"),
                "file ends here",
            )),
        }
    }

    pub fn int(&mut self, section: &str, want: &str) -> Result<(i64, Tok<'a>), Error> {
        let t = self.next(section, want)?;
        match t.s.parse::<i64>() {
            Ok(v) => Ok((v, t)),
            Err(_) => Err(self.err(
                t.span(),
                format!("expected {want} (an integer) in {section}, found `{}`", t.s),
                "not an integer",
            )),
        }
    }

    pub fn real(&mut self, section: &str, want: &str) -> Result<(f64, Tok<'a>), Error> {
        let t = self.next(section, want)?;
        match t.s.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok((v, t)),
            _ => Err(self.err(
                t.span(),
                format!("expected {want} (a number) in {section}, found `{}`", t.s),
                "not a number",
            )),
        }
    }

    /// A node id in `1..=n`, as a 0-based index.
    pub fn node(&mut self, section: &str, n: usize) -> Result<(usize, Tok<'a>), Error> {
        let (v, t) = self.int(section, "a node id")?;
        if v < 1 || v as u64 > n as u64 {
            return Err(self.err(
                t.span(),
                format!("node id {v} is out of range: DIMENSION is {n}, ids are 1..{n}"),
                "no such node",
            ));
        }
        Ok(((v - 1) as usize, t))
    }
}

/// Distance functions of coordinate instances.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Metric {
    /// Rounded Euclidean.
    Euc2d,
    /// Euclidean rounded up.
    Ceil2d,
    /// Manhattan, rounded.
    Man2d,
    /// Maximum norm, rounded.
    Max2d,
    /// Pseudo-Euclidean (att48, att532).
    Att,
    /// Geographical (degrees.minutes coordinates).
    Geo,
}

/// TSPLIB `nint`: `(int)(x + 0.5)`.
pub fn nint(x: f64) -> i64 {
    (x + 0.5) as i64
}

fn geo_rad(x: f64) -> f64 {
    // The GEO rule's truncated pi, on purpose: the published optima depend on it.
    #[allow(clippy::approx_constant)]
    const PI: f64 = 3.141592;
    let deg = x.trunc();
    let min = x - deg;
    PI * (deg + 5.0 * min / 3.0) / 180.0
}

impl Metric {
    /// The distance between two points under this metric.
    pub fn dist(self, a: [f64; 2], b: [f64; 2]) -> i64 {
        let dx = a[0] - b[0];
        let dy = a[1] - b[1];
        match self {
            Metric::Euc2d => nint((dx * dx + dy * dy).sqrt()),
            Metric::Ceil2d => (dx * dx + dy * dy).sqrt().ceil() as i64,
            Metric::Man2d => nint(dx.abs() + dy.abs()),
            Metric::Max2d => nint(dx.abs()).max(nint(dy.abs())),
            Metric::Att => {
                let r = ((dx * dx + dy * dy) / 10.0).sqrt();
                let t = nint(r);
                if (t as f64) < r {
                    t + 1
                } else {
                    t
                }
            }
            Metric::Geo => {
                const RRR: f64 = 6378.388;
                let (lat_i, lon_i) = (geo_rad(a[0]), geo_rad(a[1]));
                let (lat_j, lon_j) = (geo_rad(b[0]), geo_rad(b[1]));
                let q1 = (lon_i - lon_j).cos();
                let q2 = (lat_i - lat_j).cos();
                let q3 = (lat_i + lat_j).cos();
                let c = (0.5 * ((1.0 + q1) * q2 - (1.0 - q1) * q3)).clamp(-1.0, 1.0);
                (RRR * c.acos() + 1.0) as i64
            }
        }
    }
}

/// Layouts of EXPLICIT weight sections.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layout {
    /// Every entry, row by row (may be asymmetric).
    FullMatrix,
    /// Upper triangle without diagonal, row by row.
    UpperRow,
    /// Lower triangle without diagonal, row by row.
    LowerRow,
    /// Upper triangle with diagonal, row by row.
    UpperDiagRow,
    /// Lower triangle with diagonal, row by row.
    LowerDiagRow,
    /// Upper triangle without diagonal, column by column.
    UpperCol,
    /// Lower triangle without diagonal, column by column.
    LowerCol,
    /// Upper triangle with diagonal, column by column.
    UpperDiagCol,
    /// Lower triangle with diagonal, column by column.
    LowerDiagCol,
}

impl Layout {
    fn from_name(s: &str) -> Option<Layout> {
        Some(match s {
            "FULL_MATRIX" => Layout::FullMatrix,
            "UPPER_ROW" => Layout::UpperRow,
            "LOWER_ROW" => Layout::LowerRow,
            "UPPER_DIAG_ROW" => Layout::UpperDiagRow,
            "LOWER_DIAG_ROW" => Layout::LowerDiagRow,
            "UPPER_COL" => Layout::UpperCol,
            "LOWER_COL" => Layout::LowerCol,
            "UPPER_DIAG_COL" => Layout::UpperDiagCol,
            "LOWER_DIAG_COL" => Layout::LowerDiagCol,
            _ => return None,
        })
    }

    /// The matrix cells `(row, col)` in the order the section lists them.
    pub fn cells(self, n: usize) -> Vec<(usize, usize)> {
        let mut v = Vec::new();
        for a in 0..n {
            let range: Vec<usize> = match self {
                Layout::FullMatrix => (0..n).collect(),
                Layout::UpperRow | Layout::LowerCol => (a + 1..n).collect(),
                Layout::LowerRow | Layout::UpperCol => (0..a).collect(),
                Layout::UpperDiagRow | Layout::LowerDiagCol => (a..n).collect(),
                Layout::LowerDiagRow | Layout::UpperDiagCol => (0..=a).collect(),
            };
            for b in range {
                // Column layouts list (b, a) of the transposed triangle; the matrix is
                // symmetric for every layout but FULL_MATRIX, so the cell is the same.
                v.push((a, b));
            }
        }
        v
    }
}

const LAYOUTS: &str = "FULL_MATRIX, UPPER_ROW, LOWER_ROW, UPPER_DIAG_ROW, LOWER_DIAG_ROW, UPPER_COL, LOWER_COL, UPPER_DIAG_COL, LOWER_DIAG_COL";
const TYPES: &str = "EUC_2D, CEIL_2D, MAN_2D, MAX_2D, ATT, GEO, EXPLICIT";

/// What a TSPLIB-format file said, before it becomes an [`Instance`].
#[derive(Default)]
pub(super) struct Parsed {
    pub name: Option<String>,
    pub kind: Option<(String, Span)>,
    pub dim: Option<(usize, Span)>,
    pub metric: Option<(Option<Metric>, Span)>,
    pub layout: Option<(Layout, Span)>,
    pub coords: Vec<Option<[f64; 2]>>,
    pub display: Vec<Option<[f64; 2]>>,
    pub weights: Option<(Vec<Vec<i64>>, Span)>,
    pub tour: Option<Vec<usize>>,
    pub cvrp: cvrplib::CvrpData,
}

fn is_section(key: &str) -> bool {
    key.ends_with("_SECTION")
}

/// Read the keyword/section structure.
pub(super) fn read(src: &Source) -> Result<Parsed, Error> {
    let mut c = Cursor {
        src,
        toks: tokens(&src.text),
        i: 0,
    };
    let mut p = Parsed::default();
    while c.i < c.toks.len() {
        let t = c.toks[c.i];
        c.i += 1;
        let (key, rest) = match t.s.split_once(':') {
            Some((k, r)) => (k, r),
            None => (t.s, ""),
        };
        if key == "EOF" {
            break;
        }
        if is_section(key) {
            section(&mut c, &mut p, key, t)?;
            continue;
        }
        // A keyword line: the value is the rest of the line after an optional ':'.
        let mut value: Vec<Tok<'_>> = Vec::new();
        if !rest.is_empty() {
            value.push(Tok {
                s: rest,
                at: t.at + key.len() + 1,
                line: t.line,
            });
        }
        let mut first = rest.is_empty() && !t.s.contains(':');
        while let Some(v) = c.toks.get(c.i).copied() {
            if v.line != t.line {
                break;
            }
            c.i += 1;
            if first && v.s == ":" {
                first = false;
                continue;
            }
            first = false;
            let s = if value.is_empty() {
                v.s.strip_prefix(':').unwrap_or(v.s)
            } else {
                v.s
            };
            if !s.is_empty() {
                value.push(Tok {
                    s,
                    at: v.at + (v.s.len() - s.len()),
                    line: v.line,
                });
            }
        }
        keyword(&c, &mut p, key, t, &value)?;
    }
    Ok(p)
}

fn joined(src: &Source, value: &[Tok<'_>]) -> (String, Span) {
    match (value.first(), value.last()) {
        (Some(a), Some(b)) => {
            let end = b.at + b.s.len();
            (
                src.text.get(a.at..end).unwrap_or("").trim().to_string(),
                Span::new(a.at, end - a.at),
            )
        }
        _ => (String::new(), Span::new(0, 0)),
    }
}

fn keyword(
    c: &Cursor<'_>,
    p: &mut Parsed,
    key: &str,
    kt: Tok<'_>,
    value: &[Tok<'_>],
) -> Result<(), Error> {
    let (text, vspan) = joined(c.src, value);
    let kspan = Span::new(kt.at, key.len());
    if text.is_empty() && !matches!(key, "COMMENT" | "NAME") {
        return Err(c.err(kspan, format!("keyword {key} has no value"), "no value"));
    }
    let positive = |what: &str| -> Result<i64, Error> {
        match text.parse::<i64>() {
            Ok(v) if v > 0 => Ok(v),
            _ => Err(c.err(
                vspan,
                format!("{what} must be a positive integer, found `{text}`"),
                "not a positive integer",
            )),
        }
    };
    match key {
        "NAME" => p.name = Some(text),
        "COMMENT" | "DISPLAY_DATA_TYPE" => {}
        "TYPE" => {
            if !matches!(text.as_str(), "TSP" | "ATSP" | "CVRP" | "TOUR") {
                return Err(c
                    .err(
                        vspan,
                        format!("unsupported problem TYPE `{text}`"),
                        "unsupported",
                    )
                    .with_help("supported types: TSP, ATSP, CVRP (and TOUR files)"));
            }
            p.kind = Some((text, vspan));
        }
        "DIMENSION" => {
            if p.dim.is_some() {
                return Err(c.err(kspan, "DIMENSION given twice", "second DIMENSION"));
            }
            let n = positive("DIMENSION")?;
            if n as u64 > MAX_NODES as u64 {
                return Err(c.err(
                    vspan,
                    format!("DIMENSION {n} is too large (at most {MAX_NODES} nodes)"),
                    "too large",
                ));
            }
            p.dim = Some((n as usize, vspan));
        }
        "EDGE_WEIGHT_TYPE" => {
            let m = match text.as_str() {
                "EUC_2D" => Some(Metric::Euc2d),
                "CEIL_2D" => Some(Metric::Ceil2d),
                "MAN_2D" => Some(Metric::Man2d),
                "MAX_2D" => Some(Metric::Max2d),
                "ATT" => Some(Metric::Att),
                "GEO" => Some(Metric::Geo),
                "EXPLICIT" => None,
                _ => {
                    return Err(c
                        .err(
                            vspan,
                            format!("unsupported EDGE_WEIGHT_TYPE `{text}`"),
                            "unsupported",
                        )
                        .with_help(format!("supported: {TYPES}")))
                }
            };
            p.metric = Some((m, vspan));
        }
        "EDGE_WEIGHT_FORMAT" => {
            if text == "FUNCTION" {
                return Ok(());
            }
            match Layout::from_name(&text) {
                Some(l) => p.layout = Some((l, vspan)),
                None => {
                    return Err(c
                        .err(
                            vspan,
                            format!("unsupported EDGE_WEIGHT_FORMAT `{text}`"),
                            "unsupported",
                        )
                        .with_help(format!("supported: FUNCTION, {LAYOUTS}")))
                }
            }
        }
        "NODE_COORD_TYPE" => {
            if !matches!(text.as_str(), "TWOD_COORDS" | "NO_COORDS") {
                return Err(c.err(
                    vspan,
                    format!("unsupported NODE_COORD_TYPE `{text}` (only TWOD_COORDS)"),
                    "unsupported",
                ));
            }
        }
        "CAPACITY" => p.cvrp.capacity = Some((positive("CAPACITY")?, vspan)),
        "VEHICLES" => p.cvrp.vehicles = Some(positive("VEHICLES")? as usize),
        "DISTANCE" | "SERVICE_TIME" | "EDGE_DATA_FORMAT" => {
            return Err(c.err(
                kspan,
                format!("{key} is not supported (route-length limits, service times and edge lists are not modelled)"),
                "unsupported",
            ))
        }
        _ => {
            return Err(c.err(kspan, format!("unknown keyword `{key}`"), "unknown keyword"));
        }
    }
    Ok(())
}

fn need_dim(c: &Cursor<'_>, p: &Parsed, key: &str, kt: Tok<'_>) -> Result<usize, Error> {
    match p.dim {
        Some((n, _)) => Ok(n),
        None => Err(c.err(
            kt.span(),
            format!("{key} before DIMENSION: the number of nodes must come first"),
            "DIMENSION unknown here",
        )),
    }
}

fn coord_section(
    c: &mut Cursor<'_>,
    n: usize,
    key: &str,
    kt: Tok<'_>,
) -> Result<Vec<Option<[f64; 2]>>, Error> {
    let mut v: Vec<Option<[f64; 2]>> = vec![None; n];
    for _ in 0..n {
        let (id, it) = c.node(key, n)?;
        let (x, _) = c.real(key, "an x coordinate")?;
        let (y, _) = c.real(key, "a y coordinate")?;
        match v.get_mut(id) {
            Some(slot @ None) => *slot = Some([x, y]),
            _ => {
                return Err(c.err(
                    it.span(),
                    format!("node {} has coordinates twice in {key}", id + 1),
                    "duplicate node",
                ))
            }
        }
    }
    // Every id in 1..n appeared once, so none is missing; keep the check for clarity.
    if let Some(i) = v.iter().position(|x| x.is_none()) {
        return Err(c.err(
            kt.span(),
            format!("node {} has no coordinates", i + 1),
            "incomplete section",
        ));
    }
    Ok(v)
}

fn section<'a>(c: &mut Cursor<'a>, p: &mut Parsed, key: &str, kt: Tok<'a>) -> Result<(), Error> {
    match key {
        "NODE_COORD_SECTION" => {
            let n = need_dim(c, p, key, kt)?;
            p.coords = coord_section(c, n, key, kt)?;
        }
        "DISPLAY_DATA_SECTION" => {
            let n = need_dim(c, p, key, kt)?;
            p.display = coord_section(c, n, key, kt)?;
        }
        "EDGE_WEIGHT_SECTION" => {
            let n = need_dim(c, p, key, kt)?;
            let Some((layout, _)) = p.layout else {
                return Err(c
                    .err(
                        kt.span(),
                        "EDGE_WEIGHT_SECTION without an EDGE_WEIGHT_FORMAT before it",
                        "layout unknown",
                    )
                    .with_help(format!(
                        "add e.g. `EDGE_WEIGHT_FORMAT: FULL_MATRIX` ({LAYOUTS})"
                    )));
            };
            let cells = layout.cells(n);
            let total = cells.len();
            let mut m = vec![vec![0i64; n]; n];
            for (k, (a, b)) in cells.into_iter().enumerate() {
                let want = format!("weight {} of {total}", k + 1);
                let (w, t) = c.int(key, &want)?;
                if w < 0 {
                    return Err(c.err(t.span(), format!("negative weight {w}"), "negative"));
                }
                if a != b && w > i64::from(i32::MAX) {
                    return Err(c.err(t.span(), format!("weight {w} is too large"), "too large"));
                }
                if let Some(row) = m.get_mut(a) {
                    if let Some(x) = row.get_mut(b) {
                        *x = w;
                    }
                }
                if layout != Layout::FullMatrix {
                    if let Some(x) = m.get_mut(b).and_then(|r| r.get_mut(a)) {
                        *x = w;
                    }
                }
            }
            p.weights = Some((m, kt.span()));
        }
        "DEMAND_SECTION" => {
            let n = need_dim(c, p, key, kt)?;
            cvrplib::demand_section(c, &mut p.cvrp, n, key, kt)?;
        }
        "DEPOT_SECTION" => {
            let n = need_dim(c, p, key, kt)?;
            cvrplib::depot_section(c, &mut p.cvrp, n, key)?;
        }
        "TOUR_SECTION" => {
            let n = need_dim(c, p, key, kt)?;
            let mut tour = Vec::new();
            loop {
                let (v, t) = c.int(key, "a node id or -1")?;
                if v == -1 {
                    break;
                }
                if v < 1 || v as u64 > n as u64 {
                    return Err(c.err(
                        t.span(),
                        format!("node id {v} is out of range 1..{n}"),
                        "no such node",
                    ));
                }
                tour.push((v - 1) as usize);
            }
            p.tour = Some(tour);
        }
        "FIXED_EDGES_SECTION" => loop {
            let (v, _) = c.int(key, "a node id or -1")?;
            if v == -1 {
                break;
            }
        },
        _ => {
            return Err(c.err(
                kt.span(),
                format!("unknown section `{key}`"),
                "unknown section",
            ));
        }
    }
    Ok(())
}

/// Parse a TSPLIB `.tsp`/`.atsp` or CVRPLIB `.vrp` file; `file` names it in messages.
pub fn parse_tsplib(file: &str, text: &str) -> Result<Instance, Error> {
    let src = Source::new(file, text);
    let p = read(&src)?;
    let eof = Span::new(text.len(), 0);
    let Some((n, _)) = p.dim else {
        return Err(src.error(Span::new(0, 0), "no DIMENSION: how many nodes?", "here"));
    };
    let kind = p.kind.as_ref().map(|k| k.0.as_str()).unwrap_or("TSP");
    if kind == "TOUR" {
        let sp = p.kind.as_ref().map(|k| k.1).unwrap_or(eof);
        return Err(src.error(sp, "a TOUR file is not an instance", "tour file"));
    }
    let Some((metric, mspan)) = p.metric else {
        return Err(src.error(Span::new(0, 0), "no EDGE_WEIGHT_TYPE", "here"));
    };
    let wspan = p.weights.as_ref().map(|w| w.1);
    let dist = match metric {
        Some(m) => {
            if p.coords.is_empty() {
                return Err(src.error(
                    mspan,
                    "this EDGE_WEIGHT_TYPE needs a NODE_COORD_SECTION",
                    "needs coordinates",
                ));
            }
            let pts: Vec<[f64; 2]> = p.coords.iter().map(|c| c.unwrap_or([0.0, 0.0])).collect();
            let mut d = vec![vec![0i64; n]; n];
            for (i, row) in d.iter_mut().enumerate() {
                for (j, x) in row.iter_mut().enumerate() {
                    if i != j {
                        *x = m.dist(pts[i], pts[j]);
                    }
                }
            }
            d
        }
        None => match p.weights.as_ref() {
            Some((w, _)) => w.clone(),
            None => {
                return Err(src.error(
                    mspan,
                    "EDGE_WEIGHT_TYPE EXPLICIT needs an EDGE_WEIGHT_SECTION",
                    "no weights",
                ))
            }
        },
    };
    if kind == "TSP" {
        for (i, row) in dist.iter().enumerate() {
            for (j, x) in row.iter().enumerate() {
                if dist.get(j).and_then(|r| r.get(i)) != Some(x) {
                    let sp = wspan.unwrap_or(mspan);
                    return Err(src
                        .error(
                            sp,
                            format!(
                                "TYPE TSP but the matrix is asymmetric: d({},{}) = {x}",
                                i + 1,
                                j + 1
                            ),
                            "asymmetric",
                        )
                        .with_help("declare TYPE: ATSP for asymmetric instances"));
                }
            }
        }
    }
    let coords = if !p.coords.is_empty() {
        p.coords.clone()
    } else if !p.display.is_empty() {
        p.display.clone()
    } else {
        vec![None; n]
    };
    let name = p.name.clone().unwrap_or_else(|| {
        std::path::Path::new(file)
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("instance")
            .to_string()
    });
    let (problem, format) = if kind == "CVRP" {
        let pb = cvrplib::finish(&src, &p, dist, &name)?;
        (pb, Format::Cvrplib)
    } else {
        if let Some((_, sp)) = p.cvrp.capacity {
            return Err(src.error(
                sp,
                format!("CAPACITY in a {kind} instance (declare TYPE: CVRP)"),
                "CVRP keyword",
            ));
        }
        (
            RouteProblem {
                dist,
                depot: 0,
                demand: vec![0; n],
                capacity: None,
                vehicles: None,
            },
            Format::Tsplib,
        )
    };
    Ok(Instance {
        name,
        format,
        labels: (1..=n).map(|i| i.to_string()).collect(),
        coords,
        problem,
        unit: Unit::Native,
        stops: Vec::new(),
    })
}

/// Parse a TSPLIB `.tour` file: the tour as 0-based node indices.
pub fn parse_tour(file: &str, text: &str) -> Result<Vec<usize>, Error> {
    let src = Source::new(file, text);
    let p = read(&src)?;
    match p.tour {
        Some(t) => Ok(t),
        None => Err(src.error(Span::new(text.len(), 0), "no TOUR_SECTION", "end of file")),
    }
}
