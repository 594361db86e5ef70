//! Scenario files (`scenario.toml`): arena, UAVs, boxes, targets, waypoints, wind, plant
//! and controller parameters. Errors carry `file:line:col`.

use crate::plant::{Dynamics, Params};
use serde::Deserialize;
use synth::{Error, Source, Span};
use toml::Spanned;

/// A parsed and checked scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Name (the `name` key, or the file stem).
    pub name: String,
    /// Arena extent in x and y (m); the arena is `[0, size.0] x [0, size.1]`.
    pub size: [f64; 2],
    /// Highest allowed altitude (m).
    pub ceiling: f64,
    /// The home point H (depot).
    pub home: [f64; 2],
    /// The quadcopters.
    pub uavs: Vec<Uav>,
    /// Coloured boxes to deliver.
    pub boxes: Vec<Item>,
    /// Target circles; a box is delivered at the target of its colour.
    pub targets: Vec<Item>,
    /// Waypoints to visit once each (routing missions).
    pub waypoints: Vec<[f64; 2]>,
    /// Plant parameters.
    pub plant: Params,
    /// Equations of motion.
    pub dynamics: Dynamics,
    /// Controller parameters.
    pub control: ControlParams,
    /// Wind.
    pub wind: Wind,
    /// Smallest allowed distance between two UAVs (m).
    pub separation: f64,
    /// Longest simulated time (s).
    pub max_time: f64,
    /// Which mission manager `dcs sim` synthesizes (`[manager] kind`).
    pub manager: ManagerKind,
}

/// The mission manager of a scenario (`[manager] kind = "free" | "routes"`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ManagerKind {
    /// The controller picks every UAV's next destination (the default): for one UAV
    /// [`crate::mission_text`], for several [`crate::manager_text`].
    #[default]
    Free,
    /// Boxes are dealt to the UAVs in a fixed order ([`crate::plan_routes`]); the
    /// controller only decides when each UAV starts its next leg ([`crate::routes_text`]).
    Routes,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
struct RawManager {
    kind: ManagerKind,
}

/// One quadcopter.
#[derive(Clone, Debug, PartialEq)]
pub struct Uav {
    /// Start position on the ground (x, y); also its pad to return to.
    pub start: [f64; 2],
    /// Cruise altitude (its own layer, m).
    pub altitude: f64,
}

/// A box or a target circle.
#[derive(Clone, Debug, PartialEq)]
pub struct Item {
    /// Colour name.
    pub color: String,
    /// Position (x, y).
    pub pos: [f64; 2],
}

/// Controller parameters.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControlParams {
    /// Control period (s).
    pub dt: f64,
    /// Acceleration per command level (m/s²).
    pub accel_step: f64,
    /// Largest command level.
    pub levels: i64,
    /// Largest change of an axis's command level from one period to the next (a rate
    /// limit the synthesized controller obeys; it bounds the attitude loop's lag).
    pub max_jump: i64,
    /// Speed bound per axis (m/s).
    pub vmax: f64,
    /// Plant RK4 steps per control period.
    pub substeps: usize,
    /// How far the reference may lead the UAV, per axis (m).
    pub lead: f64,
    /// Natural frequency of the attitude loop (rad/s).
    pub attitude_omega: f64,
    /// Extra disturbance margin (m/s²) on top of the computed lag bound ([`crate::lag_bound`]).
    pub lag_margin: f64,
}

impl ControlParams {
    /// Position resolution of the axis model (m): `accel_step dt² / 2`.
    pub fn rp(&self) -> f64 {
        self.accel_step * self.dt * self.dt / 2.0
    }

    /// The axis model's arrival radius (raw): 0.5 m, at least 2 cells.
    pub fn arrive_raw(&self) -> i64 {
        (0.5 / self.rp()).round().max(2.0) as i64
    }

    /// The axis model's settled band (raw). After entering the arrival set the one-period
    /// command delay and adversarial errors still move the error by up to 12 raw units
    /// (found by synthesis).
    pub fn band_raw(&self) -> i64 {
        self.arrive_raw() + 12
    }

    /// How far (m) a settled UAV may be from its reference on the continuous plant:
    /// `(BAND + 1/2) rp`. Locations keep this margin from the arena's edges and layers
    /// twice this plus the separation from each other.
    pub fn band_m(&self) -> f64 {
        (self.band_raw() as f64 + 0.5) * self.rp()
    }
}

impl Default for ControlParams {
    fn default() -> Self {
        ControlParams {
            dt: 0.5,
            accel_step: 0.5,
            levels: 2,
            max_jump: 3,
            vmax: 2.0,
            substeps: 20,
            lead: 4.0,
            attitude_omega: 40.0,
            lag_margin: 0.0,
        }
    }
}

