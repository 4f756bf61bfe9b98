//! Physical interaction keypoints (paper §III-A) from the perceived demonstration: the tracks
//! of the right hand and the objects (untracked samples filled, zero-phase smoothing), the held
//! tool, the effector, the Voronoi cell of the hand, the contact features ψ and φ per frame with
//! their debounce, and the keypoints where they flip. It owns the detector; it must not segment
//! or classify.
//!
//! Definitions (the paper's ψ and φ; a held tool stays an object):
//! - The demonstrating hand is `[demo] hand` (right by default): a capsule from its wrist to
//!   its hand tip of radius [`HAND_RADIUS_M`]. The other hand is tracked when the recording has
//!   it; what it holds is reported (`Tracks::other_held`) and never counts as this hand's.
//! - What the hand holds comes from `grip`: an object held from its motion onset with the hand
//!   to the hand leaving it at rest. The *effector point* is a held tool's working end (its
//!   tracked centroid plus half its length along the direction from the hand to the centroid),
//!   otherwise the hand (`HandRight`/`HandLeft`).
//! - Voronoi cell: the object (held ones included) whose centroid is nearest the hand. ψ is on
//!   while the hand holds the object of its cell or touches it with the bare hand (judged
//!   against the object's surface: the class's shape at its centroid); the object is kept while
//!   ψ is on. A grasp is ψ on, a release ψ off. A hand holding a tool touches the world only
//!   through the tool.
//! - φ(o), for every object o (a held tool along the direction it points): contact between o
//!   and its nearest other object, by the gap between their surfaces. An object the other hand
//!   holds is an object like any other (the held target of a tool); a tool or a piece of
//!   produce in either hand points along the grip (from that hand through its centroid). Its flips are keypoints
//!   when o is in the ROI: within [`ROI_RADIUS_M`] of the hand.
//!
//! Motion capture (`centroids = "markers"`): the mean of an object's markers lies off its
//! shape's centre; its height above the centre is measured where the object rests at the
//! first frame it is tracked (the scene's position of it, on its support) and taken off the
//! whole track, so a bottle's markers near its top do not raise its modelled top.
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
use lfd_core::scenario::csv::KINECT_JOINTS;
use lfd_core::scenario::objects::ObjectKind;
use lfd_core::scenario::recording::{Centroids, HandJoints};
use lfd_core::scenario::Model;
use lfd_core::state::DemoState;
use lfd_core::types::{ContactFeature, ObjectId};

use super::geometry::{self, Shape, V3};
use super::InferError;
use super::{grip, signal};

pub use super::thresholds::*;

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
    /// The object the demonstrating hand holds per frame (grip.rs).
    pub held: Vec<Option<ObjectId>>,
    /// The object the other hand holds per frame (None throughout when it is not tracked).
    pub other_held: Vec<Option<ObjectId>>,
    /// Per frame: a tool grasped in the demonstration is carried, not working.
    pub tool_carried: Vec<bool>,
    /// The effector point per frame.
    pub effector: Vec<V3>,
    /// The Voronoi cell's object per frame (None when every object is held).
    pub cell: Vec<Option<ObjectId>>,
    /// Per object: gap from the bare hand (median-filtered), per frame.
    pub gap: Vec<Vec<f64>>,
    /// Per object: debounced contact with the effector.
    pub contact: Vec<Vec<bool>>,
    /// ψ and its object per frame.
    pub psi: Vec<bool>,
    pub psi_object: Vec<Option<ObjectId>>,
    /// Per object: debounced φ and its partner per frame.
    pub phi: Vec<Vec<bool>>,
    pub partner: Vec<Vec<Option<ObjectId>>>,
    /// Per pair of objects (o, p): their debounced contact per frame (false for o = p).
    pub pair: Vec<Vec<Vec<bool>>>,
    /// Measured noise σ (m, raw, per axis) of the effector point and of each centroid.
    pub effector_noise_m: f64,
    pub object_noise_m: Vec<f64>,
    /// ψ thresholds per object (on, off), m.
    pub psi_thresholds_m: Vec<(f64, f64)>,
    /// The thresholds the tracks were built with.
    pub thresholds: Thresholds,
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

