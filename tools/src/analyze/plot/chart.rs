//! The drawing every figure shares: colours, line styles and markers, the axes, the legend
//! drawn below or beside the data, labels placed so that none overlaps another, and the
//! splitting of a trace into the runs of consecutive ticks a line may join.

use std::ops::Range;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::FAMILY;
use crate::analyze::{AttemptRow, TracePoint};

/// Ticks are 1 ms apart within a skill; a larger step between two trace points is a gap
/// (a retract or a transport between two strokes), where a line must not be drawn.
pub(super) const GAP_S: f64 = 0.0015;
/// Legend rows.
pub(super) const ROW: u32 = 19;

/// Ten distinguishable colours (Tableau 10), one per series.
pub(super) fn palette(i: usize) -> RGBColor {
    const P: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
    ];
    P[i % P.len()]
}

/// Keypoint colours: distinct from each other and from the hand's blue (the palette's first).
pub(super) fn pik_color(i: usize) -> RGBColor {
    match i % 10 {
        9 => RGBColor(0, 0, 0),
        k => palette(k + 1),
    }
}

/// How a line is drawn: an attempt's outcome is its line style.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Dash {
    Solid,
    Dashed,
    Dotted,
}

/// A point marker.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Point {
    Dot,
    Ring,
    Triangle,
    Cross,
}

/// What a legend entry shows before its text.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Mark {
    pub(super) line: Option<(RGBColor, Dash, u32)>,
    pub(super) band: Option<RGBAColor>,
    pub(super) point: Option<(RGBColor, Point)>,
}

impl Mark {
    pub(super) fn line(color: RGBColor, dash: Dash, width: u32) -> Mark {
        Mark {
            line: Some((color, dash, width)),
            band: None,
            point: None,
        }
    }
    pub(super) fn band(color: RGBAColor) -> Mark {
        Mark {
            line: None,
            band: Some(color),
            point: None,
        }
    }
    pub(super) fn point(color: RGBColor, point: Point) -> Mark {
        Mark {
            line: None,
            band: None,
            point: Some((color, point)),
        }
    }
    pub(super) fn with_point(mut self, color: RGBColor, point: Point) -> Mark {
        self.point = Some((color, point));
        self
    }
}

/// A legend entry.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Entry {
    pub(super) label: String,
    pub(super) mark: Mark,
}

pub(super) fn entry(label: impl Into<String>, mark: Mark) -> Entry {
    Entry {
        label: label.into(),
        mark,
    }
}

/// An attempt's outcome as line style and end marker.
pub(super) fn outcome_style(r: &AttemptRow) -> (Dash, Point) {
    match r.outcome.as_str() {
        "success" => (Dash::Solid, Point::Dot),
        "incomplete" => (Dash::Dotted, Point::Ring),
        _ => (Dash::Dashed, Point::Cross),
    }
}

pub(super) fn outcome_label(r: &AttemptRow) -> String {
    match &r.reason {
        Some(reason) => format!("{} ({reason})", r.outcome),
        None => r.outcome.clone(),
    }
}

/// A range that is never empty.
pub(super) fn span(lo: f64, hi: f64, pad: f64) -> Range<f64> {
    let (lo, hi) = if hi - lo < 1e-9 {
        (lo - 0.5, hi + 0.5)
    } else {
        (lo, hi)
    };
    let p = (hi - lo) * pad;
    (lo - p)..(hi + p)
}

/// The bounds of a set of points, or `fallback` for none.
pub(super) fn bounds<'p>(
    pts: impl Iterator<Item = &'p (f64, f64)>,
    fallback: [f64; 4],
) -> [f64; 4] {
    let mut b = [f64::MAX, f64::MIN, f64::MAX, f64::MIN];
    for (x, y) in pts {
        b = [b[0].min(*x), b[1].max(*x), b[2].min(*y), b[3].max(*y)];
    }
    if b[0] > b[1] {
        fallback
    } else {
        b
    }
}

/// Attempt axes: a label at whole numbers only.
pub(super) fn integer_label(x: &f64) -> String {
    if (x - x.round()).abs() < 1e-9 {
        format!("{}", x.round() as i64)
    } else {
        String::new()
    }
}

