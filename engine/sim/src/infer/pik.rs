//! Physical interaction keypoints (paper §III-A) from the perceived demonstration: the tracks
//! of the right hand and the objects (untracked samples filled, zero-phase smoothing), the held
//! tool, the effector, the Voronoi cell of the hand, the contact features ψ and φ per frame with
//! their debounce, and the keypoints where they flip. It owns the detector; it must not segment
//! or classify.
//!
//! Definitions:
//! - The *effector* is the hand — a capsule from `WristRight` to `HandTipRight` of radius
//!   [`HAND_RADIUS_M`] — or, while the hand holds a tool, the tool: the hand then interacts
//!   through it (the fingers of a hand peeling are near the vegetable, and where a marker or a
//!   Kinect joint sits on them must not decide the contact). A tool (kind `tool`) is held while
//!   its centroid is within half its length plus [`GRIP_ON_M`] of the wrist–hand-tip segment
//!   (released beyond half its length plus [`GRIP_OFF_M`]); a held tool is a capsule through its
//!   centroid along the wrist→hand-tip direction, and its working end is the *effector point*
//!   (otherwise `HandRight`). A held tool is part of the hand: no Voronoi seed, no φ.
//! - Voronoi cell: the free object whose centroid is nearest the effector point. ψ is the
//!   contact of the effector with the object of its cell; while in contact the cell's object
//!   is kept (a stroke along a long object may cross into a neighbour's cell without breaking
//!   contact).
//! - φ(o), for each free object o: contact between o and its nearest other free object (by
//!   gap). Its flips are keypoints when o is in the ROI: within [`ROI_RADIUS_M`] of the effector.
//!
//! Debounce (against Kinect jitter, marker noise and dropouts), the same for every contact
//! signal: the gap signal (signed, from the smoothed tracks) is median-filtered; contact is
//! entered below `on` and left above `off` (hysteresis); runs shorter than [`DWELL_S`] are
//! removed; each surviving flip is dated where the gap meets the contact run's own plateau plus
//! three robust σ (see `signal::date_contact_runs`). Thresholds are metres that grow with the
//! object's size (the shape model's error) and with the noise measured in the recording itself
//! (so Kinect jitter and motion-capture noise each get their own): `on = BASE + SIZE·scale +
//! K·σ`, `off = on + HYST + K·σ`. Flips less than [`MERGE_S`] after an earlier one are the same
//! keypoint (one contact seen from both objects, or a make and a break in one motion).

use lfd_core::event::PikDetected;
use lfd_core::scenario::csv::{HAND_RIGHT, HAND_TIP_RIGHT, WRIST_RIGHT};
use lfd_core::scenario::objects::ObjectKind;
use lfd_core::scenario::Model;
use lfd_core::state::DemoState;
use lfd_core::types::{ContactFeature, ObjectId};

use super::geometry::{self, Shape, V3};
use super::signal;
use super::InferError;

/// Radius of the hand capsule (m; half a hand's thickness, estimate).
pub const HAND_RADIUS_M: f64 = 0.02;
/// Grip hysteresis beyond half the tool's length (m; estimates: a tool in the fist lies along
/// the hand, a tool 8 cm beyond that is on the table).
pub const GRIP_ON_M: f64 = 0.03;
pub const GRIP_OFF_M: f64 = 0.08;
/// The hand's region of interest (m; estimate: about 1.5 hand lengths).
pub const ROI_RADIUS_M: f64 = 0.15;
/// Contact thresholds: a floor, a fraction of the object's scale, the multiple of the measured
/// noise, and the hysteresis width (estimates, not tuned to a demonstrator: see module doc).
pub const BASE_M: f64 = 0.005;
pub const SIZE_FRACTION: f64 = 0.1;
pub const NOISE_K: f64 = 3.0;
pub const HYST_M: f64 = 0.01;
/// Smoothing windows (s): a median against outliers, then a mean against jitter.
pub const MEDIAN_S: f64 = 0.1;
pub const MEAN_S: f64 = 0.2;
/// Minimum dwell of a contact state (s): a human contact lasts longer.
pub const DWELL_S: f64 = 0.2;
/// Flips closer than this are one keypoint (s).
pub const MERGE_S: f64 = 0.2;
/// The gap of an object that cannot be touched at a frame (a held tool), m.
const FAR_M: f64 = 10.0;

