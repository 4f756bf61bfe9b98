//! What the robot senses while a skill runs (paper §IV-C, §IV-D; DESIGN §8): where it believes
//! an object is (the camera anchor), the wrist F/T reading turned into a contact force in the
//! world frame (payload weight and inertia removed), and the contact, engagement and sliding
//! flags the control laws and goal checks read. It owns these estimates only: it reads the
//! robot's percepts and knowledge (`crate::percepts`, `crate::knowledge`), never the world's
//! truth, and chooses no law.
//!
//! Contact is sensed above [`CONTACT_ON_N`] (3σ of the sensor noise) and lost below
//! [`CONTACT_OFF_N`]; engagement when the tangential force exceeds the blade friction μ·F_n by
//! half the class's cutting resistance G_c·w (both from the object database).

use nalgebra::Vector3;

use crate::knowledge::Knowledge;
use crate::percepts::Percepts;
use lfd_core::event::AnchorEstimate;
use lfd_core::types::{ObjectId, Vec3};

use super::control::point_velocity;
use super::gains::{CONTACT_OFF_N, CONTACT_ON_N, SLIDING_SPEED_M_PER_S};
use crate::world::sensors::payload_wrench_at_rest;
use crate::world::{ToolJacobian, DT_S};

/// Where the robot believes `object` is: the camera anchor estimate, else the last centroid the
/// camera saw, else the scene's placement (before the first camera frame).
pub fn believed_position(kn: &Knowledge, p: &Percepts<'_>, object: ObjectId) -> Vec3 {
    if let Some(a) = p.exec.anchor.filter(|a| a.object == object) {
        return a.position_m;
    }
    p.objects
        .get(object)
        .and_then(|o| o.centroid_m)
        .unwrap_or_else(|| kn.scene_position_m(object))
}

/// The level surface (z, m) of the material the robot believes container `object` holds: its
/// believed bottom (the database's height about the believed centroid) plus the camera's fill
/// over the opening. None for an object that is no container or that it never saw holding any.
pub fn believed_level_z(kn: &Knowledge, p: &Percepts<'_>, object: ObjectId) -> Option<f64> {
    let v = kn.contents.vessel(object)?;
    let fill = p.objects.get(object)?.fill_m3?;
    let bottom = believed_position(kn, p, object)[2] - 0.5 * v.height_m;
    Some(bottom + (fill / v.opening_m2()).min(v.height_m))
}

/// The heading the robot believes `object` lies along (rad): the camera's last report, else the
/// scenario's placement. The grasp of a lying tool orients the hand with it; a stroke plans on
/// the scenario's heading of the vegetable (a camera heading would turn the frozen contact
/// geometry with every frame's noise).
pub fn believed_yaw_rad(kn: &Knowledge, p: &Percepts<'_>, object: ObjectId) -> f64 {
    p.objects
        .get(object)
        .and_then(|o| o.yaw_rad)
        .unwrap_or_else(|| kn.scene_yaw_rad(object))
}

/// The anchor estimate after folding the newest camera frame (if one arrived since the last).
pub fn updated_anchor(p: &Percepts<'_>, object: ObjectId) -> Option<AnchorEstimate> {
    let prev = p.exec.anchor.filter(|a| a.object == object);
    let seen = p.objects.get(object)?.centroid_m;
    let frames_now = p.exec.camera_frames;
    match (prev, seen) {
        (Some(p), Some(s)) if frames_now > p.camera_frame => {
            let n = (p.frames + 1).min(AnchorEstimate::MAX_FRAMES);
            let w = 1.0 / n as f64;
            let pos: Vec3 =
                core::array::from_fn(|i| p.position_m[i] + w * (s[i] - p.position_m[i]));
            Some(AnchorEstimate {
                object,
                position_m: pos,
                frames: n,
                camera_frame: frames_now,
            })
        }
        (Some(p), _) => Some(p),
        (None, Some(s)) => Some(AnchorEstimate {
            object,
            position_m: s,
            frames: 1,
            camera_frame: frames_now,
        }),
        (None, None) => None,
    }
}
/// What the F/T says, in the world frame, about the contact at the tool.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensed {
    /// The contact force estimate (reading minus the payload's weight), world frame.
    pub force_w: Vector3<f64>,
    /// Its component along the outward normal, and the tangential magnitude.
    pub normal_n: f64,
    pub tangential_n: f64,
}

/// The velocity of the F/T payload's centre of mass at the state's q, q̇ (world, m/s).
pub fn payload_velocity(kn: &Knowledge, p: &Percepts<'_>) -> Vector3<f64> {
    let held = p.robot.grasped;
    let com = kn.payload(held).com_in_hand_m;
    point_velocity(&kn.arm(held).jacobian(&p.robot.q, &com), &p.robot.qd)
}