pub(super) type DrawResult<T, DB> =
    Result<T, DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;
pub(super) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// One chart's axes: its caption, ranges and axis descriptions.
pub(super) struct Axes<'s> {
    caption: &'s str,
    caption_size: u32,
    x: Range<f64>,
    y: Range<f64>,
    x_desc: &'s str,
    y_desc: &'s str,
    /// Label the x axis at whole numbers only, with this many candidate labels.
    integer_x: Option<usize>,
}

impl<'s> Axes<'s> {
    /// A chart with its caption (22 px) and ranges; the axis descriptions next.
    pub(super) fn new(caption: &'s str, x: Range<f64>, y: Range<f64>) -> Axes<'s> {
        Axes {
            caption,
            caption_size: 22,
            x,
            y,
            x_desc: "",
            y_desc: "",
            integer_x: None,
        }
    }
    pub(super) fn desc(mut self, x_desc: &'s str, y_desc: &'s str) -> Axes<'s> {
        (self.x_desc, self.y_desc) = (x_desc, y_desc);
        self
    }
    pub(super) fn caption_size(mut self, size: u32) -> Axes<'s> {
        self.caption_size = size;
        self
    }
    pub(super) fn integer_x(mut self, labels: usize) -> Axes<'s> {
        self.integer_x = Some(labels);
        self
    }
}

/// The chart boilerplate every figure shares: caption, margins, label areas, mesh, fonts.
pub(super) fn axes<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    ax: &Axes,
) -> DrawResult<Chart<'a, DB>, DB> {
    let mut chart = ChartBuilder::on(area)
        .caption(ax.caption, (FAMILY, ax.caption_size))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(ax.x.clone(), ax.y.clone())?;
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(ax.x_desc)
        .y_desc(ax.y_desc)
        .label_style((FAMILY, 14));
    if let Some(n) = ax.integer_x {
        mesh.x_labels(n).x_label_formatter(&integer_label);
    }
    mesh.draw()?;
    Ok(chart)
}

/// A line in `color` and `dash` through `pts`.
pub(super) fn polyline<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    pts: Vec<(f64, f64)>,
    color: RGBColor,
    dash: Dash,
    width: u32,
) -> DrawResult<(), DB> {
    let style = color.stroke_width(width);
    match dash {
        Dash::Solid => chart.draw_series(LineSeries::new(pts, style)).map(drop),
        Dash::Dashed => chart
            .draw_series(DashedLineSeries::new(pts, 7, 5, style))
            .map(drop),
        Dash::Dotted => chart
            .draw_series(DashedLineSeries::new(pts, 2, 4, style))
            .map(drop),
    }
}

/// Draws a marker on `area` at pixel `at` (relative to the area).
pub(super) fn draw_marker<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    at: (i32, i32),
    color: RGBColor,
    point: Point,
    size: i32,
) -> DrawResult<(), DB> {
    let (x, y) = at;
    match point {
        Point::Dot => area.draw(&Circle::new(at, size, color.filled())),
        Point::Ring => area.draw(&Circle::new(at, size, color.stroke_width(2))),
        Point::Triangle => area.draw(&TriangleMarker::new(at, size + 1, color.filled())),
        Point::Cross => {
            let s = size;
            area.draw(&PathElement::new(
                vec![(x - s, y - s), (x + s, y + s)],
                color.stroke_width(3),
            ))?;
            area.draw(&PathElement::new(
                vec![(x - s, y + s), (x + s, y - s)],
                color.stroke_width(3),
            ))
        }
    }
}

/// The legend's height for `n` entries in `columns` columns.
pub(super) fn legend_height(n: usize, columns: usize) -> u32 {
    n.div_ceil(columns.max(1)) as u32 * ROW + 16
}

