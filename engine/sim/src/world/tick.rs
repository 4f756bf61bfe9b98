//! The world tick and the kinematic helpers the controllers use. One [`tick`] advances the world
//! by 1 ms in the fixed order dynamics → contact → peel → sensors (the controller ran before, and
//! its torque and hand command are the inputs), reading everything from `State` and returning the
//! facts for the reducer. It must not write State or keep memory between calls.
//!
//! 1. **Dynamics**: the arm model for what the hand holds steps with the commanded torque and the
//!    contact force of the previous tick (`state.robot.contact_force_n`, acting at the previous tool
//!    point `state.robot.tool_in_world_m`): symplectic Euler, the force from the start of the step.
//!    The fingers move (the hand).
//! 2. **Contact** at the new configuration: the produce the tool point penetrates most, its
//!    Hunt–Crossley normal force, the blade's engagement (hysteresis against the individual's
//!    forces, only with a blade in the hand and on the object touched before), friction and
//!    cutting resistance; the board.
//! 3. **Peel**: with the blade engaged before and after on the same object, the swept intact cells
//!    are peeled; above the damage force the swept and pressed cells are gouged instead.
//! 4. **Sensors**: the wrist F/T (truth + clipped noise; its inertial term differentiates the hand
//!    frame's twist, which the state keeps from the previous tick) and, when due, the camera frame,
//!    both from the Sensor stream at `state.rng.sensor` (wrench first, camera after it).
//!
//! Events of one tick, in this order: `WorldStepped`, the `ObjectChanged`s, `WrenchSampled`,
//! `ScenePerceived` ([`TickFacts::events`]).

use lfd_core::event::{
    ContentsCamera, ContentsPerceived, Event, ObjectChange, ObjectChanged, ScenePerceived,
    WorldStepped, WrenchSampled,
};
use lfd_core::state::Individual;
use lfd_core::types::{Joints, ObjectId, Vec3};
use lfd_core::{Model, State};
use nalgebra::{Isometry3, Point3, Translation3, Vector3};

use super::contact::{board_force, friction_budget, produce_force, produce_normal_force};
use super::geometry::{query_capsule, Capsule, SurfaceQuery};
use super::hand::update_hand;
use super::peel::{engaged_next, gouged_cells, swept_cells, SkinPoint};
use super::sensors::{
    body_velocity, camera_due, camera_frame, ft_noise, ft_truth, payload_wrench_at_rest,
};
use super::{ProduceBody, World, DT_S};
use crate::dynamics::{step, ArmState, ExternalWrench, Jacobian, DOF};
use crate::rng::{Stream, StreamRng};

/// The geometric Jacobian at the tool point (6 × 7, linear rows first, world frame).
pub type ToolJacobian = Jacobian;

/// What one tick produced.
#[derive(Debug, Clone, PartialEq)]
pub struct TickFacts {
    pub stepped: WorldStepped,
    pub wrench: WrenchSampled,
    /// Grasp/release, peeled and damaged cells (only fresh cells).
    pub changes: Vec<ObjectChanged>,
    pub camera: Option<ScenePerceived>,
    /// The camera's view of the granular contents, in a scene with some (after `camera`).
    pub contents: Option<ContentsPerceived>,
    /// The F/T reading without noise (sensor frame); not an event (tests and analysis).
    pub wrench_truth_force_n: Vec3,
    pub wrench_truth_torque_nm: Vec3,
    /// The board's normal force on the tool (N); not an event.
    pub board_force_n: f64,
}

impl TickFacts {
    /// The tick's events in their fixed order.
    pub fn events(self) -> Vec<Event> {
        let mut out = Vec::new();
        self.push_events(|e| out.push(e));
        out
    }

