//! Signal processing of the perceived demonstration: filling untracked samples, zero-phase
//! median and mean filters (the demonstration is processed offline, whole, so centred windows
//! cost no delay), measuring the noise of a track from the data itself, and turning a gap signal
//! into a debounced contact signal (hysteresis, minimum dwell, and the dating of each flip).
//! It owns these numerics; it must not know what the signals mean.

use super::geometry::V3;

/// Fills missing samples by linear interpolation in time between the nearest present ones,
/// holding the first and last present values at the ends. None when nothing is present.
pub fn fill(times_s: &[f64], xs: &[Option<V3>]) -> Option<Vec<V3>> {
    let present: Vec<usize> = (0..xs.len()).filter(|&i| xs[i].is_some()).collect();
    let (&first, &last) = (present.first()?, present.last()?);
    let mut out = Vec::with_capacity(xs.len());
    let mut next = 0usize; // index into `present` of the first present sample ≥ i
    for i in 0..xs.len() {
        while next < present.len() && present[next] < i {
            next += 1;
        }
        let v = match xs[i] {
            Some(v) => v,
            None if i < first => xs[first].unwrap_or_default(),
            None if i > last => xs[last].unwrap_or_default(),
            None => {
                let (a, b) = (present[next - 1], present[next]);
                let (va, vb) = (xs[a].unwrap_or_default(), xs[b].unwrap_or_default());
                let span = times_s[b] - times_s[a];
                let w = if span > 0.0 {
                    (times_s[i] - times_s[a]) / span
                } else {
                    0.0
                };
                va + (vb - va) * w
            }
        };
        out.push(v);
    }
    Some(out)
}

fn median_of(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        return 0.0;
    }
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Centred running median, the window shrinking at the ends.
pub fn median_filter(xs: &[f64], half: usize) -> Vec<f64> {
    let n = xs.len();
    let mut buf = Vec::with_capacity(2 * half + 1);
    (0..n)
        .map(|i| {
            let (lo, hi) = (i.saturating_sub(half), (i + half).min(n.saturating_sub(1)));
            buf.clear();
            buf.extend_from_slice(&xs[lo..=hi]);
            median_of(&mut buf)
        })
        .collect()
}

/// Per-axis centred running median of a track.
pub fn median_filter_v(xs: &[V3], half: usize) -> Vec<V3> {
    let axis = |a: usize| median_filter(&xs.iter().map(|v| v[a]).collect::<Vec<_>>(), half);
    let (x, y, z) = (axis(0), axis(1), axis(2));
    (0..xs.len()).map(|i| V3::new(x[i], y[i], z[i])).collect()
}

/// Centred running mean of a track, the window shrinking symmetrically at the ends (so a
/// ramp stays unbiased there too).
pub fn mean_filter_v(xs: &[V3], half: usize) -> Vec<V3> {
    let n = xs.len();
    (0..n)
        .map(|i| {
            let h = half.min(i).min(n - 1 - i);
            let s = xs[i - h..=i + h].iter().fold(V3::zeros(), |a, b| a + b);
            s / (2 * h + 1) as f64
        })
        .collect()
}

/// Per-axis noise σ of a track from its own samples: the robust spread (1.4826·MAD) of the
/// second difference x_k − (x_{k−1} + x_{k+1})/2 over consecutive present samples, divided by
/// √1.5 (its variance for white noise of σ²). Smooth motion contributes little at 10–60 Hz.
pub fn noise_sigma(xs: &[Option<V3>]) -> Option<f64> {
    let mut r: Vec<f64> = Vec::new();
    for w in xs.windows(3) {
        if let [Some(a), Some(b), Some(c)] = w {
            let d = b - (a + c) * 0.5;
            r.extend([d.x, d.y, d.z]);
        }
    }
    if r.len() < 9 {
        return None;
    }
    let mut abs: Vec<f64> = {
        let m = median_of(&mut r.clone());
        r.iter().map(|v| (v - m).abs()).collect()
    };
    Some(1.4826 * median_of(&mut abs) / 1.5f64.sqrt())
}

/// Runs of equal values: (first, last, value), in order.
pub fn runs(b: &[bool]) -> Vec<(usize, usize, bool)> {
    let mut out = Vec::new();
    let mut start = 0;
    for i in 1..=b.len() {
        if i == b.len() || b[i] != b[start] {
            if !b.is_empty() {
                out.push((start, i - 1, b[start]));
            }
            start = i;
        }
    }
    out
}

