//! The robot's sensors during execution: the wrist force/torque sensor (rigid: contact wrench
//! plus the payload's gravity and inertia, plus clipped Gaussian noise), the joint encoders
//! (14-bit quantisation of the true q), and the robot's camera at 30 Hz (object centroids with
//! noise, state labels, the visible peeled fraction). It owns the sensor models and their noise;
//! it must not change the world (it reads the post-step kinematics and the skin) and draws only
//! from the Sensor stream.
//!
//! **F/T.** The sensor sits at the hand frame (`right_hand`, the wrist flange) and reports, in
//! that frame, the wrench the payload (hand + held object, mass m, centre c) exerts on it:
//! `F = F_c + m·(g − a_c)` and `τ = (p_tip − o)×F_c + (c − o)×m·(g − a_c) − (I·α + ω×I·ω)`, with
//! F_c the contact force at the tool point, and a_c, α the payload's accelerations over the step:
//! the hand frame's twist after the step minus the one before it (kept in State) over dt, carried
//! to the payload's centre as a rigid body. Noise: each force component
//! N(0, σ = [`FT_FORCE_SIGMA_N`]) clipped at ±[`FT_CLIP_SIGMAS`]σ = ±0.175 N, so every reading
//! stays within ±0.2 N of the truth (paper §IV-D); torques σ = [`FT_TORQUE_SIGMA_NM`], same clip.
//!
//! **Camera.** Frame k at ⌊k·10⁹/30⌋ ns of execution time (the robot's ticks). Per present
//! object: centroid + N(0, σ) per axis (σ = the scenario's `object_noise_m`), the state label, and
//! for produce the visible peeled fraction — visible cells are those whose outward normal faces
//! the camera (`n·(camera − p) > 0`). The label is `damaged` (if the class has that state) when a
//! visible cell is gouged, else `peeled` when at least 10% of the visible cells are peeled
//! (paper §IV-B), else the class's initial state. A container (an upright cylinder) is
//! [`FILLED_STATE`] (when its class has that state) while another loose object rests inside it:
//! an object not in the hand whose centroid lies within the container's radius of its axis and
//! between its bottom and its rim (the apple placed in the bowl), or a granular material at
//! least [`super::contents::VISIBLE_LEVEL_M`] deep (its volume, with its noise, is
//! `ContentsPerceived`'s: `super::contents`). The label is the camera's
//! reading of the world's poses; an agent reads only the label.
//! What the camera reports carries the state-detection errors of [`super::camera`] (segmentation
//! at the strip edge, lighting, occlusion by the held tool, small gouges missed).

use lfd_core::event::{ObjectChange, ObjectChanged, ObjectSeen, ScenePerceived};
use lfd_core::scenario::objects::ObjectKind;
use lfd_core::state::{CELL_DAMAGED, CELL_INTACT, CELL_PEELED};
use lfd_core::types::{camera_frame_time_ns, Joints, ObjectId, DOF, TICK_NS};
use lfd_core::{Model, State};
use nalgebra::{Isometry3, Vector3};

use super::camera;
use super::geometry::Capsule;
use super::{Payload, World, DT_S};
use crate::dynamics::{Arm, GRAVITY};

use crate::rng::StreamRng;

/// 1σ of the F/T force noise per axis (N). Chosen so that the ±3.5σ clip is 0.175 N.
pub const FT_FORCE_SIGMA_N: f64 = 0.05;
/// 1σ of the F/T torque noise per axis (N·m). Estimate: the force noise at a 0.1 m lever.
pub const FT_TORQUE_SIGMA_NM: f64 = 0.005;
/// The F/T noise is clipped at this many σ.
pub const FT_CLIP_SIGMAS: f64 = 3.5;
/// Joint encoder resolution: counts per revolution. Estimate: a 14-bit absolute encoder.
pub const ENCODER_COUNTS_PER_REV: f64 = 16384.0;
/// The camera reports [`PEELED_STATE`] from this visible peeled fraction on (paper §IV-B).
pub const PEELED_STATE_FRACTION: f64 = 0.10;
/// The state labels the camera reports for produce beside the class's initial state (the
/// object database's names; the skills' goal checks and the learner compare against them).
pub const PEELED_STATE: &str = "peeled";
pub const DAMAGED_STATE: &str = "damaged";
/// The state label the camera reports for a container with something in it (the object
/// database's name for bowls and cups).
pub const FILLED_STATE: &str = "filled";

/// The joint angles as the encoders read them (quantised true q).
pub fn joint_encoders(q: &Joints) -> Joints {
    let res = 2.0 * core::f64::consts::PI / ENCODER_COUNTS_PER_REV;
    core::array::from_fn(|i| (q[i] / res).round() * res)
}