/// One hand's raw and smoothed tracks.
struct HandTrack {
    raw_w: Vec<Option<V3>>,
    raw_h: Vec<Option<V3>>,
    raw_t: Vec<Option<V3>>,
    wrist: Vec<V3>,
    hand: Vec<V3>,
    tip: Vec<V3>,
}

/// The tracks of one hand, None when one of its three joints is never tracked.
fn hand_track(
    demo: &DemoState,
    t_s: &[f64],
    joints: HandJoints,
    smooth: &dyn Fn(&[V3]) -> Vec<V3>,
) -> Result<HandTrack, &'static str> {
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
    let name = |j: u8| KINECT_JOINTS[j as usize];
    let (raw_w, raw_h, raw_t) = (joint(joints.wrist), joint(joints.hand), joint(joints.tip));
    let fw = signal::fill(t_s, &raw_w).ok_or(name(joints.wrist))?;
    let fh = signal::fill(t_s, &raw_h).ok_or(name(joints.hand))?;
    let ft = signal::fill(t_s, &raw_t).ok_or(name(joints.tip))?;
    Ok(HandTrack {
        raw_w,
        raw_h,
        raw_t,
        wrist: smooth(&fw),
        hand: smooth(&fh),
        tip: smooth(&ft),
    })
}

/// The direction a held tool points: from the hand to its tracked centroid when that is at least
/// [`TOOL_DIR_MIN_M`] away, otherwise along the hand (wrist → tip).
fn tool_dir(w: &V3, h: &V3, t: &V3, c: &V3, min_m: f64) -> V3 {
    let along = unit_or(t - w, unit_or(h - w, V3::x()));
    let d = c - h;
    if d.norm() >= min_m {
        d / d.norm()
    } else {
        along
    }
}

/// Per object, its bare-hand contact without the runs that go on from a release of it.
fn released_contact_removed(held: &[Option<ObjectId>], contact: &[Vec<bool>]) -> Vec<Vec<bool>> {
    let mut out = contact.to_vec();
    for (o, c) in out.iter_mut().enumerate() {
        let id = Some(o as ObjectId);
        for k in 1..held.len() {
            if held[k - 1] == id && held[k] != id {
                c[k..]
                    .iter_mut()
                    .take_while(|b| **b)
                    .for_each(|b| *b = false);
            }
        }
    }
    out
}

/// Whether a held object points along the grip (a tool or a piece of produce, which lie along
/// their length; a container stays upright in the hand).
fn points_along(c: &lfd_core::scenario::ObjectClass) -> bool {
    matches!(c.kind, ObjectKind::Tool | ObjectKind::Produce)
}

/// Builds the tracks and features of `demo` with the thresholds of `thresholds.rs`.
pub fn analyse(model: &Model, demo: &DemoState) -> Result<Tracks, InferError> {
    analyse_with(model, demo, &Thresholds::DEFAULT)
}