    /// [`TickFacts::events`] one by one, without collecting them (the tick loop's way). A
    /// callback, not an iterator: a chain of iterators passes each 432-byte event up through
    /// every link of the chain, a copy per link.
    #[inline]
    pub fn push_events(self, mut push: impl FnMut(Event)) {
        push(Event::WorldStepped(self.stepped));
        for change in self.changes {
            push(Event::ObjectChanged(change));
        }
        push(Event::WrenchSampled(self.wrench));
        if let Some(camera) = self.camera {
            push(Event::ScenePerceived(camera));
        }
        if let Some(contents) = self.contents {
            push(Event::ContentsPerceived(contents));
        }
    }
}

/// The tool point's pose in the world (hand orientation) for what the hand holds at `q`.
pub fn tool_in_world(wm: &World, held: Option<ObjectId>, q: &Joints) -> Isometry3<f64> {
    let tip = wm.held_geometry(held).tip_in_hand_m;
    wm.arm(held).fk_tip(q) * Translation3::from(tip)
}

/// The geometric Jacobian at the tool point for what the hand holds.
pub fn tool_jacobian(wm: &World, held: Option<ObjectId>, q: &Joints) -> ToolJacobian {
    wm.arm(held)
        .jacobian(q, &wm.held_geometry(held).tip_in_hand_m)
}

/// [`tool_in_world`] and [`tool_jacobian`] from one forward-kinematics pass (bit-identical to
/// the two calls; the controller needs both every tick).
pub fn tool_pose_and_jacobian(
    wm: &World,
    held: Option<ObjectId>,
    q: &Joints,
) -> (Isometry3<f64>, ToolJacobian) {
    let tip = wm.held_geometry(held).tip_in_hand_m;
    let (hand, jac) = wm.arm(held).tip_and_jacobian(q, &tip);
    (hand * Translation3::from(tip), jac)
}

/// The tool point's velocity after the last tick (world, m/s), from the hand's twist in `state`.
pub fn tool_velocity(wm: &World, state: &State) -> Vector3<f64> {
    let r = &state.robot;
    let hand = wm.arm(r.grasped).fk_tip(&r.q);
    let tip = Vector3::from(r.tool_in_world_m);
    Vector3::from(r.hand_velocity_m_per_s)
        + Vector3::from(r.hand_angular_velocity_rad_per_s).cross(&(tip - hand.translation.vector))
}

/// What the wrist F/T reads from the payload's weight alone at `q` (sensor frame: force N,
/// torque N·m): subtract it from a reading to get the contact wrench of a slow motion ("tare").
pub fn ft_gravity(wm: &World, held: Option<ObjectId>, q: &Joints) -> (Vector3<f64>, Vector3<f64>) {
    payload_wrench_at_rest(wm.payload(held), &wm.arm(held).fk_tip(q))
}

/// Rigid-body gravity torques g(q) of the arm with the hand and what it holds (N·m).
pub fn gravity(wm: &World, held: Option<ObjectId>, q: &Joints) -> Joints {
    wm.arm(held).gravity(q)
}

/// The motor torque that holds the arm still at `q`: g(q) minus the s1 offload spring (the
/// integrator applies the spring itself) (N·m).
pub fn hold_torque(wm: &World, held: Option<ObjectId>, q: &Joints) -> Joints {
    let arm = wm.arm(held);
    let g = arm.gravity(q);
    let springs = arm.springs();
    core::array::from_fn(|i| g[i] - springs[i].torque(q[i]))
}

/// The motor torque that gives the arm, at rest at `q`, the joint acceleration `qdd`:
/// `M(q)·q̈ + g(q)` minus the offload spring (N·m); [`hold_torque`] at `q̈ = 0` up to rounding.
pub fn inertia_hold_torque(wm: &World, held: Option<ObjectId>, q: &Joints, qdd: &Joints) -> Joints {
    let arm = wm.arm(held);
    let t = arm.inertia_gravity_torque(q, qdd);
    let springs = arm.springs();
    core::array::from_fn(|i| t[i] - springs[i].torque(q[i]))
}

