//! `analyze --plot DIR`: the figures of an [`Analysis`], each as SVG and PNG, drawn with
//! plotters: the normal force of every attempt against time (coloured by outcome, with the
//! target forces and the produce's engagement and damage thresholds), the explored contact
//! trajectories, the Q values per action over the attempts, the peeled fraction per attempt,
//! and the demonstrator's hand with the keypoints. Every series has a legend entry (the tests
//! count them in the SVG).
//!
//! Text in PNGs is rendered with ab_glyph from the committed DejaVu Sans
//! (`assets/fonts/DejaVuSans.ttf`, Bitstream Vera licence beside it), so nothing depends on the
//! machine's fonts; SVGs name the `sans-serif` family. The drawing reads only the analysis:
//! the same log gives the same files.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use anyhow::{anyhow, Context as _};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{Analysis, AttemptRow};

/// The font every figure uses (Bitstream Vera licence: `assets/fonts/LICENSE-DejaVu.txt`).
const FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
const FAMILY: &str = "sans-serif";
/// Figure size in pixels (PNG) and user units (SVG).
pub const SIZE: (u32, u32) = (960, 600);
/// At most this many points of all force traces together are drawn (every k-th tick): a
/// long run stays a figure of a few hundred kB.
const MAX_TRACE_POINTS: usize = 24_000;

/// A drawn figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// File stem (`force_vegetable_1`, `actions`, `q_values`, `peeled`, `demo`).
    pub name: String,
    pub title: String,
    /// The legend entries, one per series.
    pub series: Vec<String>,
    /// The SVG document.
    pub svg: String,
}

/// Which figure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// Normal force for the attempts on one vegetable of the sequence (0-based index).
    Force(u32),
    Actions,
    QValues,
    Peeled,
    Demo,
}

fn register_font() -> anyhow::Result<()> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE
        .get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok {
        Ok(())
    } else {
        Err(anyhow!(
            "the embedded font assets/fonts/DejaVuSans.ttf could not be parsed"
        ))
    }
}

/// The figures' font for the PNG text (`png.rs` places its glyphs).
fn font() -> anyhow::Result<ab_glyph::FontRef<'static>> {
    ab_glyph::FontRef::try_from_slice(FONT)
        .map_err(|_| anyhow!("the embedded font assets/fonts/DejaVuSans.ttf could not be parsed"))
}

/// The colour of an attempt's outcome.
pub fn outcome_color(r: &AttemptRow) -> RGBColor {
    match (r.outcome.as_str(), r.reason.as_deref()) {
        ("success", _) => RGBColor(0, 150, 60),
        ("incomplete", _) => RGBColor(0, 0, 0),
        (_, Some("too_little_force")) => RGBColor(235, 140, 0),
        (_, Some("contact_lost")) => RGBColor(150, 60, 200),
        (_, Some("damage")) => RGBColor(210, 25, 25),
        (_, Some("trajectory_failed")) => RGBColor(110, 110, 110),
        (_, Some("goal_not_seen")) => RGBColor(30, 100, 220),
        (_, Some("grasp_failed")) => RGBColor(0, 160, 160),
        _ => RGBColor(120, 60, 20),
    }
}

/// A colour per series index, for series that are not outcomes.
fn palette(i: usize) -> RGBColor {
    const P: [RGBColor; 8] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(23, 190, 207),
    ];
    P[i % P.len()]
}

fn outcome_label(r: &AttemptRow) -> String {
    match &r.reason {
        Some(reason) => format!("attempt {}: {} ({reason})", r.attempt, r.outcome),
        None => format!("attempt {}: {}", r.attempt, r.outcome),
    }
}

/// A range that is never empty.
fn span(lo: f64, hi: f64, pad: f64) -> std::ops::Range<f64> {
    let (lo, hi) = if hi - lo < 1e-9 {
        (lo - 0.5, hi + 0.5)
    } else {
        (lo, hi)
    };
    let p = (hi - lo) * pad;
    (lo - p)..(hi + p)
}

/// Attempt axes: a label at whole numbers only.
fn integer_label(x: &f64) -> String {
    if (x - x.round()).abs() < 1e-9 {
        format!("{}", x.round() as i64)
    } else {
        String::new()
    }
}