/// Draws the entries into `area` (below or beside the data, never on it), in columns.
pub(super) fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
    columns: usize,
) -> DrawResult<(), DB> {
    let (w, _) = area.dim_in_pixel();
    let columns = columns.max(1);
    let rows = entries.len().div_ceil(columns);
    let col_w = (w as i32 - 24) / columns as i32;
    let style = TextStyle::from((FAMILY, 13)).pos(Pos::new(HPos::Left, VPos::Center));
    for (i, e) in entries.iter().enumerate() {
        let (col, row) = ((i / rows.max(1)) as i32, (i % rows.max(1)) as i32);
        let x = 16 + col * col_w;
        let y = 10 + row * ROW as i32 + ROW as i32 / 2;
        if let Some(c) = e.mark.band {
            area.draw(&Rectangle::new([(x, y - 6), (x + 26, y + 6)], c.filled()))?;
        }
        if let Some((c, dash, width)) = e.mark.line {
            let style = c.stroke_width(width.max(2));
            let pieces: &[(i32, i32)] = match dash {
                Dash::Solid => &[(0, 26)],
                Dash::Dashed => &[(0, 8), (13, 21)],
                Dash::Dotted => &[(0, 2), (6, 8), (12, 14), (18, 20), (24, 26)],
            };
            for (a, b) in pieces {
                area.draw(&PathElement::new(vec![(x + a, y), (x + b, y)], style))?;
            }
        }
        if let Some((c, p)) = e.mark.point {
            draw_marker(area, (x + 13, y), c, p, 5)?;
        }
        area.draw(&Text::new(e.label.clone(), (x + 34, y), style.clone()))?;
    }
    Ok(())
}

/// Splits `root` into the chart (top) and the legend below it, and draws the legend.
pub(super) fn chart_and_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    entries: &[Entry],
    columns: usize,
) -> DrawResult<DrawingArea<DB, Shift>, DB> {
    let (_, h) = root.dim_in_pixel();
    let legend_h = legend_height(entries.len(), columns);
    let (chart, legend) = root.split_vertically(h.saturating_sub(legend_h));
    draw_legend(&legend, entries, columns)?;
    Ok(chart)
}

/// Places text labels in the data so that none overlaps another or a kept-clear box: each is
/// tried at its anchor, then moved up (and down) a line at a time.
pub(super) struct Placer {
    pub(super) taken: Vec<[i32; 4]>,
}

impl Placer {
    pub(super) fn overlaps(&self, b: [i32; 4]) -> bool {
        self.taken
            .iter()
            .any(|t| b[0] < t[2] && t[0] < b[2] && b[1] < t[3] && t[1] < b[3])
    }

    /// The top-left corner for a `w`×`h` label wanted with its lower left at `at` (pixels).
    pub(super) fn place(
        &mut self,
        at: (i32, i32),
        (w, h): (i32, i32),
        bounds: [i32; 4],
    ) -> (i32, i32) {
        let x = at.0.clamp(bounds[0], (bounds[2] - w).max(bounds[0]));
        let mut best = (x, at.1 - h);
        for k in 0..40 {
            // 0, up 1, down 1, up 2, …
            let step = if k % 2 == 0 { -(k / 2) } else { k / 2 + 1 };
            let y = (at.1 - h + step * (h + 2)).clamp(bounds[1], (bounds[3] - h).max(bounds[1]));
            let b = [x, y, x + w, y + h];
            if !self.overlaps(b) {
                best = (x, y);
                break;
            }
        }
        self.taken.push([best.0, best.1, best.0 + w, best.1 + h]);
        best
    }
}

/// Draws `labels` (text, anchor in backend pixels, colour) on `root` with no two overlapping;
/// a label moved away from its anchor gets a thin leader line to it.
pub(super) fn place_labels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    plot: ([i32; 4], Vec<[i32; 4]>),
    labels: Vec<(String, (i32, i32), RGBColor)>,
    size: u32,
) -> DrawResult<(), DB> {
    let (bounds, keep_clear) = plot;
    let mut placer = Placer { taken: keep_clear };
    for (text, at, color) in labels {
        let style = TextStyle::from((FAMILY, size)).color(&color);
        let (w, h) = root.estimate_text_size(&text, &style)?;
        let (w, h) = (w as i32 + 4, h as i32 + 2);
        let (x, y) = placer.place((at.0 + 6, at.1 - 4), (w, h), bounds);
        if (y + h / 2 - at.1).abs() > h {
            let end = (x, if y > at.1 { y } else { y + h });
            root.draw(&PathElement::new(vec![at, end], color.mix(0.6)))?;
        }
        // On a white ground: a label over a line stays readable.
        root.draw(&Rectangle::new(
            [(x, y), (x + w, y + h)],
            WHITE.mix(0.8).filled(),
        ))?;
        root.draw(&Text::new(text, (x + 2, y + 1), style))?;
    }
    Ok(())
}

