//! Scoring a take's contact keypoints against the KIT dataset's action labels, with the rule
//! of the dataset's README: the demonstrating hand's ground-truth contact keypoints are the
//! first frames of its `Move`, action, `Place` and `Retreat` labels; a detected keypoint
//! matches an unused one within ±0.3 s; keypoints strictly inside the action phase, more than
//! 0.3 s from its ends, are not counted. The naive rule "contact while the hand tip is within
//! 8 cm of the nearest object's centroid" is scored the same way. The labels are read only
//! here, for scoring: nothing of the import or the inference sees them.

use std::path::Path;

use anyhow::Context as _;
use lfd_core::state::DemoState;

/// The matching tolerance of the dataset's README (s).
pub const TOL_S: f64 = 0.3;
/// The naive rule's radius (m).
pub const NAIVE_RADIUS_M: f64 = 0.08;

/// One label segment of a hand (frames inclusive).
#[derive(Debug, Clone, serde::Deserialize)]
pub struct LabelSeg {
    pub start: u32,
    pub end: u32,
    pub label: String,
}

/// A take's labels (`<take>.json`).
#[derive(Debug, Clone, serde::Deserialize)]
pub struct Labels {
    pub main_action: String,
    pub left: Vec<LabelSeg>,
    pub right: Vec<LabelSeg>,
}

impl Labels {
    pub fn read(path: &Path) -> anyhow::Result<Labels> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("{}: cannot read the labels", path.display()))?;
        serde_json::from_str(&text).with_context(|| {
            format!(
                "{}: not a KIT labels file (`main_action`, `left`, `right`)",
                path.display()
            )
        })
    }

    /// The demonstrating hand by the labels: the hand whose labels include the take's action
    /// (both: the right, as the dataset's README scores Mix). For scoring only.
    pub fn demonstrating(&self) -> (&[LabelSeg], lfd_core::scenario::recording::Hand) {
        use lfd_core::scenario::recording::Hand;
        let has = |v: &[LabelSeg]| v.iter().any(|s| s.label == self.main_action);
        if has(&self.right) || !has(&self.left) {
            (&self.right, Hand::Right)
        } else {
            (&self.left, Hand::Left)
        }
    }
}

/// The scored part of the labels: the truth times and the action phase (s).
#[derive(Debug, Clone, PartialEq)]
pub struct Truth {
    pub times_s: Vec<f64>,
    pub phase_s: (f64, f64),
    pub hand: lfd_core::scenario::recording::Hand,
}

/// (true positives, counted detections, truths).
pub type Counts = (usize, usize, usize);

/// The time of a label's frame index in the perceived demonstration (the last frame past the
/// end).
pub fn frame_time_s(demo: &DemoState, k: u32) -> f64 {
    let k = (k as usize).min(demo.frames.len().saturating_sub(1));
    demo.frames
        .get(k)
        .map_or(0.0, |f| f.frame_time_ns as f64 * 1e-9)
}

/// The ground truth of a take; None when the labels have no phase of their action.
pub fn truth_of(labels: &Labels, demo: &DemoState) -> Option<Truth> {
    let (segs, hand) = labels.demonstrating();
    let mut times_s = Vec::new();
    let mut phase_s = None;
    for s in segs {
        let action = s.label == labels.main_action;
        if action || matches!(s.label.as_str(), "Move" | "Place" | "Retreat") {
            times_s.push(frame_time_s(demo, s.start));
        }
        if action && phase_s.is_none() {
            phase_s = Some((frame_time_s(demo, s.start), frame_time_s(demo, s.end + 1)));
        }
    }
    Some(Truth {
        times_s,
        phase_s: phase_s?,
        hand,
    })
}

/// Matches detections to the truth (see the module doc).
pub fn score(detected_s: &[f64], truth: &Truth) -> Counts {
    let (a, b) = truth.phase_s;
    let counted: Vec<f64> = detected_s
        .iter()
        .copied()
        .filter(|t| !(*t > a + TOL_S && *t < b - TOL_S))
        .collect();
    let mut used = vec![false; truth.times_s.len()];
    let mut tp = 0;
    for t in &counted {
        let best = (0..truth.times_s.len())
            .filter(|&i| !used[i] && (truth.times_s[i] - t).abs() <= TOL_S + 1e-9)
            .min_by(|&i, &j| {
                (truth.times_s[i] - t)
                    .abs()
                    .total_cmp(&(truth.times_s[j] - t).abs())
            });
        if let Some(i) = best {
            used[i] = true;
            tp += 1;
        }
    }
    (tp, counted.len(), truth.times_s.len())
}

/// F1 of counts (1 when there is nothing to find and nothing was found).
pub fn f1((tp, det, truth): Counts) -> f64 {
    if det + truth == 0 {
        return 1.0;
    }
    2.0 * tp as f64 / (det + truth) as f64
}

/// The naive rule's keypoints (s): flips of "`hand`'s tip within 8 cm of the nearest object's
/// centroid".
pub fn naive_keypoints_s(demo: &DemoState, hand: lfd_core::scenario::recording::Hand) -> Vec<f64> {
    let tip = hand.joints().tip;
    let mut out = Vec::new();
    let mut prev: Option<bool> = None;
    for f in &demo.frames {
        let Some(t) = f.joints.iter().find(|j| j.joint == tip) else {
            continue;
        };
        let near = f.objects.iter().any(|o| {
            let d: f64 = (0..3)
                .map(|a| {
                    let d = o.centroid_m[a] - t.position_m[a];
                    d * d
                })
                .sum();
            d.sqrt() <= NAIVE_RADIUS_M
        });
        if prev.is_some_and(|p| p != near) {
            out.push(f.frame_time_ns as f64 * 1e-9);
        }
        prev = Some(near);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_action_interior_is_not_counted_and_each_truth_matches_once() {
        let truth = Truth {
            times_s: vec![1.0, 2.0, 5.0, 6.0],
            phase_s: (2.0, 5.0),
            hand: lfd_core::scenario::recording::Hand::Right,
        };
        // 3.5 is inside the phase (not counted); 1.1 and 0.9 compete for one truth.
        assert_eq!(score(&[0.9, 1.1, 2.2, 3.5, 6.3], &truth), (3, 4, 4));
        assert!((f1((3, 4, 4)) - 0.75).abs() < 1e-12);
        assert_eq!(f1((0, 0, 0)), 1.0);
    }
}