/// The produce contact the tool point at `tip` makes: the present, spawned, not-held produce it
/// penetrates most.
fn produce_contact<'a>(wm: &'a World, state: &'a State, tip: &Vector3<f64>) -> Option<Touch<'a>> {
    let mut best: Option<Touch<'a>> = None;
    for (wo, os) in wm.objects.iter().zip(&state.objects) {
        let (Some(pm), Some(ind)) = (&wo.produce, &os.individual) else {
            continue;
        };
        if !os.present || os.attached_to_hand {
            continue;
        }
        let cap = Capsule::new(pm, os.position_m, os.yaw_rad);
        let q = query_capsule(&cap, wo.id, tip);
        if q.distance_m < 0.0
            && best
                .as_ref()
                .is_none_or(|b| q.distance_m < b.query.distance_m)
        {
            best = Some(Touch {
                query: q,
                cap,
                pm,
                ind,
            });
        }
    }
    best
}

/// A produce contact: where, the capsule, the class model and the individual.
struct Touch<'a> {
    query: SurfaceQuery,
    cap: Capsule,
    pm: &'a ProduceBody,
    ind: &'a Individual,
}

/// One world tick (1 ms) from `state` with the controller's torque `tau_cmd` and hand command
/// `hand_closed` (true = close/keep closed). See the module doc for the order.
#[inline(never)] // Its own entry in a profile (tools/bench/profile_tick.sh); one call a tick.
pub fn tick(
    wm: &World,
    model: &Model,
    state: &State,
    tau_cmd: &[f64; DOF],
    hand_closed: bool,
) -> TickFacts {
    let r = &state.robot;
    let held = r.grasped;
    let arm = wm.arm(held);
    let geo = wm.held_geometry(held);

    // 1. Dynamics.
    let s0 = ArmState { q: r.q, qd: r.qd };
    let fc_prev = Vector3::from(r.contact_force_n);
    let ext = (fc_prev != Vector3::zeros())
        .then(|| ExternalWrench::at_point(fc_prev, Vector3::from(r.tool_in_world_m)));
    let res = step(arm, &s0, tau_cmd, ext.as_ref(), DT_S);
    let (q1, qd1) = (res.state.q, res.state.qd);
    let poses1 = arm.fk_all(&q1);
    let hand1 = poses1[DOF - 1] * arm.tip_offset();
    let tip1 = (hand1 * Point3::from(geo.tip_in_hand_m)).coords;
    let o1 = hand1.translation.vector;
    let (v_hand, w_hand) = body_velocity(arm, &poses1, &qd1, &o1);
    let v_tip = v_hand + w_hand.cross(&(tip1 - o1));
    let hand = update_hand(wm, state, &hand1, hand_closed);
    let mut changes: Vec<ObjectChanged> = Vec::new();
    if let Some(c) = hand.change.clone() {
        changes.push(c);
    }

    // 2. Contact.
    let contact = produce_contact(wm, state, &tip1);
    let mut force = Vector3::zeros();
    let mut normal_force_n = 0.0;
    let mut engaged = false;
    let mut used_tangential = 0.0;
    let mut contact_object = None;
    if let Some(Touch {
        query: q, pm, ind, ..
    }) = &contact
    {
        normal_force_n = produce_normal_force(&pm.contact, q, &v_tip);
        let same = r.contact_object == Some(q.object);
        engaged = engaged_next(
            r.blade_engaged,
            same,
            geo.blade.is_some(),
            normal_force_n,
            ind,
        );
        let mu = if geo.blade.is_some() {
            pm.contact.blade_friction
        } else {
            pm.contact.surface_friction
        };
        let cutting = if engaged {
            pm.cutting_resistance_n
        } else {
            0.0
        };
        let v_t = v_tip - q.normal * v_tip.dot(&q.normal);
        let (f, left) = produce_force(
            q,
            &v_tip,
            normal_force_n,
            mu,
            cutting,
            friction_budget(v_t.norm()),
        );
        used_tangential = friction_budget(v_t.norm()) - left;
        force += f;
        contact_object = Some(q.object);
    }
    let mut board_force_n = 0.0;
    if let Some(b) = &wm.board {
        let v_xy = (v_tip.x * v_tip.x + v_tip.y * v_tip.y).sqrt();
        let (f, n) = board_force(
            b,
            &tip1,
            &v_tip,
            (friction_budget(v_xy) - used_tangential).max(0.0),
        );
        force += f;
        board_force_n = n;
    }

    // Granular contents: the bowl's resistance in a bed, and what it lifts or sheds.
    if let (Some(h), true) = (held, wm.contents.active) {
        let motion = super::contents::BowlMotion {
            tip_m: tip1,
            velocity_m_per_s: v_tip,
            opening_normal: hand1.rotation * Vector3::from(super::contents::OPENING_IN_HAND),
        };
        let c = super::contents::tick(&wm.contents, state, h, &motion, DT_S);
        force += c.force_n;
        changes.extend(c.changes);
    }

    // 3. Peel.
    if let (
        Some(Touch {
            query: q,
            cap,
            pm,
            ind,
        }),
        Some(_),
    ) = (&contact, geo.blade)
    {
        let same = r.contact_object == Some(q.object);
        // Where the blade was on this skin at the end of the last tick (only queried when used).
        let prev = || {
            same.then(|| {
                SkinPoint::from(&query_capsule(
                    cap,
                    q.object,
                    &Vector3::from(r.tool_in_world_m),
                ))
            })
        };
        let now = SkinPoint::from(q);
        if normal_force_n > ind.damage_force_n {
            let prev = prev();
            let cells = gouged_cells(pm, &ind.skin, prev, now);
            if !cells.is_empty() {
                changes.push(ObjectChanged {
                    object: q.object,
                    change: ObjectChange::CellsDamaged { cells },
                });
            }
        } else if engaged && r.blade_engaged {
            if let Some(p0) = prev() {
                let cells = swept_cells(pm, &ind.skin, p0, now);
                if !cells.is_empty() {
                    changes.push(ObjectChanged {
                        object: q.object,
                        change: ObjectChange::CellsPeeled { cells },
                    });
                }
            }
        }
    }

    // 4. Sensors.
    let held_pos: Vec3 = match held {
        Some(_) => (hand1 * Point3::from(r.grasp_in_hand_m)).coords.into(),
        None => tip1.into(),
    };
    let (v0, w0) = (
        Vector3::from(r.hand_velocity_m_per_s),
        Vector3::from(r.hand_angular_velocity_rad_per_s),
    );
    let (f_true, t_true) = ft_truth(
        wm.payload(held),
        &v0,
        &w0,
        &hand1,
        &v_hand,
        &w_hand,
        &force,
        &tip1,
    );
    let mut rng = StreamRng::at(state.seed, Stream::Sensor, state.rng.sensor);
    let (f_meas, t_meas) = ft_noise(&f_true, &t_true, &mut rng);
    let wrench = WrenchSampled {
        force_n: f_meas.into(),
        torque_nm: t_meas.into(),
        rng_sensor_word_pos: rng.word_pos(),
    };
    let camera = camera_due(state).then(|| {
        let positions = |id: ObjectId| -> [f64; 3] {
            if held == Some(id) {
                held_pos
            } else {
                state.objects[id as usize].position_m
            }
        };
        camera_frame(wm, model, state, &changes, &positions, &mut rng)
    });
    let contents = match (&camera, wm.contents.active) {
        (Some(c), true) => Some(super::contents::perceive(
            &wm.contents,
            state,
            ContentsCamera::Robot,
            c.frame,
            &mut rng,
        )),
        _ => None,
    };

    TickFacts {
        stepped: WorldStepped {
            q: q1,
            qd: qd1,
            tau_applied_nm: res.tau_applied,
            contact_force_n: force.into(),
            normal_force_n,
            in_contact: contact.is_some(),
            blade_engaged: engaged,
            tool_in_world_m: tip1.into(),
            contact_object,
            held_object_in_world_m: held_pos,
            finger_rad: hand.finger_rad,
            tactile_n: hand.tactile_n,
            hand_velocity_m_per_s: v_hand.into(),
            hand_angular_velocity_rad_per_s: w_hand.into(),
        },
        wrench,
        changes,
        camera,
        contents,
        wrench_truth_force_n: f_true.into(),
        wrench_truth_torque_nm: t_true.into(),
        board_force_n,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::test_support::{db_text, URDF};
    use crate::world::testkit::{fold, scene, Placement};
    use lfd_core::types::TICK_NS;

    const HOME: Joints = [0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0];

    /// 2 N down, 3 N along the cucumber, a spring–damper holding the blade on the top line.
    fn press(wm: &World, state: &State, y0: f64) -> Joints {
        let (held, q) = (state.robot.grasped, state.robot.q);
        let g = hold_torque(wm, held, &q);
        let j = tool_jacobian(wm, held, &q);
        let v = j * nalgebra::SVector::<f64, 7>::from_column_slice(&state.robot.qd);
        let y = tool_in_world(wm, held, &q).translation.vector.y;
        let f = nalgebra::Vector6::new(
            3.0 - 30.0 * v[0],
            300.0 * (y0 - y) - 30.0 * v[1],
            -2.0 - 30.0 * v[2],
            -0.5 * v[3],
            -0.5 * v[4],
            -0.5 * v[5],
        );
        let jt = j.transpose() * f;
        core::array::from_fn(|i| g[i] + jt[i] - 0.5 * state.robot.qd[i])
    }

    /// State holds everything a tick needs: a run resumed from the decoded bytes of its State
    /// continues bit-identically (engagement, contact memory, skin, fingers, RNG positions).
    #[test]
    fn resumes_bit_exactly_from_decoded_state() {
        let at = Placement {
            gap_m: 0.0,
            axial_m: -0.05,
            angle_rad: core::f64::consts::FRAC_PI_2,
        };
        let mut sc = scene(&db_text(), URDF, "cucumber", HOME, at, 3).unwrap();
        let y0 = tool_in_world(&sc.world, sc.state.robot.grasped, &HOME)
            .translation
            .vector
            .y;
        for _ in 0..700 {
            let f = tick(
                &sc.world,
                &sc.model,
                &sc.state,
                &press(&sc.world, &sc.state, y0),
                true,
            );
            fold(&sc.model, &mut sc.state, f.events(), TICK_NS).unwrap();
        }
        assert!(sc.state.robot.blade_engaged);
        let bytes = sc.state.to_bytes();
        let mut resumed: State = lfd_core::codec::decode(&bytes).unwrap();
        let mut a = Vec::new();
        let mut b = Vec::new();
        for _ in 0..300 {
            let f = tick(
                &sc.world,
                &sc.model,
                &sc.state,
                &press(&sc.world, &sc.state, y0),
                true,
            );
            a.push(lfd_core::codec::encode(&f.clone().events()));
            fold(&sc.model, &mut sc.state, f.events(), TICK_NS).unwrap();
            let g = tick(
                &sc.world,
                &sc.model,
                &resumed,
                &press(&sc.world, &resumed, y0),
                true,
            );
            b.push(lfd_core::codec::encode(&g.clone().events()));
            fold(&sc.model, &mut resumed, g.events(), TICK_NS).unwrap();
        }
        assert_eq!(a, b);
        assert_eq!(sc.state.to_bytes(), resumed.to_bytes());
        assert!(
            sc.state.objects[sc.produce as usize]
                .individual
                .as_ref()
                .unwrap()
                .peeled_cells
                > 0
        );
    }
}