/// Wind: a piecewise-constant random force per UAV and axis.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Wind {
    /// Declared bound on each force component (N).
    pub bound: f64,
    /// How often a gust changes (s).
    pub gust_period: f64,
}

impl Default for Wind {
    fn default() -> Self {
        Wind {
            bound: 0.15,
            gust_period: 1.0,
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    name: Option<String>,
    arena: RawArena,
    #[serde(default)]
    plant: RawPlant,
    #[serde(default)]
    control: ControlParams,
    #[serde(default)]
    wind: Wind,
    #[serde(default)]
    safety: RawSafety,
    #[serde(default)]
    manager: RawManager,
    #[serde(default)]
    uav: Vec<Spanned<RawUav>>,
    #[serde(default, rename = "box")]
    boxes: Vec<Spanned<RawItem>>,
    #[serde(default, rename = "target")]
    targets: Vec<Spanned<RawItem>>,
    #[serde(default)]
    waypoints: Vec<Spanned<[f64; 2]>>,
    /// Read by `sim::route::parse_event_scenario` (contested landing circles); ignored here.
    #[serde(default)]
    #[allow(dead_code)]
    contested: Option<toml::Value>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawArena {
    size: Spanned<[f64; 2]>,
    ceiling: Spanned<f64>,
    home: Spanned<[f64; 2]>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
struct RawPlant {
    dynamics: Dynamics,
    m: Option<Spanned<f64>>,
    g: Option<f64>,
    ix: Option<f64>,
    iy: Option<f64>,
    iz: Option<f64>,
    arm: Option<f64>,
    rotor_max: Option<Spanned<f64>>,
    yaw_coeff: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
struct RawSafety {
    separation: f64,
    max_time: f64,
}

impl Default for RawSafety {
    fn default() -> Self {
        RawSafety {
            separation: 1.0,
            max_time: 2000.0,
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawUav {
    start: Spanned<[f64; 2]>,
    altitude: Spanned<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawItem {
    color: Spanned<String>,
    pos: Spanned<[f64; 2]>,
}

fn span<T>(s: &Spanned<T>) -> Span {
    let r = s.span();
    Span::new(r.start, r.end.saturating_sub(r.start))
}

/// The geometric checks that make the safety argument of docs/sim.md apply: every
/// location keeps the settled band from the arena's edges, every layer keeps it from the
/// ground and the ceiling, layers are `2 band + separation` apart (so there must be enough
/// of them for the UAVs), and pads are at least `separation + 2 band` apart (while the UAVs
/// climb, each one holds its pad within the band horizontally).
fn check_geometry(src: &Source, raw: &Raw, size: [f64; 2], ceiling: f64) -> Result<(), Error> {
    let c = &raw.control;
    let band = c.band_m();
    let sep = raw.safety.separation;
    if !(sep.is_finite() && sep > 0.0 && raw.safety.max_time > 0.0) {
        return Err(src.error(
            Span::new(0, 0),
            "[safety] needs separation > 0 and max_time > 0",
            "safety",
        ));
    }
    let located = raw
        .uav
        .iter()
        .map(|u| (&u.get_ref().start, "the UAV start"))
        .chain(raw.boxes.iter().map(|b| (&b.get_ref().pos, "the box")))
        .chain(raw.targets.iter().map(|t| (&t.get_ref().pos, "the target")))
        .chain(raw.waypoints.iter().map(|w| (w, "the waypoint")));
    for (p, what) in located {
        let v = *p.get_ref();
        let edge = v[0].min(v[1]).min(size[0] - v[0]).min(size[1] - v[1]);
        if edge < band {
            return Err(src
                .error(
                    span(p),
                    format!(
                        "{what} ({}, {}) is {edge:.2} m from the arena's edge; a settled UAV \
                         may be up to {band:.2} m from its reference, so every location needs \
                         that margin",
                        v[0], v[1]
                    ),
                    "too close to the edge",
                )
                .with_help(format!(
                    "move it at least {band:.2} m inside [0, {}] x [0, {}]",
                    size[0], size[1]
                )));
        }
    }
    let spacing = 2.0 * band + sep;
    let fit = if ceiling > 2.0 * band {
        ((ceiling - 2.0 * band) / spacing).floor() as usize + 1
    } else {
        0
    };
    if raw.uav.len() > fit {
        let extra = raw.uav.get(fit).or(raw.uav.last());
        return Err(src
            .error(
                extra.map(span).unwrap_or(Span::new(0, 0)),
                format!(
                    "{} UAVs need {} altitude layers {spacing:.2} m apart (2 x band {band:.2} m \
                     + separation {sep} m) between {band:.2} m and the ceiling minus the band \
                     ({:.2} m); only {fit} fit",
                    raw.uav.len(),
                    raw.uav.len(),
                    ceiling - band
                ),
                "no layer left for this UAV",
            )
            .with_help("raise the ceiling, lower the separation, or fly fewer UAVs"));
    }
    for (j, u) in raw.uav.iter().enumerate() {
        let r = u.get_ref();
        let alt = *r.altitude.get_ref();
        if alt - band < 0.0 || alt + band > ceiling {
            return Err(src.error(
                span(&r.altitude),
                format!(
                    "the layer at {alt} m does not keep the settled band of {band:.2} m from \
                     the ground and the ceiling ({ceiling} m): use a layer in [{band:.2}, {:.2}]",
                    ceiling - band
                ),
                "layer too close to the ground or the ceiling",
            ));
        }
        for (i, o) in raw.uav.iter().enumerate().take(j) {
            let other = *o.get_ref().altitude.get_ref();
            if (alt - other).abs() < spacing {
                return Err(src
                    .error(
                        span(&r.altitude),
                        format!(
                            "UAV {j}'s layer ({alt} m) is {:.2} m from UAV {i}'s ({other} m); \
                             layers must be at least 2 x band {band:.2} m + separation {sep} m \
                             = {spacing:.2} m apart",
                            (alt - other).abs()
                        ),
                        "layer too close",
                    )
                    .with_help({
                        let (line, col) = src.line_col(span(&o.get_ref().altitude).start);
                        format!("UAV {i}'s layer is set at {}:{line}:{col}", src.name)
                    }));
            }
            let (a, b) = (*r.start.get_ref(), *o.get_ref().start.get_ref());
            let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
            let pads = sep + 2.0 * band;
            if d < pads {
                return Err(src
                    .error(
                        span(&r.start),
                        format!(
                            "UAV {j}'s pad is {d:.2} m from UAV {i}'s; pads must be at least the \
                             separation {sep} m + 2 x band {band:.2} m = {pads:.2} m apart"
                        ),
                        "pad too close",
                    )
                    .with_help(
                        "while the UAVs climb to their layers, each holds its pad only within \
                         the band, so neighbouring pads need the band twice on top of the \
                         separation",
                    ));
            }
        }
    }
    Ok(())
}

/// Parse and check a scenario; `file` names the source in messages.
pub fn parse_scenario(file: &str, text: &str) -> Result<Scenario, Error> {
    let src = Source::new(file, text);
    let raw: Raw = toml::from_str(text).map_err(|e| {
        let sp = e
            .span()
            .map(|r| Span::new(r.start, r.end.saturating_sub(r.start)))
            .unwrap_or(Span::new(0, 0));
        let msg = e.message().trim().to_string();
        src.error(sp, format!("bad scenario: {msg}"), "here")
    })?;
    let size = *raw.arena.size.get_ref();
    let inside = |p: &Spanned<[f64; 2]>, what: &str| -> Result<[f64; 2], Error> {
        let v = *p.get_ref();
        if v.iter().all(|c| c.is_finite())
            && v[0] >= 0.0
            && v[1] >= 0.0
            && v[0] <= size[0]
            && v[1] <= size[1]
        {
            Ok(v)
        } else {
            Err(src.error(
                span(p),
                format!(
                    "{what} ({}, {}) is outside the arena [0, {}] x [0, {}]",
                    v[0], v[1], size[0], size[1]
                ),
                "outside the arena",
            ))
        }
    };
    if !(size[0] > 0.0 && size[1] > 0.0 && size[0] <= 200.0 && size[1] <= 200.0) {
        return Err(src.error(
            span(&raw.arena.size),
            "the arena size must be positive and at most 200 m per side",
            "arena size",
        ));
    }
    let ceiling = *raw.arena.ceiling.get_ref();
    if !(ceiling > 0.0 && ceiling <= 100.0) {
        return Err(src.error(
            span(&raw.arena.ceiling),
            "the ceiling must be in (0, 100] m",
            "ceiling",
        ));
    }
    let home = inside(&raw.arena.home, "home")?;
    if raw.uav.is_empty() {
        return Err(src.error(
            Span::new(0, 0),
            "a scenario needs at least one [[uav]]",
            "no UAV",
        ));
    }
    if raw.uav.len() > 4 {
        return Err(src.error(
            span(&raw.uav[4]),
            "at most 4 UAVs are supported",
            "fifth UAV",
        ));
    }
    let mut uavs = Vec::new();
    for u in &raw.uav {
        let r = u.get_ref();
        let start = inside(&r.start, "UAV start")?;
        let alt = *r.altitude.get_ref();
        if !(alt > 0.5 && alt < ceiling) {
            return Err(src.error(
                span(&r.altitude),
                format!("the cruise altitude must be in (0.5, {ceiling}) m (below the ceiling)"),
                "altitude",
            ));
        }
        uavs.push(Uav {
            start,
            altitude: alt,
        });
    }
    let mut targets = Vec::new();
    for t in &raw.targets {
        let r = t.get_ref();
        let color = r.color.get_ref().clone();
        if targets.iter().any(|x: &Item| x.color == color) {
            return Err(src.error(
                span(&r.color),
                format!("a second target of colour `{color}`"),
                "duplicate colour",
            ));
        }
        targets.push(Item {
            pos: inside(&r.pos, "target")?,
            color,
        });
    }
    let mut boxes = Vec::new();
    for b in &raw.boxes {
        let r = b.get_ref();
        let color = r.color.get_ref().clone();
        if !targets.iter().any(|t| t.color == color) {
            let known: Vec<&str> = targets.iter().map(|t| t.color.as_str()).collect();
            return Err(src
                .error(
                    span(&r.color),
                    format!("unknown colour `{color}`: no target circle has it"),
                    "unknown colour",
                )
                .with_help(format!("target colours: {}", known.join(", "))));
        }
        boxes.push(Item {
            pos: inside(&r.pos, "box")?,
            color,
        });
    }
    let mut waypoints = Vec::new();
    for w in &raw.waypoints {
        waypoints.push(inside(w, "waypoint")?);
    }
    if boxes.len() > 8 || waypoints.len() > 12 {
        return Err(src.error(
            Span::new(0, 0),
            "at most 8 boxes and 12 waypoints are supported",
            "too many",
        ));
    }
    let d = Params::default();
    let pl = &raw.plant;
    let m = pl.m.as_ref().map(|m| (*m.get_ref(), span(m)));
    let plant = Params {
        m: m.map(|x| x.0).unwrap_or(d.m),
        g: pl.g.unwrap_or(d.g),
        ix: pl.ix.unwrap_or(d.ix),
        iy: pl.iy.unwrap_or(d.iy),
        iz: pl.iz.unwrap_or(d.iz),
        arm: pl.arm.unwrap_or(d.arm),
        rotor_max: pl
            .rotor_max
            .as_ref()
            .map(|r| *r.get_ref())
            .unwrap_or(d.rotor_max),
        yaw_coeff: pl.yaw_coeff.unwrap_or(d.yaw_coeff),
    };
    let positive = [
        plant.m,
        plant.g,
        plant.ix,
        plant.iy,
        plant.iz,
        plant.arm,
        plant.yaw_coeff,
    ];
    if positive.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
        return Err(src.error(
            m.map(|x| x.1).unwrap_or(Span::new(0, 0)),
            "plant parameters must be positive",
            "plant",
        ));
    }
    // Hover needs a quarter of the weight per rotor; climbing and tilting need margin.
    if 4.0 * plant.rotor_max < 1.5 * plant.m * plant.g {
        let sp = pl.rotor_max.as_ref().map(span).unwrap_or(Span::new(0, 0));
        return Err(src.error(
            sp,
            format!(
                "rotor_max = {} N cannot lift the UAV with margin: need 4 x rotor_max >= 1.5 m g = {:.2} N",
                plant.rotor_max,
                1.5 * plant.m * plant.g
            ),
            "too weak",
        ));
    }
    let c = &raw.control;
    let ok = c.dt > 0.0
        && c.dt <= 2.0
        && c.accel_step > 0.0
        && (1..=4).contains(&c.levels)
        && (1..=2 * c.levels).contains(&c.max_jump)
        && c.vmax > 0.0
        && (1..=200).contains(&c.substeps)
        && c.lead > 0.0
        && c.attitude_omega > 0.0
        && c.lag_margin >= 0.0;
    if !ok {
        return Err(src.error(
            Span::new(0, 0),
            "bad [control] parameters (need 0 < dt <= 2, accel_step > 0, levels in 1..4, max_jump in 1..2*levels, vmax > 0, substeps in 1..200, lead > 0)",
            "control",
        ));
    }
    check_geometry(&src, &raw, size, ceiling)?;
    if !(raw.wind.bound >= 0.0 && raw.wind.gust_period > 0.0) {
        return Err(src.error(
            Span::new(0, 0),
            "wind bound must be >= 0 and gust_period > 0",
            "wind",
        ));
    }
    let name = raw.name.unwrap_or_else(|| {
        std::path::Path::new(file)
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("scenario")
            .to_string()
    });
    Ok(Scenario {
        name,
        size,
        ceiling,
        home,
        uavs,
        boxes,
        targets,
        waypoints,
        plant,
        dynamics: pl.dynamics,
        control: raw.control,
        wind: raw.wind,
        separation: raw.safety.separation,
        max_time: raw.safety.max_time,
        manager: raw.manager.kind,
    })
}
