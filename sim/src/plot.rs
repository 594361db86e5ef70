//! Plots with plotters: a top view of every trajectory with boxes, targets and arrows
//! along the path (like the paper's Figure 3b), and altitude and thrust against time.

use crate::control::SimError;
use crate::run::SimResult;
use crate::scenario::Scenario;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

const UAV_COLORS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
];

fn named(c: &str) -> RGBColor {
    match c {
        "red" => RGBColor(220, 40, 40),
        "blue" => RGBColor(40, 80, 220),
        "green" => RGBColor(40, 170, 60),
        "yellow" => RGBColor(230, 200, 0),
        "white" => RGBColor(200, 200, 200),
        "black" => RGBColor(20, 20, 20),
        "orange" => RGBColor(250, 140, 0),
        _ => RGBColor(120, 120, 120),
    }
}

/// Draw the run: SVG, or PNG when the path ends in `.png`.
pub fn plot(sc: &Scenario, res: &SimResult, path: &Path) -> Result<(), SimError> {
    let err = |e: &dyn std::fmt::Display| SimError::Plot {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let png = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    let size = (1200, 600);
    if png {
        let root = BitMapBackend::new(path, size).into_drawing_area();
        draw(sc, res, &root).map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))
    } else {
        let root = SVGBackend::new(path, size).into_drawing_area();
        draw(sc, res, &root).map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))
    }
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn draw<DB: DrawingBackend>(
    sc: &Scenario,
    res: &SimResult,
    root: &DrawingArea<DB, Shift>,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let (left, right) = root.split_horizontally(600);
    let n = sc.uavs.len();
    // Top view.
    let mut top = ChartBuilder::on(&left)
        .caption(format!("{}: top view", sc.name), ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(40)
        .build_cartesian_2d(0.0..sc.size[0], 0.0..sc.size[1])?;
    top.configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .draw()?;
    for t in &sc.targets {
        let c = named(&t.color);
        top.draw_series(std::iter::once(Circle::new(
            (t.pos[0], t.pos[1]),
            12,
            c.stroke_width(2),
        )))?;
    }
    for b in &sc.boxes {
        let c = named(&b.color);
        let d = 0.3;
        top.draw_series(std::iter::once(Rectangle::new(
            [(b.pos[0] - d, b.pos[1] - d), (b.pos[0] + d, b.pos[1] + d)],
            c.filled(),
        )))?;
    }
    for w in &sc.waypoints {
        top.draw_series(std::iter::once(TriangleMarker::new(
            (w[0], w[1]),
            6,
            BLACK.filled(),
        )))?;
    }
    top.draw_series(std::iter::once(Text::new(
        "H",
        (sc.home[0], sc.home[1]),
        ("sans-serif", 16),
    )))?;
    for i in 0..n {
        let col = UAV_COLORS[i % UAV_COLORS.len()];
        let pts: Vec<(f64, f64)> = res
            .trace
            .iter()
            .filter(|r| r.uav == i)
            .map(|r| (r.x, r.y))
            .collect();
        top.draw_series(LineSeries::new(pts.iter().copied(), col.stroke_width(2)))?
            .label(format!("UAV {i}"))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 15, y)], col));
        // Arrows along the path: a short head every 12 samples.
        for w in pts.windows(2).step_by(12) {
            let (a, b) = (w[0], w[1]);
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let len = (dx * dx + dy * dy).sqrt();
            if len < 1e-3 {
                continue;
            }
            let (ux, uy) = (dx / len * 0.35, dy / len * 0.35);
            let l = (b.0 - ux - uy * 0.6, b.1 - uy + ux * 0.6);
            let r = (b.0 - ux + uy * 0.6, b.1 - uy - ux * 0.6);
            top.draw_series(std::iter::once(PathElement::new(
                vec![l, b, r],
                col.stroke_width(2),
            )))?;
        }
    }
    top.configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    // Altitude and thrust against time.
    let (alt_area, thr_area) = right.split_vertically(300);
    let tmax = res.sim_time_s.max(1.0);
    let mut alt = ChartBuilder::on(&alt_area)
        .caption("altitude", ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(25)
        .y_label_area_size(40)
        .build_cartesian_2d(0.0..tmax, 0.0..sc.ceiling)?;
    alt.configure_mesh().y_desc("z (m)").draw()?;
    let umax = res.trace.iter().map(|r| r.u1).fold(1.0, f64::max) * 1.1;
    let mut thr = ChartBuilder::on(&thr_area)
        .caption("thrust u1", ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(40)
        .build_cartesian_2d(0.0..tmax, 0.0..umax)?;
    thr.configure_mesh().x_desc("time (s)").y_desc("N").draw()?;
    for i in 0..n {
        let col = UAV_COLORS[i % UAV_COLORS.len()];
        let rows = || res.trace.iter().filter(move |r| r.uav == i);
        alt.draw_series(LineSeries::new(
            rows().map(|r| (r.time, r.z)),
            col.stroke_width(2),
        ))?;
        thr.draw_series(LineSeries::new(rows().map(|r| (r.time, r.u1)), col))?;
    }
    Ok(())
}