/// Linear velocity of world point `p` on the tip body and the body's angular velocity.
#[inline]
pub fn body_velocity(
    arm: &Arm,
    poses: &[Isometry3<f64>; DOF],
    qd: &[f64; DOF],
    p: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let mut v = Vector3::zeros();
    let mut w = Vector3::zeros();
    for i in 0..DOF {
        let z = arm.joint_axis_in_root(i, &poses[i].rotation);
        v += z.cross(&(p - poses[i].translation.vector)) * qd[i];
        w += z * qd[i];
    }
    (v, w)
}

/// The noiseless F/T reading (sensor frame): force and torque. `v0, w0` is the hand frame's twist
/// before the step, `v1, w1` after it, `hand1` its pose after it; the payload's centre
/// acceleration is the rigid-body `a_o + α×r + ω×(ω×r)` with `a_o`, α the finite differences of
/// the hand frame's twist over the step.
#[allow(clippy::too_many_arguments)]
pub fn ft_truth(
    payload: &Payload,
    v0: &Vector3<f64>,
    w0: &Vector3<f64>,
    hand1: &Isometry3<f64>,
    v1: &Vector3<f64>,
    w1: &Vector3<f64>,
    contact_force: &Vector3<f64>,
    tip1: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let rot = hand1.rotation.to_rotation_matrix().into_inner();
    let o = hand1.translation.vector;
    let r = rot * payload.com_in_hand_m;
    let a_o = (v1 - v0) / DT_S;
    let alpha = (w1 - w0) / DT_S;
    let a = a_o + alpha.cross(&r) + w1.cross(&w1.cross(&r));
    let i_w = rot * payload.inertia_kg_m2 * rot.transpose();
    let inertial = (GRAVITY - a) * payload.mass_kg;
    let f = contact_force + inertial;
    let tau = (tip1 - o).cross(contact_force) + r.cross(&inertial)
        - (i_w * alpha + w1.cross(&(i_w * w1)));
    (rot.transpose() * f, rot.transpose() * tau)
}

/// The F/T reading of the payload alone at rest at hand pose `hand` (sensor frame): what a
/// controller subtracts to get the contact force ("tare").
pub fn payload_wrench_at_rest(
    payload: &Payload,
    hand: &Isometry3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let r = hand.rotation.to_rotation_matrix().into_inner();
    let g = GRAVITY * payload.mass_kg;
    let lever = r * payload.com_in_hand_m;
    (r.transpose() * g, r.transpose() * lever.cross(&g))
}

/// Adds the clipped noise to a true reading; returns the reading.
pub fn ft_noise(
    force: &Vector3<f64>,
    torque: &Vector3<f64>,
    rng: &mut StreamRng,
) -> (Vector3<f64>, Vector3<f64>) {
    let clip = FT_CLIP_SIGMAS;
    let (a, b) = rng.gaussian_pair();
    let (c, d) = rng.gaussian_pair();
    let (e, f) = rng.gaussian_pair();
    let n = |z: f64, s: f64| z.clamp(-clip, clip) * s;
    (
        force
            + Vector3::new(
                n(a, FT_FORCE_SIGMA_N),
                n(b, FT_FORCE_SIGMA_N),
                n(c, FT_FORCE_SIGMA_N),
            ),
        torque
            + Vector3::new(
                n(d, FT_TORQUE_SIGMA_NM),
                n(e, FT_TORQUE_SIGMA_NM),
                n(f, FT_TORQUE_SIGMA_NM),
            ),
    )
}

/// Whether the tick after `state` is due a camera frame: the execution time after it reaches
/// frame `state.exec.camera_frames`'s time.
pub fn camera_due(state: &State) -> bool {
    let t_after = (state.robot.ticks + 1) * TICK_NS;
    t_after >= camera_frame_time_ns(state.exec.camera_frames as u64)
}

/// Visible cells of a produce and how many of them are peeled or damaged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct VisibleFractions {
    pub visible: u32,
    pub peeled: u32,
    pub damaged: u32,
}

impl VisibleFractions {
    /// Peeled fraction of the visible surface.
    pub fn peeled_fraction(&self) -> f64 {
        if self.visible == 0 {
            0.0
        } else {
            self.peeled as f64 / self.visible as f64
        }
    }
}

/// Which angular columns of produce `object`'s skin grid face the camera (None for non-produce).
pub fn visible_columns(wm: &World, state: &State, object: ObjectId) -> Option<Vec<bool>> {
    let pm = wm.produce(object)?;
    let os = state.objects.get(object as usize)?;
    let cap = Capsule::new(pm, os.position_m, os.yaw_rad);
    // A cell at (s_i, θ_j) has centre p = c + s_i·axis + R·n_j and outward normal n_j ⊥ axis, so
    // n_j·(camera − p) = n_j·(camera − c) − R: visibility depends on the column j only.
    let to_cam = wm.camera_m - cap.center;
    Some(
        pm.cell_dirs
            .iter()
            .map(|[c, s]| cap.radial(*c, *s).dot(&to_cam) > pm.radius_m)
            .collect(),
    )
}

