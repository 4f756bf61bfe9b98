//! The demonstration figure: the demonstrator's hand, raw and smoothed for display, with the
//! keypoints and the objects, labels placed so that none overlaps another.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::chart::{
    axes, bounds, chart_and_legend, draw_marker, entry, palette, pik_color, place_labels, plot_box,
    polyline, span, Axes, Dash, DrawResult, Entry, Mark, Point,
};
use crate::analyze::Analysis;

/// Frame times within this of the window's edge are inside it (a symmetric window whatever the
/// rounding of the times).
const EPS_S: f64 = 1e-9;

/// The hand's track smoothed for display: the mean of the frames within ±`half_s` of each.
pub(super) fn smoothed(hand: &[(f64, [f64; 3])], half_s: f64) -> Vec<(f64, [f64; 3])> {
    let mut out = Vec::with_capacity(hand.len());
    let (mut lo, mut hi) = (0usize, 0usize);
    let mut sum = [0.0; 3];
    for &(t, _) in hand {
        while hi < hand.len() && hand[hi].0 <= t + half_s + EPS_S {
            (0..3).for_each(|k| sum[k] += hand[hi].1[k]);
            hi += 1;
        }
        while hand[lo].0 < t - half_s - EPS_S {
            (0..3).for_each(|k| sum[k] -= hand[lo].1[k]);
            lo += 1;
        }
        let n = (hi - lo) as f64;
        out.push((t, [sum[0] / n, sum[1] / n, sum[2] / n]));
    }
    out
}

/// Half the window of the hand's display smoothing.
pub(super) const SMOOTH_HALF_S: f64 = 0.3;

pub(super) fn demo_legend(a: &Analysis) -> Vec<Entry> {
    let mut v = vec![
        entry(
            "hand (HandRight), every Kinect frame",
            Mark::line(RGBColor(185, 185, 185), Dash::Solid, 1),
        ),
        entry(
            format!(
                "hand smoothed for display ({:.1} s moving mean); the keypoints on it",
                2.0 * SMOOTH_HALF_S
            ),
            Mark::line(palette(0), Dash::Solid, 2),
        ),
    ];
    for (i, p) in a.demo.piks.iter().enumerate() {
        v.push(entry(
            format!("{} (t {:.2} s)", p.label, p.t_s),
            Mark::point(pik_color(i), Point::Dot),
        ));
    }
    v
}

pub(super) fn draw_demo<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    a: &Analysis,
) -> DrawResult<Vec<Entry>, DB> {
    let d = &a.demo;
    let raw: Vec<(f64, f64)> = d.hand.iter().map(|(_, p)| (p[0], p[2])).collect();
    let smooth = smoothed(&d.hand, SMOOTH_HALF_S);
    let objects: Vec<(f64, f64)> = d.objects.iter().map(|(_, p)| (p[0], p[2])).collect();
    let b = bounds(raw.iter().chain(&objects), [0.0, 1.0, 0.0, 1.0]);
    let legend = demo_legend(a);
    let area = chart_and_legend(root, &legend, 2)?;
    let mut chart = axes(
        &area,
        &Axes::new(
            "Demonstration: the hand (HandRight) with the keypoints, side view",
            span(b[0], b[1], 0.08),
            span(b[2], b[3], 0.12),
        )
        .desc("x (forward) [m], base frame", "z (up) [m]"),
    )?;
    // 1 px: the Kinect's jitter zigzags, and plotters' wide polylines draw miter spikes at
    // sharp corners.
    polyline(&mut chart, raw, RGBColor(185, 185, 185), Dash::Solid, 1)?;
    let line: Vec<(f64, f64)> = smooth.iter().map(|(_, p)| (p[0], p[2])).collect();
    polyline(&mut chart, line, palette(0), Dash::Solid, 2)?;
    let mut labels = Vec::new();
    let mut keep_clear = Vec::new();
    for (i, p) in d.piks.iter().enumerate() {
        // On the smoothed track at the keypoint's time (the raw frame is in the grey line).
        let at = smooth
            .iter()
            .min_by(|x, y| (x.0 - p.t_s).abs().total_cmp(&(y.0 - p.t_s).abs()))
            .map_or(p.hand_m, |(_, q)| *q);
        let px = chart.backend_coord(&(at[0], at[2]));
        draw_marker(root, px, pik_color(i), Point::Dot, 6)?;
        keep_clear.push([px.0 - 7, px.1 - 7, px.0 + 7, px.1 + 7]);
        labels.push((format!("PIK {}", p.index), px, pik_color(i)));
    }
    let grey = RGBColor(90, 90, 90);
    for (n, p) in &d.objects {
        let px = chart.backend_coord(&(p[0], p[2]));
        root.draw(&Cross::new(px, 6, grey))?;
        keep_clear.push([px.0 - 6, px.1 - 6, px.0 + 6, px.1 + 6]);
        labels.push((n.clone(), px, grey));
    }
    place_labels(root, (plot_box(&chart), keep_clear), labels, 13)?;
    Ok(legend)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hand_is_smoothed_for_display_without_moving_its_mean() {
        // A 30 Hz zig-zag of ±2 cm around a slow ramp.
        let hand: Vec<(f64, [f64; 3])> = (0..90)
            .map(|i| {
                let t = i as f64 / 30.0;
                let z = if i % 2 == 0 { 0.02 } else { -0.02 };
                (t, [0.1 * t, 0.0, z])
            })
            .collect();
        let s = smoothed(&hand, SMOOTH_HALF_S);
        assert_eq!(s.len(), hand.len());
        // Away from the ends the zig-zag is gone (±2 cm → under 2 mm) and x follows the ramp.
        for (i, (t, p)) in s.iter().enumerate().skip(10).take(70) {
            assert!(p[2].abs() < 0.002, "frame {i}: z {}", p[2]);
            assert!((p[0] - 0.1 * t).abs() < 1e-3, "frame {i}: x {}", p[0]);
        }
    }
}