/// A labelled, coloured path of a figure.
type Path2 = (String, RGBColor, Vec<(f64, f64)>);

type DrawResult<T, DB> = Result<T, DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn legend_line(color: RGBColor) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3))
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    a: &Analysis,
    kind: Kind,
) -> DrawResult<Vec<String>, DB> {
    root.fill(&WHITE)?;
    match kind {
        Kind::Force(v) => draw_force(root, a, v),
        Kind::Actions => draw_actions(root, a),
        Kind::QValues => draw_q(root, a),
        Kind::Peeled => draw_peeled(root, a),
        Kind::Demo => draw_demo(root, a),
    }
}

fn draw_force<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    a: &Analysis,
    veg: u32,
) -> DrawResult<Vec<String>, DB> {
    let rows: Vec<&AttemptRow> = a
        .attempts
        .iter()
        .filter(|r| r.vegetable_index == veg)
        .collect();
    let total: usize = a.traces.iter().map(|t| t.points.len()).sum();
    let every = total.div_ceil(MAX_TRACE_POINTS).max(1);
    let mut t_max: f64 = 0.0;
    let mut f_max: f64 = 0.0;
    for r in &rows {
        f_max = f_max.max(r.target_force_n);
        if let Some(tr) = a.trace(r.attempt) {
            for p in &tr.points {
                t_max = t_max.max(p.t_s);
                f_max = f_max.max(p.normal_true_n);
            }
        }
    }
    let produce = rows.iter().find_map(|r| r.produce);
    if let Some(p) = produce {
        f_max = f_max.max(p.engage_force_n);
    }
    let y_top = (1.25 * f_max).max(0.5);
    let damage_in_view = produce.is_some_and(|p| p.damage_force_n <= y_top);
    let y_top = match produce {
        // Show the damage force when it is near the data, else say where it is.
        Some(p) if p.damage_force_n <= 2.0 * y_top => 1.1 * p.damage_force_n.max(y_top),
        _ => y_top,
    };
    let damage_in_view = damage_in_view || produce.is_some_and(|p| p.damage_force_n <= y_top);
    let name = rows
        .first()
        .map_or("-".to_string(), |r| r.vegetable.clone());
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!(
                "Normal force during contact — vegetable {} ({name})",
                veg + 1
            ),
            (FAMILY, 22),
        )
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..t_max.max(0.1) * 1.02, 0.0..y_top)?;
    chart
        .configure_mesh()
        .x_desc("time since the first contact skill started [s]")
        .y_desc("normal force (world truth) [N]")
        .label_style((FAMILY, 14))
        .draw()?;
    let mut series = Vec::new();
    if let Some(p) = produce {
        let band = RGBColor(255, 200, 120).mix(0.35);
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(0.0, p.release_force_n), (t_max * 1.02, p.engage_force_n)],
                band.filled(),
            )))?
            .label(format!(
                "blade engages: release {:.2} N – engage {:.2} N",
                p.release_force_n, p.engage_force_n
            ))
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], band.filled()));
        series.push("engagement band".to_string());
        let red = RGBColor(210, 25, 25);
        let label = if damage_in_view {
            format!("damage (gouge) above {:.2} N", p.damage_force_n)
        } else {
            format!(
                "damage (gouge) above {:.2} N (off the plot)",
                p.damage_force_n
            )
        };
        if damage_in_view {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(0.0, p.damage_force_n), (t_max * 1.02, y_top)],
                    red.mix(0.15).filled(),
                )))?
                .label(label)
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 20, y + 5)], red.mix(0.3).filled())
                });
        } else {
            chart
                .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())?
                .label(label)
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 20, y + 5)], red.mix(0.3).filled())
                });
        }
        series.push("damage band".to_string());
    }
    for r in &rows {
        let color = outcome_color(r);
        let pts: Vec<(f64, f64)> = a
            .trace(r.attempt)
            .map(|tr| {
                tr.points
                    .iter()
                    .step_by(every)
                    .map(|p| (p.t_s, p.normal_true_n))
                    .collect()
            })
            .unwrap_or_default();
        let label = outcome_label(r);
        chart
            .draw_series(LineSeries::new(pts, color.stroke_width(2)))?
            .label(label.clone())
            .legend(legend_line(color));
        series.push(label);
    }
    // Each attempt's peak force during its stroke, marked and labelled with what the tool was
    // doing at that tick, so a spike is not left unexplained.
    let mut first_peak = true;
    for r in &rows {
        let Some((t, f, text)) = a.trace(r.attempt).and_then(peak_facts) else {
            continue;
        };
        let color = outcome_color(r);
        let s = chart.draw_series(std::iter::once(TriangleMarker::new(
            (t, f),
            7,
            color.filled(),
        )))?;
        if first_peak {
            s.label("each attempt's peak stroke force (▲, with what the tool did then)")
                .legend(move |(x, y)| TriangleMarker::new((x + 10, y), 6, color.filled()));
            series.push("peak force".to_string());
            first_peak = false;
        }
        chart.draw_series(std::iter::once(Text::new(
            text,
            (t, f),
            TextStyle::from((FAMILY, 12))
                .color(&color)
                .pos(Pos::new(HPos::Right, VPos::Bottom)),
        )))?;
    }
    // Each attempt's target force, dashed in its colour.
    let targets: Vec<(f64, RGBColor)> = rows
        .iter()
        .map(|r| (r.target_force_n, outcome_color(r)))
        .collect();
    for (i, (f, color)) in targets.iter().enumerate() {
        let s = chart.draw_series(DashedLineSeries::new(
            vec![(0.0, *f), (t_max * 1.02, *f)],
            8,
            6,
            color.stroke_width(1),
        ))?;
        if i == 0 {
            let c = *color;
            s.label("target force of each attempt (dashed)")
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 8, y)], c));
            series.push("target force".to_string());
        }
    }
    // Lower right: under the strokes' forces, clear of the touch-down and the peak labels.
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FAMILY, 13))
        .draw()?;
    Ok(series)
}