/// The visible cells of produce `object` from the camera, counting the skin of `state` with the
/// cell changes in `fresh` (this tick's, not yet folded) applied. None for non-produce or before
/// the individual is spawned.
pub fn visible_fractions(
    wm: &World,
    state: &State,
    object: ObjectId,
    fresh: &[ObjectChanged],
) -> Option<VisibleFractions> {
    let pm = wm.produce(object)?;
    let ind = state.objects.get(object as usize)?.individual.as_ref()?;
    let n_ang = pm.angular_cells as usize;
    let cols = visible_columns(wm, state, object)?;
    let visible_col = |j: usize| cols[j];
    let visible_cell = |idx: usize| visible_col(idx % n_ang);
    let mut out = VisibleFractions::default();
    for j in (0..n_ang).filter(|&j| visible_col(j)) {
        for &v in ind.skin.iter().skip(j).step_by(n_ang) {
            out.visible += 1;
            match v {
                CELL_PEELED => out.peeled += 1,
                CELL_DAMAGED => out.damaged += 1,
                _ => {}
            }
        }
    }
    for ch in fresh.iter().filter(|c| c.object == object) {
        match &ch.change {
            ObjectChange::CellsPeeled { cells } => {
                out.peeled += cells.iter().filter(|&&i| visible_cell(i as usize)).count() as u32;
            }
            ObjectChange::CellsDamaged { cells } => {
                for &i in cells {
                    if visible_cell(i as usize) {
                        out.damaged += 1;
                        if ind.skin.get(i as usize) == Some(&CELL_PEELED) {
                            out.peeled -= 1;
                        }
                        debug_assert!(ind
                            .skin
                            .get(i as usize)
                            .is_some_and(|&v| v == CELL_INTACT || v == CELL_PEELED));
                    }
                }
            }
            _ => {}
        }
    }
    Some(out)
}

/// The distance from `at` to the nearest held tool (None when no tool is held).
fn nearest_tool_m(
    model: &Model,
    state: &State,
    positions: &dyn Fn(ObjectId) -> [f64; 3],
    at: &[f64; 3],
) -> Option<f64> {
    let held = state.robot.grasped?;
    (model.object(held).class.kind == ObjectKind::Tool).then(|| {
        let q = positions(held);
        libm::sqrt((0..3).map(|i| (q[i] - at[i]) * (q[i] - at[i])).sum())
    })
}

/// The camera frame `state.exec.camera_frames`, seen after this tick's changes `fresh`.
/// `positions` gives every object's centroid after the tick (held objects move with the hand).
#[inline(never)] // Its own entry in a profile (tools/bench/profile_tick.sh); a few calls a tick.
pub fn camera_frame(
    wm: &World,
    model: &Model,
    state: &State,
    fresh: &[ObjectChanged],
    positions: &dyn Fn(ObjectId) -> [f64; 3],
    rng: &mut StreamRng,
) -> ScenePerceived {
    let mut objects = Vec::new();
    for (id, os) in state.objects.iter().enumerate() {
        let id = id as ObjectId;
        // Produce not yet spawned, or removed, is not in the scene.
        if !os.present {
            continue;
        }
        let class = &model.object(id).class;
        let p = positions(id);
        let (a, b) = rng.gaussian_pair();
        // The pair's second Gaussian was drawn and discarded before the camera reported a
        // heading: it is the heading's noise now, so every other draw stays where it was.
        let (c, d) = rng.gaussian_pair();
        let s = wm.object_noise_m;
        let centroid_m = [p[0] + a * s, p[1] + b * s, p[2] + c * s];
        let yaw_rad = os.yaw_rad + d * yaw_noise_rad(s, crate::world::extent(class));
        let (state_label, fraction) = match (class.kind, visible_fractions(wm, state, id, fresh)) {
            (ObjectKind::Produce, Some(v)) => {
                let cols = visible_columns(wm, state, id).unwrap_or_default();
                let visible_col = |j: usize| cols.get(j).copied().unwrap_or(false);
                let edges = camera::peeled_edge_cells(wm, state, id, fresh, &visible_col);
                let tool = nearest_tool_m(model, state, positions, &p);
                let mut crng = StreamRng::at(
                    state.seed,
                    crate::rng::Stream::Camera,
                    camera::word_pos(state.exec.camera_frames, id),
                );
                let seen = camera::detect(&v, edges, tool, &mut crng);
                let f = seen.peeled_fraction;
                let label = if seen.damage_seen && class.has_state(DAMAGED_STATE) {
                    DAMAGED_STATE
                } else if f >= PEELED_STATE_FRACTION && class.has_state(PEELED_STATE) {
                    PEELED_STATE
                } else {
                    class.initial_state()
                };
                (label.to_string(), f)
            }
            (ObjectKind::Container, _)
                if class.has_state(FILLED_STATE)
                    && (holds_something(model, state, fresh, positions, id)
                        || holds_material(wm, state, id)) =>
            {
                (FILLED_STATE.to_string(), 0.0)
            }
            _ => (class.initial_state().to_string(), 0.0),
        };
        objects.push(ObjectSeen {
            object: id,
            centroid_m,
            state: state_label,
            visible_peeled_fraction: fraction,
            yaw_rad: Some(yaw_rad),
        });
    }
    ScenePerceived {
        frame: state.exec.camera_frames,
        objects,
        rng_sensor_word_pos: rng.word_pos(),
    }
}