/// The plotting area of a chart in backend pixels (left, top, right, bottom).
pub(super) fn plot_box<DB: DrawingBackend>(chart: &Chart<'_, DB>) -> [i32; 4] {
    let (x, y) = chart.plotting_area().get_pixel_range();
    [x.start, y.start, x.end, y.end]
}

/// The runs of consecutive ticks of a trace (a gap is a skill between two strokes that has no
/// force trace): each run is drawn as a line of its own.
pub(super) fn runs(
    points: &[TracePoint],
    keep: impl Fn(&TracePoint) -> bool,
) -> Vec<Vec<&TracePoint>> {
    let mut out: Vec<Vec<&TracePoint>> = Vec::new();
    let mut last: Option<f64> = None;
    for p in points {
        if !keep(p) {
            last = None;
            continue;
        }
        match (last, out.last_mut()) {
            (Some(t), Some(run)) if p.t_s - t <= GAP_S => run.push(p),
            _ => out.push(vec![p]),
        }
        last = Some(p.t_s);
    }
    out
}

/// Every `every`-th point of a run and its last.
pub(super) fn thin<T: Copy>(run: &[T], every: usize) -> Vec<T> {
    let mut v: Vec<T> = run.iter().step_by(every.max(1)).copied().collect();
    if let Some(last) = run.last() {
        if run.len() > 1 && !(run.len() - 1).is_multiple_of(every.max(1)) {
            v.push(*last);
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tick(t_s: f64, stroke: bool) -> TracePoint {
        TracePoint {
            t_s,
            normal_true_n: 0.5,
            normal_sensed_n: 0.5,
            tool_m: [0.0; 3],
            stroke,
            in_contact: true,
            engaged: false,
        }
    }

    #[test]
    fn a_trace_is_split_where_a_skill_without_force_ran_between_two_strokes() {
        // Stroke 1 at 0–2 ms, a retract (no trace), stroke 2 at 1.000–1.002 s.
        let pts: Vec<TracePoint> = [0.0, 0.001, 0.002, 1.0, 1.001, 1.002]
            .iter()
            .map(|t| tick(*t, true))
            .collect();
        let r = runs(&pts, |_| true);
        assert_eq!(r.len(), 2);
        assert_eq!((r[0].len(), r[1].len()), (3, 3));
        // A filter also splits: the touch-down between two stroke ticks is a gap.
        let mut pts = pts;
        pts[1].stroke = false;
        let r = runs(&pts, |p| p.stroke);
        assert_eq!(r.iter().map(Vec::len).collect::<Vec<_>>(), vec![1, 1, 3]);
    }

    #[test]
    fn thinning_keeps_the_last_point() {
        let v: Vec<u32> = (0..10).collect();
        assert_eq!(thin(&v, 4), vec![0, 4, 8, 9]);
        assert_eq!(thin(&v, 3), vec![0, 3, 6, 9]);
    }

    #[test]
    fn placed_labels_never_overlap() {
        let mut p = Placer {
            taken: vec![[95, 95, 105, 105]],
        };
        let bounds = [0, 0, 400, 300];
        // Ten labels wanted at (almost) the same place, over a kept-clear marker.
        let boxes: Vec<[i32; 4]> = (0..10)
            .map(|i| {
                let (x, y) = p.place((100 + i, 100), (80, 14), bounds);
                [x, y, x + 80, y + 14]
            })
            .collect();
        for (i, a) in boxes.iter().enumerate() {
            assert!(
                a[0] >= 0 && a[1] >= 0 && a[2] <= 400 && a[3] <= 300,
                "{a:?}"
            );
            assert!(
                !(a[0] < 105 && 95 < a[2] && a[1] < 105 && 95 < a[3]),
                "label {i} covers the marker: {a:?}"
            );
            for b in &boxes[..i] {
                let overlap = a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3];
                assert!(!overlap, "{a:?} overlaps {b:?}");
            }
        }
    }
}