/// The peak of a trace's stroke ticks: (t s, force N, a label of the facts at that tick — the
/// contact and engagement state, where the tool was along the vegetable, and its speed over the
/// 0.1 s before and after).
fn peak_facts(tr: &super::ForceTrace) -> Option<(f64, f64, String)> {
    let (i, p) = tr
        .points
        .iter()
        .enumerate()
        .filter(|(_, p)| p.stroke)
        .max_by(|a, b| a.1.normal_true_n.total_cmp(&b.1.normal_true_n))?;
    let speed = |from: usize, to: usize| -> Option<f64> {
        let (a, b) = (tr.points.get(from)?, tr.points.get(to)?);
        let d: f64 = (0..3)
            .map(|k| (b.tool_m[k] - a.tool_m[k]) * (b.tool_m[k] - a.tool_m[k]))
            .sum();
        let dt = b.t_s - a.t_s;
        (dt > 0.0).then(|| 1000.0 * libm::sqrt(d) / dt)
    };
    // 1 kHz ticks: 100 points are 0.1 s.
    let before = speed(i.saturating_sub(100), i);
    let after = speed(i, (i + 100).min(tr.points.len() - 1));
    let along_mm = 1000.0 * (p.tool_m[0] - tr.vegetable_m[0]);
    let state = match (p.in_contact, p.engaged) {
        (true, true) => "in contact, blade engaged",
        (true, false) => "in contact, not engaged",
        _ => "no contact",
    };
    let motion = match (before, after) {
        (Some(b), Some(a)) => format!(", tool {b:.0} → {a:.0} mm/s"),
        _ => String::new(),
    };
    Some((
        p.t_s,
        p.normal_true_n,
        format!(
            "peak {:.2} N: {state}, x {along_mm:+.0} mm from the centroid{motion}",
            p.normal_true_n
        ),
    ))
}