/// Whether a loose object rests inside container `c`: present, not in the hand after this
/// tick's changes `fresh`, its centroid within the container's radius of its axis and between
/// its bottom and its rim.
fn holds_something(
    model: &Model,
    state: &State,
    fresh: &[ObjectChanged],
    positions: &dyn Fn(ObjectId) -> [f64; 3],
    c: ObjectId,
) -> bool {
    let class = &model.object(c).class;
    let p = positions(c);
    let half = 0.5 * class.length_m;
    state.objects.iter().enumerate().any(|(id, os)| {
        let id = id as ObjectId;
        let kind = model.object(id).class.kind;
        if id == c || !os.present || matches!(kind, ObjectKind::Fixture | ObjectKind::Container) {
            return false;
        }
        if in_hand_after(os.attached_to_hand, fresh, id) {
            return false;
        }
        let q = positions(id);
        let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
        dx * dx + dy * dy < class.radius_m * class.radius_m && (q[2] - p[2]).abs() <= half
    })
}

/// Whether container `c` holds a granular material at least
/// [`super::contents::VISIBLE_LEVEL_M`] deep (grains covering its bottom).
fn holds_material(wm: &World, state: &State, c: ObjectId) -> bool {
    let (Some(v), Some(k)) = (
        wm.contents.vessel(c),
        state.objects[c as usize].contents.as_ref(),
    ) else {
        return false;
    };
    k.volume_m3 / v.opening_m2() >= super::contents::VISIBLE_LEVEL_M
}

/// Whether container `c` holds a loose object now, from the State's true positions (the truth
/// the camera's `filled` label is drawn from; the house's evaluation column).
pub fn holds_something_now(model: &Model, state: &State, c: ObjectId) -> bool {
    let at = |id: ObjectId| state.objects[id as usize].position_m;
    holds_something(model, state, &[], &at, c)
}

/// Whether object `id` is in the hand after this tick's changes `fresh` (a grasp or a release
/// this tick is not folded yet).
fn in_hand_after(attached: bool, fresh: &[ObjectChanged], id: ObjectId) -> bool {
    fresh
        .iter()
        .filter(|c| c.object == id)
        .fold(attached, |held, c| match c.change {
            ObjectChange::Grasped { .. } => true,
            ObjectChange::Released { .. } => false,
            _ => held,
        })
}

/// 1σ of the camera's heading of an object of largest extent `extent_m` whose centroid it sees
/// with 1σ `centroid_noise_m` (rad). Estimate: the heading is the line through the object's two
/// ends, each located as well as the centroid, so σ ≈ √2·σ_c / extent; a round fruit's heading
/// is then barely known, as for a real camera. Capped at π/4 (a small object's heading is
/// anywhere, and the cap keeps the noise finite).
pub fn yaw_noise_rad(centroid_noise_m: f64, extent_m: f64) -> f64 {
    let s = core::f64::consts::SQRT_2 * centroid_noise_m / extent_m.max(1e-3);
    s.min(core::f64::consts::FRAC_PI_4)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Stream;

    #[test]
    fn encoders_quantise_to_14_bits() {
        let q = [0.1, -0.2, 0.3, 1.0, -1.5, 2.0, 3.0];
        let e = joint_encoders(&q);
        let res = 2.0 * core::f64::consts::PI / ENCODER_COUNTS_PER_REV;
        for i in 0..7 {
            assert!((e[i] - q[i]).abs() <= 0.5 * res + 1e-15);
        }
    }

    #[test]
    fn noise_pair_is_standard_normal() {
        let mut r = StreamRng::at(3, Stream::Sensor, 0);
        let n = 20_000;
        let (mut s1, mut s2, mut s12) = (0.0, 0.0, 0.0);
        for _ in 0..n {
            let (a, b) = r.gaussian_pair();
            s1 += a * a;
            s2 += b * b;
            s12 += a * b;
        }
        assert!((s1 / n as f64 - 1.0).abs() < 0.05);
        assert!((s2 / n as f64 - 1.0).abs() < 0.05);
        assert!((s12 / n as f64).abs() < 0.03);
    }
}