/// Contact from a gap signal with hysteresis: in contact below `on`, out of contact above
/// `off` (> on), unchanged in between.
pub fn hysteresis(g: &[f64], on: f64, off: f64) -> Vec<bool> {
    let mut state = g.first().is_some_and(|v| *v < on);
    g.iter()
        .map(|v| {
            if state && *v > off {
                state = false;
            } else if !state && *v < on {
                state = true;
            }
            state
        })
        .collect()
}

/// Removes runs shorter than `min_len` samples (jitter), shortest first (ties: earliest), by
/// giving them their neighbours' value, until every run is long enough or one run is left.
pub fn remove_short_runs(b: &mut [bool], min_len: usize) {
    loop {
        let r = runs(b);
        if r.len() <= 1 {
            return;
        }
        let Some(&(s, e, v)) = r
            .iter()
            .filter(|(s, e, _)| e - s + 1 < min_len)
            .min_by_key(|(s, e, _)| (e - s + 1, *s))
        else {
            return;
        };
        for x in &mut b[s..=e] {
            *x = !v;
        }
    }
}

/// Dates the flips of a debounced contact signal: each contact run shrinks to the frames whose
/// gap is at most the edge's level — halfway between the run's plateau (its median gap) and the
/// hysteresis threshold of that edge, and at least two robust standard deviations of the gap
/// within the run above the plateau. The hysteresis thresholds must clear the noise and so fire
/// early on approach and late on lift-off; the plateau absorbs a constant bias of the estimated
/// geometry (markers off the joint centres, a tool direction from a tilted wrist) and the
/// midpoint does not wait for an object that keeps sinking in after first contact (an apple set
/// into a bowl). Runs touching the ends of the signal keep those ends (no flip there).
pub fn date_contact_runs(b: &mut [bool], g: &[f64], on: f64, off: f64) {
    let n = b.len();
    for (s, e, v) in runs(b) {
        if !v {
            continue;
        }
        let mut vals: Vec<f64> = g[s..=e].to_vec();
        let m = median_of(&mut vals);
        let mut dev: Vec<f64> = g[s..=e].iter().map(|x| (x - m).abs()).collect();
        let spread = (1.4826 * median_of(&mut dev)).max(1e-3);
        let level_on = (0.5 * (m + on)).max(m + 2.0 * spread).min(on);
        let level_off = (0.5 * (m + off)).max(m + 2.0 * spread).min(off);
        let new_s = if s == 0 {
            s
        } else {
            (s..=e).find(|&k| g[k] <= level_on).unwrap_or(s)
        };
        let new_e = if e == n - 1 {
            e
        } else {
            (new_s..=e).rev().find(|&k| g[k] <= level_off).unwrap_or(e)
        };
        for (k, x) in b.iter_mut().enumerate().take(e + 1).skip(s) {
            *x = k >= new_s && k <= new_e;
        }
    }
}

/// The full debounce of one contact signal: hysteresis, dwell, dating, and the dwell again
/// (dating can only shorten contact runs).
pub fn debounce(g: &[f64], on: f64, off: f64, dwell: usize) -> Vec<bool> {
    let mut b = hysteresis(g, on, off);
    remove_short_runs(&mut b, dwell);
    date_contact_runs(&mut b, g, on, off);
    remove_short_runs(&mut b, dwell);
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fill_interpolates_and_holds() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        let xs = [
            None,
            Some(V3::new(1.0, 0.0, 0.0)),
            None,
            Some(V3::new(3.0, 0.0, 0.0)),
            None,
        ];
        let f = fill(&t, &xs).unwrap();
        assert_eq!(
            f.iter().map(|v| v.x).collect::<Vec<_>>(),
            vec![1.0, 1.0, 2.0, 3.0, 3.0]
        );
    }

    #[test]
    fn short_runs_go_and_flips_are_dated_at_the_plateau() {
        let mut b = vec![
            false, false, true, false, false, false, true, true, true, true, false, false,
        ];
        remove_short_runs(&mut b, 2);
        assert_eq!(
            b,
            vec![false, false, false, false, false, false, true, true, true, true, false, false]
        );
        // A gap that falls from 0.05 to a plateau at 0 and rises again: the hysteresis (0.03 on,
        // 0.04 off) fires at 0.025 and leaves at 0.05; the dating moves both flips halfway
        // towards the plateau (0.0155 on the way in, 0.0205 on the way out).
        let g = [
            0.05, 0.04, 0.025, 0.015, 0.0, 0.001, -0.001, 0.0, 0.001, 0.0, 0.02, 0.05, 0.06,
        ];
        let d = debounce(&g, 0.03, 0.04, 2);
        let (t, f) = (true, false);
        assert_eq!(d, vec![f, f, f, t, t, t, t, t, t, t, t, f, f]);
    }
}