/// [`analyse`] with other thresholds (a study that varies one).
pub fn analyse_with(
    model: &Model,
    demo: &DemoState,
    th: &Thresholds,
) -> Result<Tracks, InferError> {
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
    let med = frames_of(0.5 * th.median_s, rate_hz);
    let mean = frames_of(0.5 * th.mean_s, rate_hz);
    let smooth = |xs: &[V3]| signal::mean_filter_v(&signal::median_filter_v(xs, med), mean);
    let hand_side = model.spec.demo.hand();
    let hj = hand_side.joints();
    let me = hand_track(demo, &t_s, hj, &smooth)
        .map_err(|joint| InferError::JointNeverTracked { joint })?;
    let other = hand_track(demo, &t_s, hand_side.other().joints(), &smooth).ok();
    let (wrist, hand, tip) = (me.wrist.clone(), me.hand.clone(), me.tip.clone());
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
    let object_noise_m: Vec<f64> = raw_c
        .iter()
        .map(|c| signal::noise_sigma(c).unwrap_or(0.0))
        .collect();
    let classes: Vec<_> = model.objects.iter().map(|o| &o.class).collect();
    let dwell = frames_of(th.dwell_s, rate_hz);
    let markers = model
        .spec
        .demo
        .recording_format()
        .is_some_and(|f| f.centroids == Centroids::Markers);
    let centroids: Vec<Vec<V3>> = (0..no)
        .map(|o| match signal::fill(&t_s, &raw_c[o]) {
            Some(v) => {
                let mut v = smooth(&v);
                if let Some(dz) = markers
                    .then(|| marker_height_m(model, o, &v, &raw_c[o]))
                    .flatten()
                {
                    v.iter_mut().for_each(|p| p.z -= dz);
                }
                v
            }
            None => vec![V3::from(model.objects[o].position_m); n],
        })
        .collect();
    let marker_err = |c: &lfd_core::scenario::ObjectClass| {
        if markers {
            th.marker_centroid_fraction * geometry::extent_m(c)
        } else {
            0.0
        }
    };

    // What each hand holds (grip.rs).
    let mine = grip::HandTracks {
        wrist: &wrist,
        tip: &tip,
    };
    let theirs = other.as_ref().map(|h| grip::HandTracks {
        wrist: &h.wrist,
        tip: &h.tip,
    });
    let held = grip::held_objects(
        &classes,
        &centroids,
        &object_noise_m,
        &t_s,
        rate_hz,
        &mine,
        th,
    );
    let other_held = match &theirs {
        Some(h) => grip::held_objects(&classes, &centroids, &object_noise_m, &t_s, rate_hz, h, th),
        None => vec![None; n],
    };
    let held_tool = |k: usize| held[k].filter(|&o| classes[o as usize].kind == ObjectKind::Tool);
    let effector: Vec<V3> = (0..n)
        .map(|k| match held_tool(k) {
            Some(id) => {
                let c = centroids[id as usize][k];
                let d = tool_dir(&wrist[k], &hand[k], &tip[k], &c, th.tool_dir_min_m);
                geometry::held_tool_tip(classes[id as usize], c, d)
            }
            None => hand[k],
        })
        .collect();
    // Noise of the effector point, from the raw (unfilled) samples.
    let raw_eff: Vec<Option<V3>> = (0..n)
        .map(|k| match (me.raw_w[k], me.raw_h[k], me.raw_t[k]) {
            (Some(w), Some(h), Some(t)) => match held_tool(k) {
                Some(id) => raw_c[id as usize][k].map(|c| {
                    geometry::held_tool_tip(
                        classes[id as usize],
                        c,
                        tool_dir(&w, &h, &t, &c, th.tool_dir_min_m),
                    )
                }),
                None => Some(h),
            },
            _ => None,
        })
        .collect();
    let effector_noise_m = signal::noise_sigma(&raw_eff).unwrap_or(0.0);
    let hand_noise_m = signal::noise_sigma(&me.raw_h).unwrap_or(0.0);
    let sigma_hand = hand_noise_m / ((2 * mean + 1) as f64).sqrt();

    // The shape of every object per frame: a held tool along the direction it points.
    let shapes: Vec<Vec<Shape>> = (0..no)
        .map(|o| {
            (0..n)
                .map(|k| {
                    let c = centroids[o][k];
                    let by_other = other.as_ref().filter(|_| {
                        other_held[k] == Some(o as ObjectId) && points_along(classes[o])
                    });
                    match (held_tool(k), by_other) {
                        (Some(id), _) if id as usize == o => geometry::held_tool_shape(
                            classes[o],
                            c,
                            tool_dir(&wrist[k], &hand[k], &tip[k], &c, th.tool_dir_min_m),
                        ),
                        // The other hand's grip turns what it holds: a cucumber lifted by one
                        // end points from that hand through its centroid.
                        (_, Some(h)) => geometry::held_tool_shape(
                            classes[o],
                            c,
                            tool_dir(&h.wrist[k], &h.hand[k], &h.tip[k], &c, th.tool_dir_min_m),
                        ),
                        _ => geometry::object_shape(classes[o], c, model.objects[o].yaw_rad),
                    }
                })
                .collect()
        })
        .collect();
    let hand_shape = |k: usize| Shape::Capsule {
        a: wrist[k],
        b: tip[k],
        radius: th.hand_radius_m,
    };

    // The bare hand's contact with each object it does not hold, judged against the object's
    // surface; a hand holding a tool touches the world through it (φ of the tool).
    let mut gap: Vec<Vec<f64>> = Vec::with_capacity(no);
    let mut contact: Vec<Vec<bool>> = Vec::with_capacity(no);
    let mut psi_thresholds_m = Vec::with_capacity(no);
    for o in 0..no {
        let raw: Vec<f64> = (0..n)
            .map(|k| geometry::gap(&hand_shape(k), &shapes[o][k]))
            .collect();
        let g = signal::median_filter(&raw, med);
        let touchable: Vec<f64> = (0..n)
            .map(|k| {
                if held_tool(k).is_some() || held[k] == Some(o as ObjectId) {
                    FAR_M
                } else {
                    g[k]
                }
            })
            .collect();
        let on = th.base_m
            + th.size_fraction * geometry::contact_scale_m(classes[o])
            + th.noise_k * sigma_hand;
        let off = on + th.hyst_m + th.noise_k * sigma_hand;
        contact.push(signal::debounce(&touchable, on, off, dwell));
        gap.push(g);
        psi_thresholds_m.push((on, off));
    }
    // The Voronoi cell of the hand among every object (a held one included).
    let cell: Vec<Option<ObjectId>> = (0..n)
        .map(|k| {
            (0..no)
                .min_by(|&a, &b| {
                    (centroids[a][k] - hand[k])
                        .norm()
                        .total_cmp(&(centroids[b][k] - hand[k]).norm())
                        .then(a.cmp(&b))
                })
                .map(|o| o as ObjectId)
        })
        .collect();
    // ψ: the hand holds or touches the object of its cell; the object is kept while ψ holds.
    // Letting go ends the touch: the bare-hand contact that goes on from a release is the
    // opening hand, not a new touch.
    let bare = released_contact_removed(&held, &contact);
    let touches = |o: ObjectId, k: usize| held[k] == Some(o) || bare[o as usize][k];
    let mut psi = vec![false; n];
    let mut psi_object: Vec<Option<ObjectId>> = vec![None; n];
    for k in 0..n {
        let keep = if k > 0 {
            psi_object[k - 1].filter(|&o| psi[k - 1] && touches(o, k))
        } else {
            None
        };
        let r = keep.or(held[k]).or(cell[k]);
        psi_object[k] = r;
        psi[k] = r.is_some_and(|o| touches(o, k));
    }
    signal::remove_short_runs(&mut psi, dwell);

    let (phi, partner, pair) = phi_of(
        &shapes,
        &classes,
        &object_noise_m,
        &marker_err,
        n,
        (med, mean, dwell),
        th,
    );
    let tool_carried = carried_tools(&held, &classes, &phi, n);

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
        other_held,
        tool_carried,
        effector,
        cell,
        gap,
        contact,
        psi,
        psi_object,
        phi,
        partner,
        pair,
        effector_noise_m,
        object_noise_m,
        psi_thresholds_m,
        thresholds: *th,
    })
}