/// Reads the wrist F/T of the last tick against the outward normal `n`: the reading minus the
/// payload's weight and inertia `m·(g − a)`, with a the payload's acceleration over the last
/// tick from the encoders (`prev_payload_velocity`: the velocity the previous command saw; None
/// on a skill's first tick, then a = 0). Without the inertia term a force loop at 1 kHz feeds
/// its own set-point changes back through the sensor (1.26 kg · Δv/dt).
pub fn sense(
    kn: &Knowledge,
    p: &Percepts<'_>,
    n: &Vector3<f64>,
    prev_payload_velocity: Option<Vector3<f64>>,
) -> Sensed {
    let held = p.robot.grasped;
    let com = kn.payload(held).com_in_hand_m;
    let (hand, jac) = kn.arm(held).tip_and_jacobian(&p.robot.q, &com);
    sense_at(
        kn,
        p,
        n,
        prev_payload_velocity,
        &hand,
        &point_velocity(&jac, &p.robot.qd),
    )
}

/// [`sense`] from the hand pose and the payload velocity ([`payload_velocity`]) at the state's
/// q, q̇, which the controller computes once per tick.
fn sense_at(
    kn: &Knowledge,
    p: &Percepts<'_>,
    n: &Vector3<f64>,
    prev_payload_velocity: Option<Vector3<f64>>,
    hand: &nalgebra::Isometry3<f64>,
    payload_velocity_now: &Vector3<f64>,
) -> Sensed {
    let held = p.robot.grasped;
    let payload = kn.payload(held);
    let (tare_f, _) = payload_wrench_at_rest(payload, hand);
    let accel =
        prev_payload_velocity.map_or(Vector3::zeros(), |v0| (payload_velocity_now - v0) / DT_S);
    let f_s = Vector3::from(p.robot.wrench_force_n) - tare_f
        + hand.rotation.inverse() * (accel * payload.mass_kg);
    let force_w = hand.rotation * f_s;
    let normal_n = force_w.dot(n);
    let tangential_n = (force_w - n * normal_n).norm();
    Sensed {
        force_w,
        normal_n,
        tangential_n,
    }
}

/// This tick's contact estimate against the normal `n` the law senses along.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ContactSensing {
    pub sensed: Sensed,
    /// F_n above the hysteresis threshold.
    pub contact: bool,
    /// The blade friction μ and the cutting resistance G_c·w (N) of the stroke's produce.
    pub cutting: Option<(f64, f64)>,
    /// The blade is felt cutting: in contact, and the tangential force exceeds μ·F_n by G_c·w/2.
    pub engaged: bool,
    /// Ticks since contact was last sensed (0 until the first contact).
    pub no_contact_ticks: u32,
    /// The tool point's velocity (world, m/s).
    pub tool_velocity: Vector3<f64>,
    /// The tool slides along the surface faster than [`SLIDING_SPEED_M_PER_S`].
    pub sliding: bool,
}

/// Where the arm is this tick, as contact sensing reads it: the hand (tip link) pose, the tool
/// point's Jacobian and the F/T payload's velocity at the state's (q, q̇).
pub(crate) struct ArmNow<'k> {
    pub hand: &'k nalgebra::Isometry3<f64>,
    pub tool_jac: &'k ToolJacobian,
    pub payload_velocity: &'k Vector3<f64>,
}

/// Senses the contact along `n` from the F/T reading, with the contact hysteresis and the
/// contact-loss count carried from the last command; `stroke_object` is the object of the
/// skill's stroke (its database cutting values tell engagement).
#[inline(never)] // Its own entry in a profile (tools/bench/profile_tick.sh); a few calls a tick.
pub(crate) fn sense_contact(
    kn: &Knowledge,
    p: &Percepts<'_>,
    arm: &ArmNow<'_>,
    stroke_object: Option<ObjectId>,
    n: &Vector3<f64>,
) -> ContactSensing {
    let prev = p.exec.last_command.as_ref();
    let sensed = sense_at(
        kn,
        p,
        n,
        prev.map(|c| Vector3::from(c.payload_velocity_m_per_s)),
        arm.hand,
        arm.payload_velocity,
    );
    let was_contact = prev.is_some_and(|c| c.sensed_contact);
    let contact = if was_contact {
        sensed.normal_n > CONTACT_OFF_N
    } else {
        sensed.normal_n > CONTACT_ON_N
    };
    let cutting = stroke_object
        .and_then(|o| kn.produce(o))
        .map(|pm| (pm.contact.blade_friction, pm.cutting_resistance_n));
    let engaged = contact
        && cutting
            .is_some_and(|(mu, gw)| sensed.tangential_n - mu * sensed.normal_n.max(0.0) > 0.5 * gw);
    #[cfg(test)]
    let engaged = crate::percepts::plant::blade_engaged(p).unwrap_or(engaged);
    let ever_contact = prev.is_some_and(|c| c.sensed_contact || c.no_contact_ticks > 0);
    let no_contact_ticks = if contact {
        0
    } else if ever_contact {
        prev.map_or(0, |c| c.no_contact_ticks) + 1
    } else {
        0
    };
    let tool_velocity = point_velocity(arm.tool_jac, &p.robot.qd);
    let sliding = (tool_velocity - n * tool_velocity.dot(n)).norm() > SLIDING_SPEED_M_PER_S;
    ContactSensing {
        sensed,
        contact,
        cutting,
        engaged,
        no_contact_ticks,
        tool_velocity,
        sliding,
    }
}