/// Frames of a duration at a rate (at least 1).
pub fn frames_of(seconds: f64, rate_hz: f64) -> usize {
    ((seconds * rate_hz).round() as usize).max(1)
}

/// The tracks and per-frame features of a demonstration.
#[derive(Debug, Clone, PartialEq)]
pub struct Tracks {
    pub n: usize,
    pub rate_hz: f64,
    pub t_ns: Vec<u64>,
    pub wrist: Vec<V3>,
    pub hand: Vec<V3>,
    pub tip: Vec<V3>,
    /// Per object, per frame (smoothed).
    pub centroids: Vec<Vec<V3>>,
    /// Per object, per frame: the detection's state label ("" when none).
    pub states: Vec<Vec<String>>,
    /// The held tool per frame.
    pub held: Vec<Option<ObjectId>>,
    /// The effector point per frame.
    pub effector: Vec<V3>,
    /// The Voronoi cell's object per frame (None when every object is held).
    pub cell: Vec<Option<ObjectId>>,
    /// Per object: gap from the effector (median-filtered), per frame.
    pub gap: Vec<Vec<f64>>,
    /// Per object: debounced contact with the effector.
    pub contact: Vec<Vec<bool>>,
    /// ψ and its object per frame.
    pub psi: Vec<bool>,
    pub psi_object: Vec<Option<ObjectId>>,
    /// Per object: debounced φ and its partner per frame.
    pub phi: Vec<Vec<bool>>,
    pub partner: Vec<Vec<Option<ObjectId>>>,
    /// Measured noise σ (m, raw, per axis) of the effector point and of each centroid.
    pub effector_noise_m: f64,
    pub object_noise_m: Vec<f64>,
    /// ψ thresholds per object (on, off), m.
    pub psi_thresholds_m: Vec<(f64, f64)>,
}

/// A candidate keypoint before merging.
#[derive(Debug, Clone, PartialEq)]
struct Flip {
    frame: usize,
    feature: ContactFeature,
    objects: Vec<ObjectId>,
    value: bool,
}

fn unit_or(v: V3, fallback: V3) -> V3 {
    let n = v.norm();
    if n > 1e-9 {
        v / n
    } else {
        fallback
    }
}