/// How far an object's marker centroid lies above its shape's centre, from the first frame it
/// is tracked at, where the scene has it resting (its position in the scenario: on its support,
/// see `import`): None when the scene puts it elsewhere than the take (farther than half its
/// size across) or the offset is larger than the object itself.
fn marker_height_m(model: &Model, o: usize, smoothed: &[V3], raw: &[Option<V3>]) -> Option<f64> {
    let k0 = raw.iter().position(Option::is_some)?;
    let at = smoothed[k0];
    let scene = V3::from(model.objects[o].position_m);
    let extent = geometry::extent_m(&model.objects[o].class);
    let (dx, dy) = (at.x - scene.x, at.y - scene.y);
    let across = (dx * dx + dy * dy).sqrt();
    let dz = at.z - scene.z;
    (across <= 0.5 * extent && dz.abs() <= extent).then_some(dz)
}

/// φ, the partner per object and frame, and the contact of every pair.
type PhiTracks = (
    Vec<Vec<bool>>,
    Vec<Vec<Option<ObjectId>>>,
    Vec<Vec<Vec<bool>>>,
);

/// Contact of every pair of objects (o, p) per frame, by the gap between their shapes,
/// debounced with the pair's thresholds (see the module doc); φ(o) is o touching any other
/// object, its partner the nearest it touches (else the nearest). The hand is no object here.
#[allow(clippy::too_many_arguments)]
fn phi_of(
    shapes: &[Vec<Shape>],
    classes: &[&lfd_core::scenario::ObjectClass],
    object_noise_m: &[f64],
    marker_err: &dyn Fn(&lfd_core::scenario::ObjectClass) -> f64,
    n: usize,
    (med, mean, dwell): (usize, usize, usize),
    th: &Thresholds,
) -> PhiTracks {
    let no = shapes.len();
    let mut raw = vec![vec![vec![FAR_M; n]; no]; no];
    let mut pair = vec![vec![vec![false; n]; no]; no];
    for o in 0..no {
        for p in o + 1..no {
            let g: Vec<f64> = (0..n)
                .map(|k| geometry::gap(&shapes[o][k], &shapes[p][k]))
                .collect();
            let (co, cp) = (classes[o], classes[p]);
            let sigma = (object_noise_m[o] * object_noise_m[o]
                + object_noise_m[p] * object_noise_m[p])
                .sqrt()
                / ((2 * mean + 1) as f64).sqrt();
            let on = th.base_m
                + th.size_fraction
                    * 0.5
                    * (geometry::contact_scale_m(co) + geometry::contact_scale_m(cp))
                + marker_err(co)
                + marker_err(cp)
                + th.noise_k * sigma;
            let off = on + th.hyst_m + th.noise_k * sigma;
            let c = signal::debounce(&signal::median_filter(&g, med), on, off, dwell);
            pair[o][p] = c.clone();
            pair[p][o] = c;
            raw[o][p] = g.clone();
            raw[p][o] = g;
        }
    }
    let mut phi: Vec<Vec<bool>> = Vec::with_capacity(no);
    let mut partner: Vec<Vec<Option<ObjectId>>> = Vec::with_capacity(no);
    for o in 0..no {
        phi.push((0..n).map(|k| (0..no).any(|p| pair[o][p][k])).collect());
        partner.push(
            (0..n)
                .map(|k| {
                    let touching = (0..no).any(|p| pair[o][p][k]);
                    (0..no)
                        .filter(|&p| p != o && (!touching || pair[o][p][k]))
                        .min_by(|&a, &b| raw[o][a][k].total_cmp(&raw[o][b][k]).then(a.cmp(&b)))
                        .map(|p| p as ObjectId)
                })
                .collect(),
        );
    }
    (phi, partner, pair)
}