fn draw_actions<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    a: &Analysis,
) -> DrawResult<Vec<String>, DB> {
    let mut paths: Vec<Path2> = Vec::new();
    for r in &a.attempts {
        let Some(tr) = a.trace(r.attempt) else {
            continue;
        };
        let pts: Vec<(f64, f64)> = tr
            .points
            .iter()
            .filter(|p| p.stroke)
            .step_by(5)
            .map(|p| {
                (
                    1e3 * (p.tool_m[0] - tr.vegetable_m[0]),
                    1e3 * (p.tool_m[2] - tr.vegetable_m[2]),
                )
            })
            .collect();
        let color = palette(r.action as usize);
        paths.push((
            format!(
                "attempt {}: action {} (cluster {}), {:.2} N — {}",
                r.attempt, r.action, r.cluster, r.target_force_n, r.outcome
            ),
            color,
            pts,
        ));
    }
    let all = paths.iter().flat_map(|(_, _, p)| p.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y) in all {
        x0 = x0.min(*x);
        x1 = x1.max(*x);
        y0 = y0.min(*y);
        y1 = y1.max(*y);
    }
    if x0 > x1 {
        (x0, x1, y0, y1) = (-1.0, 1.0, -1.0, 1.0);
    }
    let mut chart = ChartBuilder::on(root)
        .caption(
            "Explored contact trajectories (the stroke of every attempt)",
            (FAMILY, 22),
        )
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(span(x0, x1, 0.05), span(y0, y1, 0.25))?;
    chart
        .configure_mesh()
        .x_desc("tool x − vegetable centroid x [mm] (base frame)")
        .y_desc("tool z − vegetable centroid z [mm]")
        .label_style((FAMILY, 14))
        .draw()?;
    let mut series = Vec::new();
    for (label, color, pts) in paths {
        chart
            .draw_series(LineSeries::new(pts, color.stroke_width(2)))?
            .label(label.clone())
            .legend(legend_line(color));
        series.push(label);
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FAMILY, 13))
        .draw()?;
    Ok(series)
}

fn draw_q<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    a: &Analysis,
) -> DrawResult<Vec<String>, DB> {
    let n_max = a.attempts.iter().map(|r| r.attempt).max().unwrap_or(1);
    let (mut q0, mut q1) = (0.0f64, 0.0f64);
    for s in &a.q_history {
        for q in &s.q {
            q0 = q0.min(*q);
            q1 = q1.max(*q);
        }
    }
    // The legend sits in the lower left, under the data: room below the lowest Q for its rows
    // (about 20 px each of a plot about 480 px high).
    let used = |c: u8| a.q_history.iter().any(|s| s.cluster == c);
    let rows = a.actions.iter().filter(|x| used(x.cluster)).count();
    let legend = ((rows as f64 * 20.0 + 24.0) / 480.0).min(0.6);
    let range = span(q0, q1, 0.1);
    let below = (range.end - range.start) * legend / (1.0 - legend);
    let mut chart = ChartBuilder::on(root)
        .caption("Q values per action after each attempt", (FAMILY, 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(-0.25..n_max as f64 + 0.25, (range.start - below)..range.end)?;
    chart
        .configure_mesh()
        .x_labels(4 * n_max as usize + 3)
        .x_label_formatter(&integer_label)
        .x_desc(
            "attempt (0: before the first; each point is the Q value after that attempt's update)",
        )
        .y_desc("Q(s, a) [reward units]")
        .label_style((FAMILY, 14))
        .draw()?;
    let mut series = Vec::new();
    // Actions of a cluster no attempt used have no Q history: no series.
    for (i, act) in a.actions.iter().filter(|x| used(x.cluster)).enumerate() {
        // Where the action's line starts: its Q before the first attempt that used it.
        let start = a
            .attempts
            .iter()
            .find(|r| r.cluster == act.cluster && r.action == act.action)
            .and_then(|r| r.q_before.map(|q| (r.attempt as f64 - 1.0, q)));
        let pts: Vec<(f64, f64)> = start
            .into_iter()
            .chain(
                a.q_history
                    .iter()
                    .filter(|s| s.cluster == act.cluster)
                    .filter(|s| start.is_none_or(|(x, _)| s.attempt as f64 > x))
                    .filter_map(|s| s.q.get(act.action as usize).map(|q| (s.attempt as f64, *q))),
            )
            .collect();
        let color = palette(i);
        let label = format!(
            "cluster {}, action {} ({:.2} N), row `{}`",
            act.cluster,
            act.action,
            act.target_force_n,
            a.q_history
                .iter()
                .find(|s| s.cluster == act.cluster)
                .map_or("-", |s| s.state.as_str())
        );
        chart
            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))?
            .label(label.clone())
            .legend(legend_line(color));
        chart.draw_series(pts.iter().map(|p| Circle::new(*p, 4, color.filled())))?;
        series.push(label);
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FAMILY, 13))
        .draw()?;
    Ok(series)
}