/// Builds the tracks and features of `demo`.
pub fn analyse(model: &Model, demo: &DemoState) -> Result<Tracks, InferError> {
    let n = demo.frames.len();
    if n < 2 {
        return Err(InferError::TooFewFrames { frames: n });
    }
    let rate_hz = if demo.rate_hz.is_finite() && demo.rate_hz > 0.0 {
        demo.rate_hz
    } else {
        lfd_core::types::CAMERA_HZ as f64
    };
    let t_ns: Vec<u64> = demo.frames.iter().map(|f| f.frame_time_ns).collect();
    let t_s: Vec<f64> = t_ns.iter().map(|t| *t as f64 * 1e-9).collect();
    let joint = |j: u8| -> Vec<Option<V3>> {
        demo.frames
            .iter()
            .map(|f| {
                f.joints
                    .iter()
                    .find(|sj| sj.joint == j)
                    .map(|sj| V3::from(sj.position_m))
            })
            .collect()
    };
    let (raw_w, raw_h, raw_t) = (joint(WRIST_RIGHT), joint(HAND_RIGHT), joint(HAND_TIP_RIGHT));
    let need = |xs: &[Option<V3>], name: &'static str| {
        signal::fill(&t_s, xs).ok_or(InferError::JointNeverTracked { joint: name })
    };
    let (fw, fh, ft) = (
        need(&raw_w, "WristRight")?,
        need(&raw_h, "HandRight")?,
        need(&raw_t, "HandTipRight")?,
    );
    let med = frames_of(0.5 * MEDIAN_S, rate_hz);
    let mean = frames_of(0.5 * MEAN_S, rate_hz);
    let smooth = |xs: &[V3]| signal::mean_filter_v(&signal::median_filter_v(xs, med), mean);
    let (wrist, hand, tip) = (smooth(&fw), smooth(&fh), smooth(&ft));
    let no = model.objects.len();
    let mut raw_c: Vec<Vec<Option<V3>>> = vec![vec![None; n]; no];
    let mut states: Vec<Vec<String>> = vec![vec![String::new(); n]; no];
    for (k, f) in demo.frames.iter().enumerate() {
        for d in &f.objects {
            let Some(o) = raw_c.get_mut(d.object as usize) else {
                return Err(InferError::UnknownObject {
                    frame: k as u32,
                    object: d.object,
                    objects: no,
                });
            };
            o[k] = Some(V3::from(d.centroid_m));
            states[d.object as usize][k] = d.state.clone();
        }
    }
    let centroids: Vec<Vec<V3>> = (0..no)
        .map(|o| match signal::fill(&t_s, &raw_c[o]) {
            Some(v) => smooth(&v),
            None => vec![V3::from(model.objects[o].position_m); n],
        })
        .collect();
    let object_noise_m: Vec<f64> = raw_c
        .iter()
        .map(|c| signal::noise_sigma(c).unwrap_or(0.0))
        .collect();
    let classes: Vec<_> = model.objects.iter().map(|o| &o.class).collect();
    let dwell = frames_of(DWELL_S, rate_hz);

    // The held tool.
    let mut held_of_tool: Vec<Vec<bool>> = vec![vec![false; n]; no];
    for o in 0..no {
        if classes[o].kind != ObjectKind::Tool {
            continue;
        }
        let half = 0.5 * geometry::extent_m(classes[o]);
        let d: Vec<f64> = (0..n)
            .map(|k| {
                (centroids[o][k]
                    - geometry::closest_on_segment(&wrist[k], &tip[k], &centroids[o][k]).0)
                    .norm()
                    - half
            })
            .collect();
        let mut b = signal::hysteresis(&d, GRIP_ON_M, GRIP_OFF_M);
        signal::remove_short_runs(&mut b, dwell);
        held_of_tool[o] = b;
    }
    let held: Vec<Option<ObjectId>> = (0..n)
        .map(|k| {
            (0..no)
                .filter(|&o| held_of_tool[o][k])
                .min_by(|&a, &b| {
                    let da = (centroids[a][k] - hand[k]).norm();
                    let db = (centroids[b][k] - hand[k]).norm();
                    da.total_cmp(&db).then(a.cmp(&b))
                })
                .map(|o| o as ObjectId)
        })
        .collect();
    let dir_at = |w: &V3, t: &V3, h: &V3| unit_or(t - w, unit_or(h - w, V3::x()));
    let effector_point = |k: usize, w: &V3, h: &V3, t: &V3, c: &dyn Fn(usize) -> V3| -> V3 {
        match held[k] {
            Some(id) => {
                geometry::held_tool_tip(classes[id as usize], c(id as usize), dir_at(w, t, h))
            }
            None => *h,
        }
    };
    let effector: Vec<V3> = (0..n)
        .map(|k| effector_point(k, &wrist[k], &hand[k], &tip[k], &|o| centroids[o][k]))
        .collect();
    // Noise of the effector point, from the raw (unfilled) samples.
    let raw_eff: Vec<Option<V3>> = (0..n)
        .map(|k| match (raw_w[k], raw_h[k], raw_t[k]) {
            (Some(w), Some(h), Some(t)) => match held[k] {
                Some(id) => raw_c[id as usize][k]
                    .map(|c| geometry::held_tool_tip(classes[id as usize], c, dir_at(&w, &t, &h))),
                None => Some(h),
            },
            _ => None,
        })
        .collect();
    let effector_noise_m = signal::noise_sigma(&raw_eff).unwrap_or(0.0);
    let sigma_eff = effector_noise_m / ((2 * mean + 1) as f64).sqrt();

    let effector_shapes = |k: usize| -> Vec<Shape> {
        match held[k] {
            Some(id) => vec![geometry::held_tool_shape(
                classes[id as usize],
                centroids[id as usize][k],
                dir_at(&wrist[k], &tip[k], &hand[k]),
            )],
            None => vec![Shape::Capsule {
                a: wrist[k],
                b: tip[k],
                radius: HAND_RADIUS_M,
            }],
        }
    };
    let shapes: Vec<Vec<Shape>> = (0..no)
        .map(|o| {
            (0..n)
                .map(|k| {
                    geometry::object_shape(classes[o], centroids[o][k], model.objects[o].yaw_rad)
                })
                .collect()
        })
        .collect();
    let free = |o: usize, k: usize| held[k] != Some(o as ObjectId);

    // ψ per object.
    let mut gap: Vec<Vec<f64>> = Vec::with_capacity(no);
    let mut contact: Vec<Vec<bool>> = Vec::with_capacity(no);
    let mut psi_thresholds_m = Vec::with_capacity(no);
    for o in 0..no {
        let raw: Vec<f64> = (0..n)
            .map(|k| {
                if free(o, k) {
                    effector_shapes(k)
                        .iter()
                        .map(|e| geometry::gap(e, &shapes[o][k]))
                        .fold(f64::INFINITY, f64::min)
                } else {
                    FAR_M
                }
            })
            .collect();
        let g = signal::median_filter(&raw, med);
        let on =
            BASE_M + SIZE_FRACTION * geometry::contact_scale_m(classes[o]) + NOISE_K * sigma_eff;
        let off = on + HYST_M + NOISE_K * sigma_eff;
        contact.push(signal::debounce(&g, on, off, dwell));
        gap.push(g);
        psi_thresholds_m.push((on, off));
    }
    // The Voronoi cell of the effector point among the free objects.
    let cell: Vec<Option<ObjectId>> = (0..n)
        .map(|k| {
            (0..no)
                .filter(|&o| free(o, k))
                .min_by(|&a, &b| {
                    (centroids[a][k] - effector[k])
                        .norm()
                        .total_cmp(&(centroids[b][k] - effector[k]).norm())
                        .then(a.cmp(&b))
                })
                .map(|o| o as ObjectId)
        })
        .collect();
    // ψ: contact with the cell's object, the object kept while in contact.
    let mut psi = vec![false; n];
    let mut psi_object: Vec<Option<ObjectId>> = vec![None; n];
    for k in 0..n {
        let keep = if k > 0 {
            psi_object[k - 1].filter(|&o| contact[o as usize][k])
        } else {
            None
        };
        let r = keep.or(cell[k]);
        psi_object[k] = r;
        psi[k] = r.is_some_and(|o| contact[o as usize][k]);
    }
    signal::remove_short_runs(&mut psi, dwell);

    // φ per object.
    let mut phi: Vec<Vec<bool>> = Vec::with_capacity(no);
    let mut partner: Vec<Vec<Option<ObjectId>>> = Vec::with_capacity(no);
    for o in 0..no {
        let mut raw = vec![FAR_M; n];
        let mut part = vec![None; n];
        for k in 0..n {
            if !free(o, k) {
                continue;
            }
            for p in 0..no {
                if p == o || !free(p, k) {
                    continue;
                }
                let g = geometry::gap(&shapes[o][k], &shapes[p][k]);
                if g < raw[k] {
                    raw[k] = g;
                    part[k] = Some(p as ObjectId);
                }
            }
        }
        let g = signal::median_filter(&raw, med);
        let partner_scale = part
            .iter()
            .flatten()
            .map(|p| geometry::contact_scale_m(classes[*p as usize]))
            .fold(0.0, f64::max);
        let noise = part
            .iter()
            .flatten()
            .map(|p| object_noise_m[*p as usize])
            .fold(0.0, f64::max);
        let sigma = (object_noise_m[o] * object_noise_m[o] + noise * noise).sqrt()
            / ((2 * mean + 1) as f64).sqrt();
        let on = BASE_M
            + SIZE_FRACTION * 0.5 * (geometry::contact_scale_m(classes[o]) + partner_scale)
            + NOISE_K * sigma;
        let off = on + HYST_M + NOISE_K * sigma;
        phi.push(signal::debounce(&g, on, off, dwell));
        partner.push(part);
    }

    Ok(Tracks {
        n,
        rate_hz,
        t_ns,
        wrist,
        hand,
        tip,
        centroids,
        states,
        held,
        effector,
        cell,
        gap,
        contact,
        psi,
        psi_object,
        phi,
        partner,
        effector_noise_m,
        object_noise_m,
        psi_thresholds_m,
    })
}