/// Per frame: a tool grasped in the demonstration is being carried (not yet or no longer
/// working on anything): held, and outside the span from its first to its last contact that
/// began after the grasp (a contact it had before, with what it lay on or in, is no work). A
/// tool held from the first frame is the hand's effector throughout (it was never seen being
/// picked up).
fn carried_tools(
    held: &[Option<ObjectId>],
    classes: &[&lfd_core::scenario::ObjectClass],
    phi: &[Vec<bool>],
    n: usize,
) -> Vec<bool> {
    let mut out = vec![false; n];
    let mut k = 0;
    while k < n {
        let Some(o) = held[k].filter(|&o| classes[o as usize].kind == ObjectKind::Tool) else {
            k += 1;
            continue;
        };
        let start = k;
        let mut end = k;
        while end < n && held[end] == Some(o) {
            end += 1;
        }
        if start > 0 {
            let work: Vec<(usize, usize)> = signal::runs(&phi[o as usize][start - 1..end])
                .into_iter()
                .filter(|&(a, _, v)| v && a > 0)
                .map(|(a, b, _)| (start - 1 + a, start - 1 + b))
                .collect();
            let span = work.first().zip(work.last()).map(|(f, l)| (f.0, l.1));
            for (j, c) in out.iter_mut().enumerate().take(end).skip(start) {
                *c = span.is_none_or(|(a, b)| j < a || j > b);
            }
        }
        k = end;
    }
    out
}