fn draw_peeled<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    a: &Analysis,
) -> DrawResult<Vec<String>, DB> {
    let n_max = a.attempts.iter().map(|r| r.attempt).max().unwrap_or(1);
    let goal = lfd_sim::world::sensors::PEELED_STATE_FRACTION;
    let gain: Vec<(f64, f64)> = a
        .attempts
        .iter()
        .filter_map(|r| {
            r.peeled_fraction_gained
                .map(|g| (r.attempt as f64, 100.0 * g))
        })
        .collect();
    let seen: Vec<(f64, f64)> = a
        .attempts
        .iter()
        .filter_map(|r| {
            r.camera
                .visible_peeled_last
                .map(|g| (r.attempt as f64, 100.0 * g))
        })
        .collect();
    let top = gain
        .iter()
        .chain(&seen)
        .map(|p| p.1)
        .fold(100.0 * goal, f64::max);
    let mut chart = ChartBuilder::on(root)
        .caption("Peeled fraction per attempt (camera)", (FAMILY, 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.5..n_max as f64 + 0.5, 0.0..top * 1.2)?;
    chart
        .configure_mesh()
        .x_labels(2 * n_max as usize + 2)
        .x_label_formatter(&integer_label)
        .x_desc("attempt")
        .y_desc("visible peeled fraction [%]")
        .label_style((FAMILY, 14))
        .draw()?;
    let mut series = Vec::new();
    let c1 = palette(0);
    chart
        .draw_series(
            gain.iter().map(|(x, y)| {
                Rectangle::new([(x - 0.3, 0.0), (x + 0.3, *y)], c1.mix(0.7).filled())
            }),
        )?
        .label("gain credited to the attempt")
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], c1.filled()));
    series.push("gain credited to the attempt".to_string());
    let c2 = palette(1);
    chart
        .draw_series(LineSeries::new(seen.clone(), c2.stroke_width(2)))?
        .label("visible peeled at the attempt's end")
        .legend(legend_line(c2));
    chart.draw_series(seen.iter().map(|p| Circle::new(*p, 4, c2.filled())))?;
    series.push("visible peeled at the attempt's end".to_string());
    let c3 = RGBColor(0, 150, 60);
    chart
        .draw_series(DashedLineSeries::new(
            vec![(0.5, 100.0 * goal), (n_max as f64 + 0.5, 100.0 * goal)],
            8,
            6,
            c3.stroke_width(2),
        ))?
        .label(format!("goal `peeled`: gain ≥ {:.0}%", 100.0 * goal))
        .legend(legend_line(c3));
    series.push("goal threshold".to_string());
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FAMILY, 13))
        .draw()?;
    Ok(series)
}

fn draw_demo<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    a: &Analysis,
) -> DrawResult<Vec<String>, DB> {
    let d = &a.demo;
    let pts: Vec<(f64, f64)> = d.hand.iter().map(|(_, p)| (p[0], p[2])).collect();
    let all = pts
        .iter()
        .copied()
        .chain(d.objects.iter().map(|(_, p)| (p[0], p[2])));
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y) in all {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    let mut chart = ChartBuilder::on(root)
        .caption(
            "Demonstration: the hand (HandRight) with the keypoints, side view",
            (FAMILY, 22),
        )
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(span(x0, x1, 0.08), span(y0, y1, 0.12))?;
    chart
        .configure_mesh()
        .x_desc("x (forward) [m], base frame")
        .y_desc("z (up) [m]")
        .label_style((FAMILY, 14))
        .draw()?;
    let mut series = Vec::new();
    let hand = palette(0);
    chart
        // 1 px: the Kinect's jitter zigzags, and plotters' wide polylines draw miter spikes at
        // sharp corners.
        .draw_series(LineSeries::new(pts, hand.stroke_width(1)))?
        .label("hand (HandRight), every Kinect frame")
        .legend(legend_line(hand));
    series.push("hand".to_string());
    for (i, p) in d.piks.iter().enumerate() {
        let c = palette(i + 3);
        let at = (p.hand_m[0], p.hand_m[2]);
        chart
            .draw_series(std::iter::once(Circle::new(at, 7, c.filled())))?
            .label(format!("{} (t {:.2} s)", p.label, p.t_s))
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, c.filled()));
        chart.draw_series(std::iter::once(Text::new(
            format!("PIK {}", p.index),
            at,
            (FAMILY, 14).into_font(),
        )))?;
        series.push(p.label.clone());
    }
    let grey = RGBColor(90, 90, 90);
    chart.draw_series(
        d.objects
            .iter()
            .map(|(_, p)| Cross::new((p[0], p[2]), 6, grey)),
    )?;
    chart.draw_series(d.objects.iter().map(|(n, p)| {
        Text::new(
            n.clone(),
            (p[0], p[2]),
            (FAMILY, 12).into_font().color(&grey),
        )
    }))?;
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FAMILY, 13))
        .draw()?;
    Ok(series)
}

