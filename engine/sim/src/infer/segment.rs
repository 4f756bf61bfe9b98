//! Temporal segmentation at the keypoints and the segment features Θᵢ = (ψᵢ, Xᵢ, u(Ẋᵢ), u(Ẏᵢ),
//! φᵢ) (paper §III-A), then the classification of each segment with the decision tree, in order
//! (the previous class is a feature). It owns the segment features; it must not detect
//! keypoints or build the policy.
//!
//! - ψᵢ: the majority of ψ over the segment; the segment's object is the object ψ refers to
//!   (majority over its contact frames). A segment without contact (κ = 0) takes the object of
//!   the next segment with contact (paper), or, at the end, the previous segment's.
//! - Xᵢ: the effector point relative to the object's centroid, one sample per frame.
//! - u(Ẋᵢ): 1 when |X| grows over the segment (mean over its last quarter ≥ mean over its first
//!   quarter), else 0. u(Ẏᵢ): the same for the effector's height (absolute hand motion).
//! - φᵢ: the majority of the object's debounced φ over the segment.
//! - tool: a tool is held during most of the segment (a feature beside the paper's five: it
//!   tells a tool stroke on a vegetable from a bare-hand grasp of it).

use lfd_core::event::{PikDetected, SegmentClassified};
use lfd_core::scenario::Model;
use lfd_core::types::{ObjectId, Skill};

use super::pik::Tracks;
use super::tree::{Features, Tree};

/// A segment with what the policy needs beside the event.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    pub event: SegmentClassified,
    /// The held tool (majority), if any.
    pub tool: Option<ObjectId>,
    /// The object's nearest other object at the segment's end.
    pub partner_end: Option<ObjectId>,
    pub features: Features,
}

fn majority_bool(v: impl Iterator<Item = bool>, tie: bool) -> bool {
    let (mut yes, mut all) = (0usize, 0usize);
    for b in v {
        yes += b as usize;
        all += 1;
    }
    if 2 * yes == all {
        tie
    } else {
        2 * yes > all
    }
}

fn majority_id(v: impl Iterator<Item = Option<ObjectId>>) -> Option<ObjectId> {
    let mut counts: Vec<(ObjectId, usize)> = Vec::new();
    for id in v.flatten() {
        match counts.iter_mut().find(|(o, _)| *o == id) {
            Some(e) => e.1 += 1,
            None => counts.push((id, 1)),
        }
    }
    let best = counts.iter().map(|(_, c)| *c).max()?;
    counts
        .iter()
        .filter(|(_, c)| *c == best)
        .map(|(o, _)| *o)
        .min()
}

/// Mean of the first and of the last quarter of a series (at least one sample each).
fn quarter_trend(v: &[f64]) -> (f64, f64) {
    let q = (v.len() / 4).max(1);
    let first = v[..q].iter().sum::<f64>() / q as f64;
    let last = v[v.len() - q..].iter().sum::<f64>() / q as f64;
    (first, last)
}

/// Segments between keypoints, classified in order.
pub fn segments(model: &Model, tr: &Tracks, piks: &[PikDetected], tree: &Tree) -> Vec<Segment> {
    let mut bounds: Vec<usize> = piks
        .iter()
        .map(|p| p.frame as usize)
        .filter(|f| *f > 0 && *f < tr.n)
        .collect();
    bounds.dedup();
    let mut ranges: Vec<(usize, usize)> = Vec::with_capacity(bounds.len() + 1);
    let mut start = 0usize;
    for b in bounds.iter().copied().chain([tr.n]) {
        if b > start {
            ranges.push((start, b - 1));
            start = b;
        }
    }
    // ψ and the contact object of each range.
    let psi: Vec<bool> = ranges
        .iter()
        .map(|&(s, e)| majority_bool(tr.psi[s..=e].iter().copied(), tr.psi[(s + e) / 2]))
        .collect();
    let contact_obj: Vec<Option<ObjectId>> = ranges
        .iter()
        .zip(&psi)
        .map(|(&(s, e), &p)| {
            if p {
                majority_id((s..=e).filter(|&k| tr.psi[k]).map(|k| tr.psi_object[k]))
            } else {
                None
            }
        })
        .collect();
    let m = ranges.len();
    let mut objects: Vec<Option<ObjectId>> = vec![None; m];
    for i in 0..m {
        objects[i] = if psi[i] {
            contact_obj[i]
        } else {
            (i + 1..m)
                .find_map(|j| contact_obj[j])
                .or_else(|| (0..i).rev().find_map(|j| contact_obj[j]))
        };
        if objects[i].is_none() {
            let (s, e) = ranges[i];
            objects[i] = majority_id(tr.cell[s..=e].iter().copied());
        }
    }
    let mut out: Vec<Segment> = Vec::with_capacity(m);
    let mut prev: Option<Skill> = None;
    for (i, &(s, e)) in ranges.iter().enumerate() {
        let object = objects[i];
        let rel: Vec<[f64; 3]> = (s..=e)
            .map(|k| match object {
                Some(o) => (tr.effector[k] - tr.centroids[o as usize][k]).into(),
                None => tr.effector[k].into(),
            })
            .collect();
        let dist: Vec<f64> = rel
            .iter()
            .map(|r| (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt())
            .collect();
        let (d0, d1) = quarter_trend(&dist);
        let z: Vec<f64> = (s..=e).map(|k| tr.effector[k].z).collect();
        let (z0, z1) = quarter_trend(&z);
        let phi = object.is_some_and(|o| {
            majority_bool(
                tr.phi[o as usize][s..=e].iter().copied(),
                tr.phi[o as usize][(s + e) / 2],
            )
        });
        let tool = majority_id(tr.held[s..=e].iter().copied())
            .filter(|_| majority_bool(tr.held[s..=e].iter().map(Option::is_some), false));
        let kind = object.map(|o| model.object(o).class.kind);
        let features = Features {
            psi: psi[i],
            phi,
            u_x: d1 - d0 >= 0.0,
            prev,
            kind,
            tool: tool.is_some(),
        };
        let skill = tree.predict(&features.encode());
        let end_state = object
            .and_then(|o| {
                (s..=e)
                    .rev()
                    .map(|k| &tr.states[o as usize][k])
                    .find(|st| !st.is_empty())
                    .cloned()
            })
            .unwrap_or_default();
        let partner_end = object.and_then(|o| tr.partner[o as usize][e]);
        out.push(Segment {
            event: SegmentClassified {
                index: i as u32 + 1,
                frame_start: s as u32,
                frame_end: e as u32,
                object,
                psi: features.psi,
                phi,
                u_x: features.u_x,
                u_y: z1 - z0 >= 0.0,
                skill,
                relative_trajectory_m: rel,
                end_state,
            },
            tool,
            partner_end,
            features,
        });
        prev = Some(skill);
    }
    out
}