/// A frame within [`PICK_S`] of a ψ flip on object `o` (its grasp or its release).
fn near_own_grip(tr: &Tracks, o: usize, k: usize) -> bool {
    let w = frames_of(tr.thresholds.pick_s, tr.rate_hz);
    let (lo, hi) = (k.saturating_sub(w).max(1), (k + w).min(tr.n - 1));
    (lo..=hi).any(|j| {
        tr.psi[j] != tr.psi[j - 1]
            && (tr.psi_object[j] == Some(o as ObjectId)
                || tr.psi_object[j - 1] == Some(o as ObjectId))
    })
}

/// Every flip of a pair's contact: (object, partner, frame), both orders of a pair.
fn pair_flips(tr: &Tracks) -> Vec<(usize, usize, usize)> {
    let no = tr.pair.len();
    let mut out = Vec::new();
    for o in 0..no {
        for p in (0..no).filter(|&p| p != o) {
            let c = &tr.pair[o][p];
            // A contact counts where p is o's partner: the nearest object it touches once the
            // contact is made, or touched just before it broke. A second contact that makes
            // or breaks while o rests on a nearer one (a peeler on a cucumber coming within
            // the tracker's noise of the board under it) is no new interaction.
            let id = Some(p as ObjectId);
            let counts = |k: usize| {
                if c[k] {
                    tr.partner[o][k] == id
                } else {
                    tr.partner[o][k - 1] == id
                }
            };
            out.extend(
                (1..tr.n)
                    .filter(|&k| c[k] != c[k - 1] && counts(k))
                    .map(|k| (o, p, k)),
            );
        }
    }
    out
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
    let dwell = frames_of(tr.thresholds.dwell_s, tr.rate_hz);
    for (o, p, k) in pair_flips(tr) {
        {
            let phi = &tr.pair[o][p];
            let lo = k.saturating_sub(dwell);
            let hi = (k + dwell).min(n - 1);
            // The hand interacts through what it holds: then only the held object's φ counts
            // (another object near the hand may be the other hand's business).
            let holding = tr.held[k].or(tr.held[k - 1]);
            if holding == Some(o as ObjectId) && near_own_grip(tr, o, k) {
                continue;
            }
            let in_roi = match holding {
                Some(h) => h as usize == o,
                None => (lo..=hi).any(|j| tr.gap[o][j] <= tr.thresholds.roi_radius_m),
            };
            if !in_roi {
                continue;
            }
            let objects = vec![o as ObjectId, p as ObjectId];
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
    let merge = frames_of(tr.thresholds.merge_s, tr.rate_hz);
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