/// The keypoints of the tracks, 1-based, in frame order.
pub fn keypoints(tr: &Tracks) -> Vec<PikDetected> {
    let n = tr.n;
    let mut flips: Vec<Flip> = Vec::new();
    for k in 1..n {
        if tr.psi[k] != tr.psi[k - 1] {
            let object = if tr.psi[k] {
                tr.psi_object[k]
            } else {
                tr.psi_object[k - 1]
            };
            flips.push(Flip {
                frame: k,
                feature: ContactFeature::Psi,
                objects: object.into_iter().collect(),
                value: tr.psi[k],
            });
        } else if tr.psi[k] && tr.psi_object[k] != tr.psi_object[k - 1] {
            flips.push(Flip {
                frame: k,
                feature: ContactFeature::Psi,
                objects: tr.psi_object[k].into_iter().collect(),
                value: true,
            });
        }
    }
    let dwell = frames_of(DWELL_S, tr.rate_hz);
    for (o, phi) in tr.phi.iter().enumerate() {
        for k in 1..n {
            if phi[k] == phi[k - 1] {
                continue;
            }
            let lo = k.saturating_sub(dwell);
            let hi = (k + dwell).min(n - 1);
            let in_roi = (lo..=hi).any(|j| tr.gap[o][j] <= ROI_RADIUS_M);
            if !in_roi {
                continue;
            }
            let p = if phi[k] {
                tr.partner[o][k]
            } else {
                tr.partner[o][k - 1]
            };
            let mut objects = vec![o as ObjectId];
            objects.extend(p);
            flips.push(Flip {
                frame: k,
                feature: ContactFeature::Phi,
                objects,
                value: phi[k],
            });
        }
    }
    flips.sort_by(|a, b| {
        a.frame
            .cmp(&b.frame)
            .then(a.feature.cmp(&b.feature))
            .then(a.objects.cmp(&b.objects))
    });
    let merge = frames_of(MERGE_S, tr.rate_hz);
    let mut out: Vec<PikDetected> = Vec::new();
    for f in flips {
        if out
            .last()
            .is_some_and(|p| (f.frame as u32) < p.frame + merge as u32)
        {
            continue;
        }
        out.push(PikDetected {
            index: out.len() as u32 + 1,
            frame: f.frame as u32,
            frame_time_ns: tr.t_ns[f.frame],
            feature: f.feature,
            objects: f.objects,
            new_value: f.value,
            hand_m: tr.hand[f.frame].into(),
            object_positions_m: (0..tr.centroids.len())
                .map(|o| (o as ObjectId, tr.centroids[o][f.frame].into()))
                .collect(),
        });
    }
    out
}