fn kinds(a: &Analysis) -> Vec<(Kind, String, String)> {
    let mut v = Vec::new();
    for veg in &a.vegetables {
        v.push((
            Kind::Force(veg.vegetable_index),
            format!("force_vegetable_{}", veg.vegetable_index + 1),
            format!(
                "Normal force against time, vegetable {} ({})",
                veg.vegetable_index + 1,
                veg.vegetable
            ),
        ));
    }
    v.push((
        Kind::Actions,
        "actions".to_string(),
        "Explored contact trajectories".to_string(),
    ));
    v.push((
        Kind::QValues,
        "q_values".to_string(),
        "Q values per action over the attempts".to_string(),
    ));
    v.push((
        Kind::Peeled,
        "peeled".to_string(),
        "Peeled fraction per attempt".to_string(),
    ));
    if !a.demo.hand.is_empty() {
        v.push((
            Kind::Demo,
            "demo".to_string(),
            "The demonstration's hand trajectory and keypoints".to_string(),
        ));
    }
    v
}

/// Every figure as SVG text (the HTML page embeds these).
pub fn figures(a: &Analysis) -> anyhow::Result<Vec<Figure>> {
    // The SVG backend measures text with the same font (legend boxes, label areas).
    register_font()?;
    let mut out = Vec::new();
    for (kind, name, title) in kinds(a) {
        let mut svg = String::new();
        let series = {
            let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
            let s = draw(&root, a, kind).map_err(|e| anyhow!("drawing {name}.svg: {e}"))?;
            root.present()
                .map_err(|e| anyhow!("drawing {name}.svg: {e}"))?;
            s
        };
        out.push(Figure {
            name,
            title,
            series,
            svg,
        });
    }
    Ok(out)
}

/// Writes every figure as `DIR/<name>.svg` and `DIR/<name>.png`; returns the files written.
pub fn write_plots(a: &Analysis, dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    register_font()?;
    std::fs::create_dir_all(dir)
        .with_context(|| format!("{}: creating the folder", dir.display()))?;
    let mut files = Vec::new();
    for fig in figures(a)? {
        let svg = dir.join(format!("{}.svg", fig.name));
        crate::output::write_file(&svg, fig.svg.as_bytes())
            .with_context(|| format!("{}: writing", svg.display()))?;
        files.push(svg);
        let png = dir.join(format!("{}.png", fig.name));
        let kind = kinds(a)
            .into_iter()
            .find(|(_, n, _)| *n == fig.name)
            .map(|(k, _, _)| k)
            .ok_or_else(|| anyhow!("no figure named {}", fig.name))?;
        // Drawn into the temporary file beside it (the encoder picks PNG by the extension
        // the temporary name keeps), then synced and renamed into place.
        let tmp = crate::output::temp_path(&png);
        let drawn = (|| {
            let root =
                super::png::Png::new(BitMapBackend::new(&tmp, SIZE), font()?).into_drawing_area();
            draw(&root, a, kind).map_err(|e| anyhow!("{}: drawing: {e}", png.display()))?;
            root.present()
                .map_err(|e| anyhow!("{}: writing: {e}", png.display()))?;
            drop(root);
            crate::output::commit(&tmp, &png).with_context(|| format!("{}: writing", png.display()))
        })();
        if drawn.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        drawn?;
        files.push(png);
    }
    Ok(files)
}
