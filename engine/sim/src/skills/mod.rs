//! The a-priori skills (paper §III-B, §IV-C; DESIGN §8): each skill is a control policy with a
//! sensor feedback error f and a goal condition. This module owns the per-tick control law
//! ([`command`]: the torque and the controller memory of one 1 kHz tick, as a `SkillCommanded`)
//! and the goal check ([`goal`]); both are pure functions of the State (the running
//! `SkillStarted`, the last `SkillCommanded` as controller memory, the robot's sensors) and the
//! immutable models. It must not step the world, draw randomness or decide about learning.
//!
//! **Positional skills** (approach, visual servoing, transport, retract, grasp, release, unscoop,
//! guarded move, and move to contact) follow eq. (1), `x_{t+1} = x_t + k1·(f + k2·ḟ)`, on the
//! commanded tool position x_t (f = goal − x_t, or the force error for move to contact; ḟ from the
//! low-passed f); the orientation goes to its target at a fixed rate. The pose is mapped to joints
//! by one damped-least-squares IK step per tick on the joint set-point q_d (posture towards home
//! and away from the joint limits in the null space), and executed by the joint tracking torque
//! `τ = M(q)·(Ω²·(q_d − q) + 2ζΩ·(q̇_d − q̇)) + g(q)` plus the joints' known viscous damping at
//! q̇_d (gravity and the s1 offload spring compensated exactly: the controller uses the arm model
//! with the hand and what it holds). Gross motions are joint-space minimum-jerk moves: the
//! approach first goes to an IK solution above its goal (solved from the home configuration),
//! the closing retract lifts the tool and then goes home, so every attempt starts from the same
//! posture and the local IK never winds the arm into its limits over many attempts.
//!
//! **Force skills** (move with contact, scoop) follow eq. (2), `τ = J(θ)ᵀF_d + K1·(f + K2·ḟ) +
//! g(q)` with f = θ(x_d) − θ(x) the joint error to the next point of the trajectory, ḟ from the
//! low-passed f, and K1 = JᵀKJ the joint gain of an isotropic stiffness K at the tool (so that a
//! tracking error across the stroke pushes nothing into the skin; a diagonal joint gain would)
//! plus a weak joint PD for the redundant direction. F_d is the target force along the inward
//! normal, corrected by the low-passed force error and damped along the normal; the set-point's
//! normal coordinate follows eq. (1) on the force error (an admittance: too little force,
//! deeper). The sliding resistance the database predicts (blade friction on F_d, plus G_c·w while
//! the blade is felt engaged) is fed forward along the stroke.
//! - *move to contact*: f = F_d − F_n with F_d = 0.5 N; the set-point descends along the normal
//!   at a speed proportional to f; the goal is the low-passed F_n ≥ F_d from the wrist F/T
//!   (payload weight and inertia removed), not the world's truth.
//! - *move with contact*: tracks the demonstrated relative trajectory Xᵢ re-anchored on the
//!   camera's view of the vegetable ([`plan`]) while regulating the normal force at the action's
//!   target force; it ends when the trajectory is done (the goal state is then checked with the
//!   camera: the attempt's credited visible gain), or fails on contact lost (200 ms without sensed
//!   contact), on gouged flesh seen by the camera, or on a timeout.
//! - *scoop*: the same law along the full 3-D Xᵢ with the action's force pressing down.
//!
//! Sensing: the F/T reading of the last tick minus the payload's weight and inertia (its
//! acceleration from the encoders over the last tick), rotated to the world; the normal from the
//! robot's belief of the vegetable (the camera anchor and the database radius) where the tool
//! is. Contact is sensed above 0.15 N (3σ of the sensor noise) and lost below 0.05 N; engagement
//! when the tool slides (≥ 2 cm/s) and the tangential force exceeds the blade friction μ·F_n by
//! half the class's cutting resistance G_c·w (both from the object database).
//!
//! Gains are estimates, chosen for the Baxter model at 1 kHz (each constant says why).

pub mod control;
pub mod plan;
pub mod scratch;

use std::sync::Arc;

use nalgebra::{UnitQuaternion, Vector3, Vector6};

use lfd_core::event::{
    AnchorEstimate, Gains, PolicyStep, SegmentClassified, SkillCommanded, SkillOutcome,
    SkillStarted,
};
use lfd_core::scenario::ObjectKind;
use lfd_core::types::{FailureReason, Joints, ObjectId, Skill, Vec3, DOF, NS_PER_S, TICK_NS};
use lfd_core::{Model, State};

use crate::world::sensors::payload_wrench_at_rest;
use crate::world::{
    inertia_hold_torque, tool_in_world, tool_pose_and_jacobian, ToolJacobian, WorldModel, DT_S,
    FINGER_MAX_RAD,
};
use control::{
    cartesian_stiffness_torque, clamp_norm, dls_step, force_torque, joint_tracking_accel, lowpass,
    orientation_error, point_velocity,
};
use plan::Stroke;
use scratch::{Scratch, StrokeKey};

/// Joint tracking bandwidth ω per joint (rad/s) and damping ratio ζ. Estimate: 40 rad/s (≈ 6 Hz)
/// on the shoulder and elbow tracks the slow skill trajectories within a millimetre while
/// ω·dt = 0.04 keeps the 1 kHz loop far from its stability limit; the wrist joints carry little
/// inertia (M scales the gains), so they would yield to a moment on the tool by degrees at the
/// same bandwidth — they run at 80 rad/s (ω·dt = 0.08). Critically damped.
pub const JOINT_OMEGA: [f64; DOF] = [40.0, 40.0, 40.0, 40.0, 80.0, 80.0, 80.0];
pub const JOINT_ZETA: f64 = 1.0;
/// Time constant of the low-pass on f before it is differentiated (s): 5 ms passes the 4 Hz
/// tracking loop with 7° of lag and removes the tick-to-tick quantisation of f.
pub const ERROR_FILTER_S: f64 = 0.005;
/// Time constant of the low-pass on the normal-force error (s): the F/T noise (σ = 0.05 N) drops
/// to ≈ 0.011 N, with 10 ms of lag on a force that changes over ≈ 100 ms.
pub const FORCE_FILTER_S: f64 = 0.01;
/// Eq. (1) gains of the reaching skills: k1 per tick (the set-point closes 0.4% of the remaining
/// error each millisecond: a 250 ms time constant), k2 in seconds.
pub const REACH_K1: f64 = 0.004;
pub const REACH_K2: f64 = 0.05;
/// Speed limit of a reaching set-point (m/s). Estimate: Baxter's comfortable Cartesian speed.
pub const REACH_MAX_SPEED_M_PER_S: f64 = 0.15;
/// Rate at which the IK closes the orientation error, per tick (the orientation target is not
/// filtered by eq. 1, so this sets its ≈ 330 ms time constant, as slow as the reaching set-point
/// so that the joint set-point rarely hits its speed limit).
pub const ORIENT_RATE_PER_TICK: f64 = 0.003;
/// Move to contact: set-point speed per newton of force error (m/s per N) and its cap (m/s).
/// At F_d = 0.5 N in free space the tool descends at 2 cm/s and slows as the force builds.
pub const CONTACT_SPEED_PER_N: f64 = 0.04;
pub const CONTACT_MAX_SPEED_M_PER_S: f64 = 0.02;
/// Eq. (1)'s k2 on the force error (s).
pub const CONTACT_K2_S: f64 = 0.02;
/// Iterations of the IK solve of an approach's transfer configuration.
pub const IK_ITERATIONS: u32 = 300;
/// The approach comes down onto its goal from this height above it once within this horizontal
/// distance (m).
pub const VIA_HEIGHT_M: f64 = 0.12;
pub const VIA_RADIUS_M: f64 = 0.01;
/// Stand-off of the approach above the strip's start (m), and the retract's lift (m).
pub const APPROACH_CLEARANCE_M: f64 = 0.02;
pub const RETRACT_M: f64 = 0.08;
/// The closing retract lifts the tool at least this far above the board's top before it goes
/// home in joint space (m); the home tool point itself is ≈ 0.10 m above it.
pub const SAFE_ABOVE_BOARD_M: f64 = 0.2;
/// Move to contact gives up after this much travel past the believed surface (m).
pub const CONTACT_OVERTRAVEL_M: f64 = 0.02;
/// Force loop: gain on the low-passed normal-force error added to F_d (N per N) and extra
/// damping along the normal (N·s/m). Estimates: the contact (≈ 10⁴ N/m at 1 N on a cucumber)
/// against the ≈ 2 kg at the tool resonates near 10 Hz; the stiffness K's own damping plus
/// 100 N·s/m keeps it well damped, and 0.3 keeps the 10 ms filter lag from destabilising the
/// loop; the admittance removes the remaining static error.
pub const FORCE_GAIN: f64 = 0.3;
pub const NORMAL_DAMPING_N_S_PER_M: f64 = 100.0;
/// Admittance of move with contact's normal set-point (m/s per N of force error). The joint PD
/// (≈ 3·10³ N/m at the tool) in series with the skin (≈ 10⁴ N/m at 1–3 N) turns it into a force
/// loop of ≈ 25 rad/s, below the PD's 40 rad/s and the 10 ms force filter.
pub const ADMITTANCE_M_PER_S_PER_N: f64 = 0.01;
/// Eq. (2)'s K1 for the force skills, as an isotropic stiffness at the tool: 3000 N/m and
/// 30 N·m/rad (estimates: about the joint PD's stiffness at 40 rad/s, made isotropic), damped
/// critically for ≈ 2 kg and 0.02 kg·m² at the tool; a weak joint PD (5 rad/s) holds the
/// redundant direction.
pub const CONTACT_K_LIN_N_PER_M: f64 = 3000.0;
pub const CONTACT_K_ROT_NM_PER_RAD: f64 = 30.0;
pub const CONTACT_M_LIN_KG: f64 = 2.0;
pub const CONTACT_I_ROT_KG_M2: f64 = 0.02;
pub const NULL_OMEGA: f64 = 5.0;
/// The normal set-point stays within this of the believed surface (m).
pub const MAX_INDENT_M: f64 = 0.01;
/// The tool slides (and its tangential force tells engagement) above this tangential speed (m/s):
/// slower, the tangential force is still building up against the skin.
pub const SLIDING_SPEED_M_PER_S: f64 = 0.02;
/// Time over which move with contact ramps the force from the contact force to the target (s).
pub const FORCE_RAMP_S: f64 = 0.2;
/// Sensed contact thresholds on the F/T normal force (N): on at 3σ of the noise, off at 1σ.
pub const CONTACT_ON_N: f64 = 0.15;
pub const CONTACT_OFF_N: f64 = 0.05;
/// Contact is lost after this many ticks without sensed contact (200 ms).
pub const CONTACT_LOSS_TICKS: u32 = 200;
/// Reaching goal tolerances: position (m), orientation (rad), speed (m/s).
pub const REACH_TOL_M: f64 = 0.005;
pub const ORIENT_TOL_RAD: f64 = 0.05;
pub const SETTLE_SPEED_M_PER_S: f64 = 0.02;
/// The end of a stroke must be within this of the trajectory's end (m).
pub const STROKE_END_TOL_M: f64 = 0.005;
/// How long after the demonstrated duration a trajectory may run late (s).
pub const TRAJECTORY_GRACE_S: f64 = 3.0;
/// The approach waits for this many camera frames in its anchor estimate (≈ 0.17 s).
pub const MIN_ANCHOR_FRAMES: u32 = 5;
/// Anti-windup: the set-point never leads the tool by more than this (m).
pub const MAX_LEAD_M: f64 = 0.02;
/// The joint set-point moves at most this fraction of the slowest joint's speed limit per tick.
pub const IK_SPEED_FRACTION: f64 = 0.8;
/// DLS damping λ, null-space posture gain (per tick) and joint-limit margin (rad).
pub const DLS_LAMBDA: f64 = 0.05;
pub const POSTURE_GAIN: f64 = 0.002;
pub const JOINT_LIMIT_MARGIN_RAD: f64 = 0.02;
/// Joint-limit avoidance in the posture task: within this of a limit (rad) the posture error
/// gains this many times the distance into the zone.
pub const LIMIT_ZONE_RAD: f64 = 0.3;
pub const LIMIT_REPULSION: f64 = 10.0;
/// Peak joint speed of a gross (joint-space) motion (rad/s), and its shortest duration (s).
/// Estimate: well under Baxter's 1.5 rad/s limits.
pub const TRANSFER_PEAK_RAD_PER_S: f64 = 0.8;
pub const MIN_TRANSFER_S: f64 = 0.5;
/// The closing retract is home when every joint is within this of the home configuration (rad)
/// and moves slower than this (rad/s).
pub const HOME_TOL_RAD: f64 = 0.02;
/// A guarded move stops at this sensed force (N).
pub const GUARD_FORCE_N: f64 = 1.0;

/// The gains a skill runs with (logged in `SkillStarted`).
pub fn gains(skill: Skill) -> Gains {
    match skill {
        Skill::MoveToContact => Gains {
            k1: CONTACT_SPEED_PER_N * DT_S,
            k2: CONTACT_K2_S,
            k_force: FORCE_GAIN,
            filter_tau_s: FORCE_FILTER_S,
        },
        // K1 as the tool stiffness (N/m) and K2 = its damping over its stiffness (s).
        s if s.is_force_based() => Gains {
            k1: CONTACT_K_LIN_N_PER_M,
            k2: 2.0 * (CONTACT_K_LIN_N_PER_M * CONTACT_M_LIN_KG).sqrt() / CONTACT_K_LIN_N_PER_M,
            k_force: FORCE_GAIN,
            filter_tau_s: ERROR_FILTER_S,
        },
        _ => Gains {
            k1: REACH_K1,
            k2: REACH_K2,
            k_force: 0.0,
            filter_tau_s: ERROR_FILTER_S,
        },
    }
}

/// Where the robot believes `object` is: the camera anchor estimate, else the last centroid the
/// camera saw, else the scene's placement (before the first camera frame).
pub fn believed_position(state: &State, object: ObjectId) -> Vec3 {
    if let Some(a) = state.exec.anchor.filter(|a| a.object == object) {
        return a.position_m;
    }
    let o = &state.objects[object as usize];
    o.seen_centroid_m.unwrap_or(o.position_m)
}

/// The anchor estimate after folding the newest camera frame (if one arrived since the last).
pub fn updated_anchor(state: &State, object: ObjectId) -> Option<AnchorEstimate> {
    let prev = state.exec.anchor.filter(|a| a.object == object);
    let seen = state.objects.get(object as usize)?.seen_centroid_m;
    let frames_now = state.exec.camera_frames;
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

/// Everything a skill's law reads, gathered from the State.
#[derive(Debug)]
pub struct Ctx<'a> {
    pub model: &'a Model,
    pub wm: &'a WorldModel,
    pub state: &'a State,
    pub scratch: &'a Scratch,
    pub started: &'a SkillStarted,
    pub step: &'a PolicyStep,
    pub held: Option<ObjectId>,
    /// The camera anchor of the skill's object after this tick's frame.
    pub anchor: Option<AnchorEstimate>,
    /// The attempt's stroke when the skill works on the policy's contact object.
    pub stroke: Option<Arc<Stroke>>,
    /// Seconds since the skill started (its commands so far).
    pub t_s: f64,
    /// The kinematics at the state's q, computed once per tick.
    pub kin: Kin,
}

/// The arm's kinematics at the state's q for what the hand holds: one forward-kinematics pass
/// serves the tool pose, the tool Jacobian, the hand pose and the F/T payload's Jacobian (the
/// same numbers, bit for bit, as the separate calls).
#[derive(Debug, Clone, Copy)]
pub struct Kin {
    /// The tool point's pose (hand orientation).
    pub tool: nalgebra::Isometry3<f64>,
    pub tool_jac: ToolJacobian,
    /// The hand (tip link) pose.
    pub hand: nalgebra::Isometry3<f64>,
    /// The Jacobian at the F/T payload's centre of mass.
    pub com_jac: ToolJacobian,
}

impl Kin {
    pub fn at(wm: &WorldModel, held: Option<ObjectId>, q: &Joints) -> Kin {
        let tip = wm.held_geometry(held).tip_in_hand_m;
        let com = wm.payload(held).com_in_hand_m;
        let (hand, [tool_jac, com_jac]) = wm.arm(held).tip_and_jacobians(q, [&tip, &com]);
        Kin {
            tool: hand * nalgebra::Translation3::from(tip),
            tool_jac,
            hand,
            com_jac,
        }
    }
}

/// The context of the running skill (None when no skill runs or the policy is missing).
pub fn context<'a>(
    model: &'a Model,
    wm: &'a WorldModel,
    scratch: &'a Scratch,
    state: &'a State,
) -> Option<Ctx<'a>> {
    let started = state.exec.skill.as_ref()?;
    let step = state
        .inference
        .policy
        .as_ref()?
        .steps
        .get(started.policy_step as usize)?;
    let object = started.object;
    let anchor = object.and_then(|o| updated_anchor(state, o));
    // In contact the geometry is frozen at the skill's start: every camera frame would move the
    // believed surface by the centroid noise (a set-point step the force loop feels as a kick).
    let frozen = matches!(
        started.skill,
        Skill::MoveToContact | Skill::MoveWithContact | Skill::Scoop
    );
    let stroke = if frozen {
        object.and_then(|o| {
            let a = AnchorEstimate {
                object: o,
                position_m: started.anchor_m,
                frames: 0,
                camera_frame: 0,
            };
            stroke_memo(scratch, model, wm, state, object, Some(&a))
        })
    } else {
        stroke_memo(scratch, model, wm, state, object, anchor.as_ref())
    };
    let held = state.robot.grasped;
    Some(Ctx {
        model,
        wm,
        state,
        scratch,
        started,
        step,
        held,
        anchor,
        stroke,
        t_s: state.exec.skill_ticks as f64 * DT_S,
        kin: Kin::at(wm, held, &state.robot.q),
    })
}

/// What [`plan::stroke`] needs for the attempt's stroke on `object`, and its memo key.
struct StrokeInputs<'s> {
    key: StrokeKey,
    object: ObjectId,
    seg: &'s SegmentClassified,
    position_m: Vec3,
    rate_hz: f64,
    strip: usize,
}

impl StrokeInputs<'_> {
    fn stroke(&self, wm: &WorldModel, state: &State) -> Option<Stroke> {
        plan::stroke(
            wm,
            state,
            self.object,
            &self.position_m,
            self.seg,
            self.rate_hz,
            self.strip,
        )
    }
}

fn stroke_inputs<'s>(
    model: &Model,
    state: &'s State,
    object: Option<ObjectId>,
    anchor: Option<&AnchorEstimate>,
) -> Option<StrokeInputs<'s>> {
    let (cstep, policy_obj) = plan::contact_step(model, state)?;
    let attempt = state.exec.attempt.as_ref()?;
    let cobj = slot_object(model, attempt.vegetable, Some(policy_obj))?;
    if object != Some(cobj) {
        return None;
    }
    let seg = plan::segment_of(state, cstep)?;
    let strip = plan::strip_index(model.spec.learning.credit, attempt.vegetable_attempt);
    let pos = anchor.map_or_else(|| believed_position(state, cobj), |a| a.position_m);
    let rate = if state.demo.rate_hz > 0.0 {
        state.demo.rate_hz
    } else {
        lfd_core::types::CAMERA_HZ as f64
    };
    let yaw = state.objects.get(cobj as usize).map_or(0.0, |o| o.yaw_rad);
    Some(StrokeInputs {
        key: StrokeKey {
            object: cobj,
            anchor_bits: pos.map(f64::to_bits),
            yaw_bits: yaw.to_bits(),
            contact_step: cstep,
            rate_bits: rate.to_bits(),
            strip: strip as u64,
        },
        object: cobj,
        seg,
        position_m: pos,
        rate_hz: rate,
        strip,
    })
}

/// The attempt's stroke on `object` (when it is the policy's contact object).
pub fn stroke_of(
    model: &Model,
    wm: &WorldModel,
    state: &State,
    object: Option<ObjectId>,
    anchor: Option<&AnchorEstimate>,
) -> Option<Stroke> {
    stroke_inputs(model, state, object, anchor)?.stroke(wm, state)
}

/// [`stroke_of`] through the run's memo.
fn stroke_memo(
    scratch: &Scratch,
    model: &Model,
    wm: &WorldModel,
    state: &State,
    object: Option<ObjectId>,
    anchor: Option<&AnchorEstimate>,
) -> Option<Arc<Stroke>> {
    let i = stroke_inputs(model, state, object, anchor)?;
    scratch.stroke(i.key, || i.stroke(wm, state))
}

/// The object a policy step acts on during an attempt on `vegetable`: the policy's task object
/// stands for whichever vegetable the attempt works on (the demonstration showed one cucumber;
/// the sequence brings others, each a scene object of its class).
pub fn slot_object(
    model: &Model,
    vegetable: ObjectId,
    step_object: Option<ObjectId>,
) -> Option<ObjectId> {
    step_object.map(|o| if o == model.task_object { vegetable } else { o })
}

/// The `SkillStarted` of policy step `policy_step` (or the appended retract after it) at the
/// current state; `target_force_n` is the attempt's action force for the contact skill.
#[allow(clippy::too_many_arguments)]
pub fn start(
    model: &Model,
    wm: &WorldModel,
    state: &State,
    policy_step: u32,
    skill: Skill,
    object: Option<ObjectId>,
    appended: bool,
    target_force_n: f64,
) -> SkillStarted {
    let held = state.robot.grasped;
    let tool = tool_in_world(wm, held, &state.robot.q);
    let start_tool_m: Vec3 = tool.translation.vector.into();
    let anchor_m = object.map_or(start_tool_m, |o| believed_position(state, o));
    let (seen, truth) = object.map_or((0.0, 0.0), |o| {
        let seen = state
            .objects
            .get(o as usize)
            .map_or(0.0, |x| x.seen_peeled_fraction);
        let truth =
            crate::world::visible_fractions(wm, state, o, &[]).map_or(0.0, |v| v.peeled_fraction());
        (seen, truth)
    });
    let force = match skill {
        Skill::MoveToContact => model.spec.execution.contact_force_n,
        Skill::MoveWithContact | Skill::Scoop => target_force_n,
        _ => 0.0,
    };
    let home = model.spec.execution.home_q;
    let transfer_q = match skill {
        Skill::Retract if appended => Some(home),
        Skill::Approach | Skill::VisualServoing => object.and_then(|o| {
            let anchor = updated_anchor(state, o);
            let k = stroke_of(model, wm, state, Some(o), anchor.as_ref())?;
            let goal = k.surface_at(k.s_start_m)
                + k.normal * APPROACH_CLEARANCE_M
                + Vector3::new(0.0, 0.0, VIA_HEIGHT_M);
            let rot = strip_orientation(model, wm, held, &k);
            let params = wm.arm(held).joint_params();
            let lower: Joints = core::array::from_fn(|i| params[i].lower + JOINT_LIMIT_MARGIN_RAD);
            let upper: Joints = core::array::from_fn(|i| params[i].upper - JOINT_LIMIT_MARGIN_RAD);
            let fk = |q: &Joints| tool_pose_and_jacobian(wm, held, q);
            let (q, _) = control::ik_solve(
                &fk,
                &home,
                &goal,
                &rot,
                &lower,
                &upper,
                &home,
                IK_ITERATIONS,
            );
            Some(q)
        }),
        _ => None,
    };
    SkillStarted {
        skill_index: state.exec.skills_started + 1,
        attempt: state.exec.attempt.as_ref().map_or(0, |a| a.attempt),
        policy_step,
        skill,
        object,
        target_force_n: force,
        gains: gains(skill),
        appended,
        anchor_m,
        start_tool_m,
        start_q: state.robot.q,
        transfer_q,
        seen_peeled_fraction: seen,
        true_peeled_fraction: truth,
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
pub fn payload_velocity(wm: &WorldModel, state: &State) -> Vector3<f64> {
    let held = state.robot.grasped;
    let com = wm.payload(held).com_in_hand_m;
    point_velocity(
        &wm.arm(held).jacobian(&state.robot.q, &com),
        &state.robot.qd,
    )
}

/// Reads the wrist F/T of the last tick against the outward normal `n`: the reading minus the
/// payload's weight and inertia `m·(g − a)`, with a the payload's acceleration over the last
/// tick from the encoders (`prev_payload_velocity`: the velocity the previous command saw; None
/// on a skill's first tick, then a = 0). Without the inertia term a force loop at 1 kHz feeds
/// its own set-point changes back through the sensor (1.26 kg · Δv/dt).
pub fn sense(
    wm: &WorldModel,
    state: &State,
    n: &Vector3<f64>,
    prev_payload_velocity: Option<Vector3<f64>>,
) -> Sensed {
    let held = state.robot.grasped;
    let com = wm.payload(held).com_in_hand_m;
    let (hand, jac) = wm.arm(held).tip_and_jacobian(&state.robot.q, &com);
    sense_at(
        wm,
        state,
        n,
        prev_payload_velocity,
        &hand,
        &point_velocity(&jac, &state.robot.qd),
    )
}

/// [`sense`] from the hand pose and the payload velocity ([`payload_velocity`]) at the state's
/// q, q̇, which the controller computes once per tick.
fn sense_at(
    wm: &WorldModel,
    state: &State,
    n: &Vector3<f64>,
    prev_payload_velocity: Option<Vector3<f64>>,
    hand: &nalgebra::Isometry3<f64>,
    payload_velocity_now: &Vector3<f64>,
) -> Sensed {
    let held = state.robot.grasped;
    let payload = wm.payload(held);
    let (tare_f, _) = payload_wrench_at_rest(payload, hand);
    let accel =
        prev_payload_velocity.map_or(Vector3::zeros(), |v0| (payload_velocity_now - v0) / DT_S);
    let f_s = Vector3::from(state.robot.wrench_force_n) - tare_f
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

/// The law a skill applies this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Law {
    /// Eq. (1) towards `goal` with orientation `orient`.
    Reach {
        goal: Vector3<f64>,
        orient: UnitQuaternion<f64>,
    },
    /// Eq. (1) on the force error along −n, plus eq. (2)'s feed-forward force.
    Descend {
        normal: Vector3<f64>,
        orient: UnitQuaternion<f64>,
        force_n: f64,
    },
    /// Eq. (2): the tangential target `point`, the force along −n.
    /// `drive` is the stroke's unit direction while the trajectory still moves (zero after): the
    /// expected sliding resistance is fed forward along it.
    Contact {
        point: Vector3<f64>,
        normal: Vector3<f64>,
        orient: UnitQuaternion<f64>,
        force_n: f64,
        free_normal: bool,
        drive: Vector3<f64>,
    },
    /// A gross motion: the joint set-point moves from `from` to `to` on a minimum-jerk profile
    /// (`t_s` into it, `duration_s` long), no IK (the approach's transfer to an IK solution above
    /// its goal, the closing retract's way home: every attempt starts from the same posture).
    Joint {
        from: Joints,
        to: Joints,
        t_s: f64,
        duration_s: f64,
    },
}

/// The generic relative trajectory of a segment: Xᵢ smoothed, re-anchored at `anchor`, at time t.
fn relative_point(
    state: &State,
    policy_step: u32,
    anchor: &Vec3,
    t_s: f64,
) -> Option<(Vector3<f64>, u32, f64)> {
    let seg = plan::segment_of(state, policy_step)?;
    let xs = &seg.relative_trajectory_m;
    if xs.is_empty() {
        return None;
    }
    let rate = if state.demo.rate_hz > 0.0 {
        state.demo.rate_hz
    } else {
        30.0
    };
    let smooth: Vec<Vec3> = {
        let cols: Vec<Vec<f64>> = (0..3)
            .map(|k| {
                plan::moving_average(
                    &xs.iter().map(|x| x[k]).collect::<Vec<_>>(),
                    plan::SMOOTH_HALF_WINDOW,
                )
            })
            .collect();
        (0..xs.len())
            .map(|i| [cols[0][i], cols[1][i], cols[2][i]])
            .collect()
    };
    let duration = (xs.len() - 1) as f64 / rate;
    let x = (t_s * rate).clamp(0.0, (xs.len() - 1) as f64);
    let i = (x.floor() as usize).min(xs.len().saturating_sub(2));
    let f = if xs.len() > 1 { x - i as f64 } else { 0.0 };
    let a = Vector3::from(smooth[i]);
    let b = Vector3::from(smooth[(i + 1).min(xs.len() - 1)]);
    Some((
        Vector3::from(*anchor) + a * (1.0 - f) + b * f,
        x.floor() as u32,
        duration,
    ))
}

/// The end point of the segment's relative trajectory, re-anchored.
fn relative_end(state: &State, policy_step: u32, anchor: &Vec3) -> Option<Vector3<f64>> {
    relative_point(state, policy_step, anchor, f64::INFINITY).map(|(p, _, _)| p)
}

fn object_anchor(ctx: &Ctx<'_>) -> Vec3 {
    if matches!(
        ctx.started.skill,
        Skill::MoveToContact | Skill::MoveWithContact | Skill::Scoop
    ) {
        return ctx.started.anchor_m;
    }
    ctx.anchor
        .map_or_else(|| ctx.started.anchor_m, |a| a.position_m)
}

/// The law of the running skill this tick, and the waypoint it tracks.
/// The phase memory of a skill: which phase, since when, from where.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Phase {
    pub phase: u8,
    pub start_tick: u32,
    pub start_q: Joints,
}

/// Duration of a minimum-jerk joint move (s): the largest joint displacement at
/// [`TRANSFER_PEAK_RAD_PER_S`] peak speed, at least [`MIN_TRANSFER_S`].
pub fn transfer_duration(from: &Joints, to: &Joints) -> f64 {
    let d = from
        .iter()
        .zip(to)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    (plan::MIN_JERK_PEAK_SLOPE * d / TRANSFER_PEAK_RAD_PER_S).max(MIN_TRANSFER_S)
}

fn joint_law(ph: &Phase, to: &Joints, now_tick: u32) -> Law {
    let t_s = now_tick.saturating_sub(ph.start_tick) as f64 * DT_S;
    Law::Joint {
        from: ph.start_q,
        to: *to,
        t_s,
        duration_s: transfer_duration(&ph.start_q, to),
    }
}

/// The skill's phase this tick, from the last command's and the transitions it meets.
fn phase_now(ctx: &Ctx<'_>, tool: &nalgebra::Isometry3<f64>) -> Phase {
    let s = ctx.started;
    let Some(prev) = ctx.state.exec.last_command.as_ref() else {
        return Phase {
            phase: 0,
            start_tick: 0,
            start_q: s.start_q,
        };
    };
    let ph = Phase {
        phase: prev.phase,
        start_tick: prev.phase_start_tick,
        start_q: prev.phase_start_q,
    };
    let now = ctx.state.exec.skill_ticks;
    let next = |ph: Phase| Phase {
        phase: ph.phase + 1,
        start_tick: now,
        start_q: prev.desired_q,
    };
    match (s.skill, ph.phase, s.transfer_q) {
        (Skill::Approach | Skill::VisualServoing, 0, Some(to)) => {
            let t = (now - ph.start_tick) as f64 * DT_S;
            if t >= transfer_duration(&ph.start_q, &to) {
                next(ph)
            } else {
                ph
            }
        }
        (Skill::Retract, 0, Some(_)) => {
            let n = ctx.stroke.as_ref().map_or(Vector3::z(), |k| k.normal);
            let lift = retract_goal(ctx, &n);
            if (lift - tool.translation.vector).norm() < 2.0 * REACH_TOL_M {
                next(ph)
            } else {
                ph
            }
        }
        _ => ph,
    }
}

/// The orientation of the tool on a strip: swung from the home pose's tool orientation (not
/// from the skill's start: every attempt meets the strip with the same wrist roll, instead of
/// inheriting, and accumulating, the roll of whatever came before), leaning back from the
/// normal.
pub fn strip_orientation(
    model: &Model,
    wm: &WorldModel,
    held: Option<ObjectId>,
    k: &Stroke,
) -> UnitQuaternion<f64> {
    let home_orient = tool_in_world(wm, held, &model.spec.execution.home_q).rotation;
    strip_orientation_from(wm, held, &home_orient, k)
}

/// [`strip_orientation`] from the home pose's tool orientation.
fn strip_orientation_from(
    wm: &WorldModel,
    held: Option<ObjectId>,
    home_orient: &UnitQuaternion<f64>,
    k: &Stroke,
) -> UnitQuaternion<f64> {
    let shoulder = wm.arm(held).joint_origin(0).translation.vector;
    let mid = k.surface_at(0.5 * (k.s_start_m + k.s_end_m));
    surface_orientation(home_orient, &tool_axis(&k.normal, &mid, &shoulder))
}

fn law(ctx: &Ctx<'_>, tool: &nalgebra::Isometry3<f64>, ph: &Phase) -> (Law, u32) {
    let start_orient = start_orientation(ctx);
    let home_q = &ctx.model.spec.execution.home_q;
    let home_orient = ctx
        .scratch
        .tool_pose(ctx.held, home_q, || tool_in_world(ctx.wm, ctx.held, home_q))
        .rotation;
    let on_strip = |k: &Stroke| strip_orientation_from(ctx.wm, ctx.held, &home_orient, k);
    let start = Vector3::from(ctx.started.start_tool_m);
    let anchor = object_anchor(ctx);
    let up = Vector3::z();
    let s = ctx.started;
    match (s.skill, &ctx.stroke) {
        (Skill::Retract, st) => match (ph.phase, s.transfer_q) {
            (1, Some(to)) => (joint_law(ph, &to, ctx.state.exec.skill_ticks), 0),
            _ => {
                let n = st.as_ref().map_or(up, |k| k.normal);
                (
                    Law::Reach {
                        goal: retract_goal(ctx, &n),
                        orient: start_orient,
                    },
                    0,
                )
            }
        },
        (Skill::Approach | Skill::VisualServoing, _) if ph.phase == 0 && s.transfer_q.is_some() => {
            let to = s.transfer_q.unwrap_or(s.start_q);
            (joint_law(ph, &to, ctx.state.exec.skill_ticks), 0)
        }
        (Skill::Approach | Skill::VisualServoing | Skill::GuardedMove, Some(k)) => {
            let goal = k.surface_at(k.s_start_m) + k.normal * APPROACH_CLEARANCE_M;
            (
                Law::Reach {
                    goal: via_above(ctx, &goal),
                    orient: on_strip(k),
                },
                0,
            )
        }
        (Skill::MoveToContact, Some(k)) => (
            Law::Descend {
                normal: k.normal,
                orient: on_strip(k),
                force_n: s.target_force_n,
            },
            0,
        ),
        (Skill::MoveWithContact, Some(k)) => {
            let sx = k.axial_at(ctx.t_s);
            let ramp = (ctx.t_s / FORCE_RAMP_S).clamp(0.0, 1.0);
            let f0 = ctx
                .model
                .spec
                .execution
                .contact_force_n
                .min(s.target_force_n);
            let force_n = f0 + (s.target_force_n - f0) * ramp;
            let orient = on_strip(k);
            // The feed-forward of the sliding resistance follows the set-point's speed (full at
            // the stroke's mean speed), so it fades out with the trajectory instead of stopping.
            let span = (k.s_end_m - k.s_start_m).abs();
            let v_s = (k.axial_at(ctx.t_s + DT_S) - sx).abs() / DT_S;
            let scale = if span > 0.0 {
                (v_s * k.duration_s / span).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let drive = k.capsule.axis * ((k.s_end_m - k.s_start_m).signum() * scale);
            (
                Law::Contact {
                    point: k.surface_at(sx),
                    normal: k.normal,
                    orient,
                    force_n,
                    free_normal: true,
                    drive,
                },
                k.waypoint_at(ctx.t_s),
            )
        }
        (Skill::MoveToContact, None) => (
            Law::Descend {
                normal: up,
                orient: start_orient,
                force_n: s.target_force_n,
            },
            0,
        ),
        (Skill::MoveWithContact | Skill::Scoop, None) => {
            let (p, wp, _) = relative_point(ctx.state, s.policy_step, &anchor, ctx.t_s)
                .unwrap_or((tool.translation.vector, 0, 0.0));
            (
                Law::Contact {
                    point: p,
                    normal: up,
                    orient: start_orient,
                    force_n: s.target_force_n,
                    free_normal: s.skill == Skill::MoveWithContact,
                    drive: Vector3::zeros(),
                },
                wp,
            )
        }
        (Skill::Unscoop, _) => {
            let (p, wp, _) = relative_point(ctx.state, s.policy_step, &anchor, ctx.t_s)
                .unwrap_or((start, 0, 0.0));
            (
                Law::Reach {
                    goal: p,
                    orient: start_orient,
                },
                wp,
            )
        }
        (Skill::Transport, _) => {
            let goal = transport_goal(ctx).unwrap_or(start);
            (
                Law::Reach {
                    goal,
                    orient: start_orient,
                },
                0,
            )
        }
        (Skill::Grasp | Skill::Release, _) => (
            Law::Reach {
                goal: start,
                orient: start_orient,
            },
            0,
        ),
        (Skill::Approach | Skill::VisualServoing | Skill::GuardedMove | Skill::Scoop, _) => {
            let goal = if s.object.is_some() {
                relative_end(ctx.state, s.policy_step, &anchor).unwrap_or(Vector3::from(anchor))
            } else {
                start
            };
            (
                Law::Reach {
                    goal,
                    orient: start_orient,
                },
                0,
            )
        }
    }
}

/// Where a reaching set-point aims on its way to `goal`: while the set-point is more than
/// [`VIA_RADIUS_M`] from the goal horizontally, a point [`VIA_HEIGHT_M`] above the goal (and not
/// below the set-point's own height), so that the tool comes down onto a vegetable from above
/// instead of sweeping through it, the board or the neighbouring produce.
fn via_above(ctx: &Ctx<'_>, goal: &Vector3<f64>) -> Vector3<f64> {
    let x_t = ctx
        .state
        .exec
        .last_command
        .as_ref()
        .map_or(Vector3::from(ctx.started.start_tool_m), |c| {
            Vector3::from(c.desired_tool_in_world_m)
        });
    let d = x_t - goal;
    if (d.x * d.x + d.y * d.y).sqrt() <= VIA_RADIUS_M {
        return *goal;
    }
    Vector3::new(goal.x, goal.y, (goal.z + VIA_HEIGHT_M).max(x_t.z))
}

/// Where a retract lifts the tool: [`RETRACT_M`] out along the surface normal; the closing
/// retract (appended) goes on up to [`SAFE_ABOVE_BOARD_M`] above the cutting board's top, so
/// that its joint-space way home cannot dip into the board or the produce beside it.
fn retract_goal(ctx: &Ctx<'_>, n: &Vector3<f64>) -> Vector3<f64> {
    let mut g = Vector3::from(ctx.started.start_tool_m) + n * RETRACT_M;
    if ctx.started.appended {
        if let Some(b) = &ctx.wm.board {
            g.z = g.z.max(b.top_z_m + SAFE_ABOVE_BOARD_M);
        }
    }
    g
}

/// The orientation the skill holds when it has no surface to orient to: the tool's at the start.
fn start_orientation(ctx: &Ctx<'_>) -> UnitQuaternion<f64> {
    let q = &ctx.started.start_q;
    ctx.scratch
        .tool_pose(ctx.held, q, || tool_in_world(ctx.wm, ctx.held, q))
        .rotation
}

/// How far the tool leans off the surface normal, tip away from the shoulder (rad). Zero: the
/// Baxter reaches every strip of the scenes with the tool along the normal from the home
/// posture, while a 30° lean folds the elbow into its limit (e1 ≤ 2.618) for the vegetables
/// near the robot (checked by IK for each scene object). The blade model does not depend on it.
pub const TOOL_LEAN_RAD: f64 = 0.0;

/// The tool axis for a surface of outward normal `n` at `p`: into the surface, leaning by
/// [`TOOL_LEAN_RAD`] so that the tip points away from `shoulder` (the handle towards the robot).
pub fn tool_axis(n: &Vector3<f64>, p: &Vector3<f64>, shoulder: &Vector3<f64>) -> Vector3<f64> {
    let away = p - shoulder;
    let l = away - n * away.dot(n);
    match l.try_normalize(1e-9) {
        Some(l) => (-n * libm::cos(TOOL_LEAN_RAD) + l * libm::sin(TOOL_LEAN_RAD)).normalize(),
        None => -n,
    }
}

/// The orientation that turns the tool's z axis onto `axis` with the least rotation from `from`
/// (the roll about the tool axis is kept: the blade cuts the same strip whichever way it is
/// rolled, and keeping the wrist's roll keeps the arm away from its joint limits).
pub fn surface_orientation(from: &UnitQuaternion<f64>, axis: &Vector3<f64>) -> UnitQuaternion<f64> {
    let z = from * Vector3::z();
    let swing = UnitQuaternion::rotation_between(&z, axis).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&(from * Vector3::x_axis()), core::f64::consts::PI)
    });
    swing * from
}

/// Transport's goal: where the demonstrator's hand ended the segment, re-anchored by how far the
/// robot's camera sees the nearest other object from where the demonstration saw it.
fn transport_goal(ctx: &Ctx<'_>) -> Option<Vector3<f64>> {
    let seg = plan::segment_of(ctx.state, ctx.started.policy_step)?;
    let frame = ctx.state.demo.frames.get(seg.frame_end as usize)?;
    let hand = frame.joints.iter().find(|j| j.joint == 11)?.position_m;
    let hand = Vector3::from(hand);
    let held = ctx.held;
    let nearest = frame
        .objects
        .iter()
        .filter(|d| Some(d.object) != held && Some(d.object) != ctx.started.object)
        .min_by(|a, b| {
            (Vector3::from(a.centroid_m) - hand)
                .norm()
                .total_cmp(&(Vector3::from(b.centroid_m) - hand).norm())
        })?;
    let robot_sees = ctx
        .state
        .objects
        .get(nearest.object as usize)?
        .seen_centroid_m?;
    Some(hand + (Vector3::from(robot_sees) - Vector3::from(nearest.centroid_m)))
}

/// One tick of the running skill's controller. None when no skill runs.
pub fn command(
    model: &Model,
    wm: &WorldModel,
    scratch: &Scratch,
    state: &State,
) -> Option<SkillCommanded> {
    let ctx = context(model, wm, scratch, state)?;
    Some(command_in(&ctx))
}

/// One damped-least-squares step of the joint set-point `qd_prev` towards the tool pose
/// (`x_next`, `orient`), with the posture task (home, and away from joint limits) in the null
/// space and the step bounded by the slowest joint's velocity limit.
fn dls_towards(
    ctx: &Ctx<'_>,
    qd_prev: &Joints,
    x_next: &Vector3<f64>,
    orient: &UnitQuaternion<f64>,
) -> Joints {
    let (wm, held) = (ctx.wm, ctx.held);
    let (tool_d, jac_d) = tool_pose_and_jacobian(wm, held, qd_prev);
    let pos_err = x_next - tool_d.translation.vector;
    let rot_err = orientation_error(orient, &tool_d.rotation) * ORIENT_RATE_PER_TICK;
    let e6 = Vector6::new(
        pos_err.x, pos_err.y, pos_err.z, rot_err.x, rot_err.y, rot_err.z,
    );
    let home = ctx.model.spec.execution.home_q;
    let params = wm.arm(held).joint_params();
    // Posture in the null space: towards home, and away from a joint limit inside the last
    // LIMIT_ZONE_RAD (the task may still need the joint there; the null space only helps).
    let posture: Joints = core::array::from_fn(|i| {
        let (lo, hi) = (params[i].lower, params[i].upper);
        let push = (LIMIT_ZONE_RAD - (qd_prev[i] - lo)).max(0.0)
            - (LIMIT_ZONE_RAD - (hi - qd_prev[i])).max(0.0);
        home[i] - qd_prev[i] + LIMIT_REPULSION * push
    });
    let max_step = params
        .iter()
        .map(|j| j.velocity)
        .fold(f64::INFINITY, f64::min)
        .min(4.0)
        * IK_SPEED_FRACTION
        * DT_S;
    dls_step(&jac_d, &e6, DLS_LAMBDA, &posture, POSTURE_GAIN, max_step)
}

fn command_in(ctx: &Ctx<'_>) -> SkillCommanded {
    let (wm, state) = (ctx.wm, ctx.state);
    let held = ctx.held;
    let q = state.robot.q;
    let qd = state.robot.qd;
    let prev = state.exec.last_command.as_ref();
    let Kin {
        tool,
        tool_jac: jac,
        hand: hand_now,
        com_jac: jac_com,
    } = ctx.kin;
    let p = tool.translation.vector;
    // The F/T payload's velocity at (q, q̇), once per tick (sensing and the command's
    // `payload_velocity_m_per_s` use the same numbers).
    let payload_v = point_velocity(&jac_com, &qd);
    let ph = phase_now(ctx, &tool);
    let (law, waypoint) = law(ctx, &tool, &ph);

    // Sensing against the normal of the law (the vegetable's) or up.
    // The normal of the believed surface where the tool is (the strip's nominal normal tilts
    // away from it as the blade slides on the curved skin, and would mix friction into F_n).
    let n_sense = match (&ctx.stroke, law) {
        (Some(k), _) => plan::normal_at(&k.capsule, k.object, &p),
        (None, Law::Descend { normal, .. } | Law::Contact { normal, .. }) => normal,
        (None, Law::Reach { .. } | Law::Joint { .. }) => Vector3::z(),
    };
    let sensed = sense_at(
        wm,
        state,
        &n_sense,
        prev.map(|c| Vector3::from(c.payload_velocity_m_per_s)),
        &hand_now,
        &payload_v,
    );
    let was_contact = prev.is_some_and(|c| c.sensed_contact);
    let contact = if was_contact {
        sensed.normal_n > CONTACT_OFF_N
    } else {
        sensed.normal_n > CONTACT_ON_N
    };
    let cutting = ctx
        .stroke
        .as_ref()
        .and_then(|k| wm.produce(k.object))
        .map(|pm| (pm.contact.blade_friction, pm.cutting_resistance_n));
    let engaged = contact
        && cutting
            .is_some_and(|(mu, gw)| sensed.tangential_n - mu * sensed.normal_n.max(0.0) > 0.5 * gw);
    let ever_contact = prev.is_some_and(|c| c.sensed_contact || c.no_contact_ticks > 0);
    let no_contact_ticks = if contact {
        0
    } else if ever_contact {
        prev.map_or(0, |c| c.no_contact_ticks) + 1
    } else {
        0
    };
    let v_tool = point_velocity(&jac, &qd);
    let sliding = (v_tool - n_sense * v_tool.dot(&n_sense)).norm() > SLIDING_SPEED_M_PER_S;

    // Eq. (1)/(2) set-point and errors.
    let x_prev = prev.map_or(Vector3::from(ctx.started.start_tool_m), |c| {
        Vector3::from(c.desired_tool_in_world_m)
    });
    let f_prev_filt = prev.map_or([0.0; DOF], |c| c.error_filtered);
    let fe_prev = prev.map_or(0.0, |c| c.force_error_filtered_n);
    let g = ctx.started.gains;
    let mut error = [0.0; DOF];
    let mut force_err_filt = fe_prev;
    let mut desired_force_n = 0.0;
    let (x_next, orient) = match law {
        Law::Reach { goal, orient } => {
            let f = goal - x_prev;
            let ff = Vector3::new(
                lowpass(f_prev_filt[0], f.x, DT_S, g.filter_tau_s),
                lowpass(f_prev_filt[1], f.y, DT_S, g.filter_tau_s),
                lowpass(f_prev_filt[2], f.z, DT_S, g.filter_tau_s),
            );
            let fdot = (ff - Vector3::new(f_prev_filt[0], f_prev_filt[1], f_prev_filt[2])) / DT_S;
            let step = clamp_norm((f + fdot * g.k2) * g.k1, REACH_MAX_SPEED_M_PER_S * DT_S);
            error[..3].copy_from_slice(f.as_slice());
            let x = x_prev + step;
            (x, orient)
        }
        Law::Descend {
            normal,
            orient,
            force_n,
        } => {
            // f = F_d − F_n (positive: push on); the set-point moves along −n. The filter starts
            // from "no contact yet" (f = F_d), so a single noisy reading cannot end the skill.
            let fe_prev = if prev.is_none() { force_n } else { fe_prev };
            let f = force_n - sensed.normal_n;
            force_err_filt = lowpass(fe_prev, f, DT_S, FORCE_FILTER_S);
            let fdot = (force_err_filt - fe_prev) / DT_S;
            let v = (CONTACT_SPEED_PER_N * (force_err_filt + CONTACT_K2_S * fdot))
                .clamp(-CONTACT_MAX_SPEED_M_PER_S, CONTACT_MAX_SPEED_M_PER_S);
            error[0] = f;
            desired_force_n = force_n;
            (x_prev - normal * (v * DT_S), orient)
        }
        Law::Contact {
            point,
            normal,
            orient,
            force_n,
            free_normal,
            ..
        } => {
            let f = force_n - sensed.normal_n;
            force_err_filt = lowpass(fe_prev, f, DT_S, FORCE_FILTER_S);
            desired_force_n = force_n;
            // Along the normal the set-point moves by eq. (1) on the force error (an admittance:
            // too little force, deeper), so the joint PD keeps its stiffness there and the
            // position the force needs is found without a model of the vegetable's stiffness.
            let x = if free_normal {
                let h_prev = (x_prev - point).dot(&normal);
                let dh = (ADMITTANCE_M_PER_S_PER_N * force_err_filt)
                    .clamp(-CONTACT_MAX_SPEED_M_PER_S, CONTACT_MAX_SPEED_M_PER_S)
                    * DT_S;
                point + normal * (h_prev - dh).clamp(-MAX_INDENT_M, MAX_INDENT_M)
            } else {
                point
            };
            (x, orient)
        }
        Law::Joint { .. } => (p, tool.rotation),
    };
    let x_next = p + clamp_norm(x_next - p, MAX_LEAD_M);

    // One step on the joint set-point: the min-jerk profile of a joint transfer, or one DLS
    // step towards x_next (the set-point's kinematics are only needed for the latter).
    let qd_prev = prev.map_or(q, |c| c.desired_q);
    let params = wm.arm(held).joint_params();
    let dq = if let Law::Joint {
        from,
        to,
        t_s,
        duration_s,
    } = law
    {
        let u = plan::min_jerk(if duration_s > 0.0 {
            (t_s + DT_S) / duration_s
        } else {
            1.0
        });
        core::array::from_fn(|i| from[i] + (to[i] - from[i]) * u - qd_prev[i])
    } else {
        dls_towards(ctx, &qd_prev, &x_next, &orient)
    };
    let desired_q: Joints = core::array::from_fn(|i| {
        let v = qd_prev[i] + dq[i];
        v.clamp(
            params[i].lower + JOINT_LIMIT_MARGIN_RAD,
            params[i].upper - JOINT_LIMIT_MARGIN_RAD,
        )
    });

    // Torque.
    let tracking = |e: &Joints, e_dot: &Joints, omega: &Joints| {
        inertia_hold_torque(
            wm,
            held,
            &q,
            &joint_tracking_accel(e, e_dot, omega, JOINT_ZETA),
        )
    };
    let e_q: Joints = core::array::from_fn(|i| desired_q[i] - q[i]);
    // Eq. (2) for the contact laws; move to contact is eq. (1) on the force error (its set-point
    // moves; no force is fed forward, so the contact force is the one the descent builds).
    let (tau, error_filtered) = if let Law::Contact { drive, .. } = law {
        let n = n_sense;
        // Eq. (2): f = θ(x_d) − θ(x), ḟ from the low-passed f.
        let ff: Joints =
            core::array::from_fn(|i| lowpass(f_prev_filt[i], e_q[i], DT_S, ERROR_FILTER_S));
        let fdot: Joints = core::array::from_fn(|i| (ff[i] - f_prev_filt[i]) / DT_S);
        let fdot = if prev.is_none() { [0.0; DOF] } else { fdot };
        // K1 = JᵀKJ (isotropic at the tool) plus a weak joint PD for the redundant direction;
        // the joints' viscous damping at the set-point velocity is fed forward: uncompensated,
        // its reaction at the tool has a normal component the force loop would have to absorb.
        let cart = cartesian_stiffness_torque(
            &jac,
            &e_q,
            &fdot,
            CONTACT_K_LIN_N_PER_M,
            CONTACT_K_ROT_NM_PER_RAD,
            CONTACT_M_LIN_KG,
            CONTACT_I_ROT_KG_M2,
        );
        let null = tracking(&e_q, &fdot, &[NULL_OMEGA; DOF]);
        let mut t: Joints = core::array::from_fn(|i| {
            cart[i] + null[i] + params[i].damping * (desired_q[i] - qd_prev[i]) / DT_S
        });
        let v = v_tool;
        let push = desired_force_n + g.k_force * force_err_filt;
        // The sliding resistance the database predicts — blade friction on the commanded
        // force, plus the cutting resistance G_c·w while the blade was sensed engaged — is fed
        // forward along the stroke, so the position loop does not have to build it up as lag
        // (which it releases as a jump when the blade lets go).
        let (mu, gw) = cutting.unwrap_or((0.0, 0.0));
        let was_engaged = prev.is_some_and(|c| c.sensed_engaged);
        let resist = mu * desired_force_n.max(0.0) + if was_engaged { gw } else { 0.0 };
        let f_cart = -n * push - n * (NORMAL_DAMPING_N_S_PER_M * v.dot(&n)) + drive * resist;
        let tf = force_torque(&jac, &f_cart);
        for i in 0..DOF {
            t[i] += tf[i];
        }
        error.copy_from_slice(&e_q);
        (t, ff)
    } else {
        let qdot_d: Joints = core::array::from_fn(|i| (desired_q[i] - qd_prev[i]) / DT_S);
        let e_dot: Joints = core::array::from_fn(|i| qdot_d[i] - qd[i]);
        let mut t = tracking(&e_q, &e_dot, &JOINT_OMEGA);
        // The joints' own viscous damping (known from the arm model) is fed forward at the
        // set-point velocity: on the light wrist joints it would otherwise dominate the PD.
        for i in 0..DOF {
            t[i] += params[i].damping * qdot_d[i];
        }
        let ff: Joints =
            core::array::from_fn(|i| lowpass(f_prev_filt[i], error[i], DT_S, g.filter_tau_s));
        (t, ff)
    };
    let hand_closed = match ctx.started.skill {
        Skill::Grasp => true,
        Skill::Release => false,
        _ => held.is_some(),
    };
    SkillCommanded {
        tau_nm: tau,
        desired_tool_in_world_m: x_next.into(),
        desired_force_n,
        error,
        error_filtered,
        force_error_filtered_n: force_err_filt,
        waypoint,
        phase: ph.phase,
        phase_start_tick: ph.start_tick,
        phase_start_q: ph.start_q,
        desired_q,
        hand_closed,
        measured_normal_force_n: sensed.normal_n,
        measured_tangential_force_n: sensed.tangential_n,
        sensed_contact: contact,
        sensed_engaged: engaged,
        payload_velocity_m_per_s: payload_v.into(),
        sliding,
        steady: ctx.started.skill == Skill::MoveWithContact
            && ctx.t_s >= FORCE_RAMP_S
            && ctx.stroke.as_ref().is_none_or(|k| ctx.t_s < k.duration_s),
        no_contact_ticks,
        anchor: ctx.anchor,
    }
}

/// The goal condition of the running skill: Some(outcome) when it ends now.
pub fn goal(
    model: &Model,
    wm: &WorldModel,
    scratch: &Scratch,
    state: &State,
) -> Option<SkillOutcome> {
    let ctx = context(model, wm, scratch, state)?;
    goal_in(&ctx)
}

/// One tick of the running skill: [`goal`] and, when the skill goes on, [`command`], from one
/// context (calling the two builds the context, and the stroke plan in it, twice per tick).
/// The same outcome and command, bit for bit, as `goal` then `command`; None when no skill runs.
// Returned once per tick and matched at once: boxing the command would allocate every tick.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum SkillTick {
    /// The goal condition holds (or the skill failed): the skill ends now.
    Ended(SkillOutcome),
    /// The skill goes on with this command.
    Command(SkillCommanded),
}

/// See [`SkillTick`].
pub fn goal_or_command(
    model: &Model,
    wm: &WorldModel,
    scratch: &Scratch,
    state: &State,
) -> Option<SkillTick> {
    let ctx = context(model, wm, scratch, state)?;
    Some(match goal_in(&ctx) {
        Some(outcome) => SkillTick::Ended(outcome),
        None => SkillTick::Command(command_in(&ctx)),
    })
}

fn reached(
    ctx: &Ctx<'_>,
    goal: &Vector3<f64>,
    orient: &UnitQuaternion<f64>,
    last: &SkillCommanded,
) -> bool {
    let (tool, jac) = (ctx.kin.tool, ctx.kin.tool_jac);
    let v = point_velocity(&jac, &ctx.state.robot.qd);
    (goal - tool.translation.vector).norm() < REACH_TOL_M
        && (goal - Vector3::from(last.desired_tool_in_world_m)).norm() < 0.2 * REACH_TOL_M
        && orientation_error(orient, &tool.rotation).norm() < ORIENT_TOL_RAD
        && v.norm() < SETTLE_SPEED_M_PER_S
}

fn goal_in(ctx: &Ctx<'_>) -> Option<SkillOutcome> {
    let (model, state) = (ctx.model, ctx.state);
    let fail = |r| Some(SkillOutcome::Failed(r));
    let exec = &model.spec.execution;
    let timeout_ticks = (exec.skill_timeout_s * 1000.0).round() as u32;
    let max_time_ns = (exec.max_sim_time_s * NS_PER_S as f64) as u64;
    if state.sim_time_ns + TICK_NS > max_time_ns || state.exec.skill_ticks >= timeout_ticks {
        return fail(FailureReason::TrajectoryFailed);
    }
    let last = state.exec.last_command.as_ref()?;
    let tool = ctx.kin.tool;
    let ph = Phase {
        phase: last.phase,
        start_tick: last.phase_start_tick,
        start_q: last.phase_start_q,
    };
    let (law, _) = law(ctx, &tool, &ph);
    let s = ctx.started;
    match s.skill {
        Skill::Grasp => {
            if let Some(o) = s.object {
                if state.robot.grasped == Some(o) {
                    return Some(SkillOutcome::GoalReached);
                }
            }
            if state
                .robot
                .finger_rad
                .iter()
                .all(|f| *f >= FINGER_MAX_RAD - 0.01)
            {
                return fail(FailureReason::TrajectoryFailed);
            }
            None
        }
        Skill::Release => (state.robot.grasped.is_none()
            && state.robot.finger_rad.iter().all(|f| *f < 0.05))
        .then_some(SkillOutcome::GoalReached),
        Skill::MoveToContact => {
            if last.force_error_filtered_n <= 0.0 && last.sensed_contact {
                return Some(SkillOutcome::GoalReached);
            }
            let n = match law {
                Law::Descend { normal, .. } => normal,
                _ => Vector3::z(),
            };
            let travel = (Vector3::from(s.start_tool_m) - tool.translation.vector).dot(&n);
            (travel > APPROACH_CLEARANCE_M + CONTACT_OVERTRAVEL_M)
                .then_some(SkillOutcome::Failed(FailureReason::TrajectoryFailed))
        }
        Skill::MoveWithContact | Skill::Scoop => {
            let object = s.object?;
            let os = &state.objects[object as usize];
            if os.seen_state == "damaged" {
                return fail(FailureReason::Damage);
            }
            if last.no_contact_ticks >= CONTACT_LOSS_TICKS {
                return fail(FailureReason::ContactLost);
            }
            let (done, duration) = match &ctx.stroke {
                Some(k) => {
                    let sx = (tool.translation.vector - k.capsule.center).dot(&k.capsule.axis);
                    (
                        ctx.t_s >= k.duration_s && (sx - k.s_end_m).abs() < STROKE_END_TOL_M,
                        k.duration_s,
                    )
                }
                None => {
                    let anchor = object_anchor(ctx);
                    let (p, _, d) = relative_point(state, s.policy_step, &anchor, ctx.t_s)?;
                    (
                        ctx.t_s >= d && (p - tool.translation.vector).norm() < 2.0 * REACH_TOL_M,
                        d,
                    )
                }
            };
            if done {
                return Some(stroke_verdict(ctx));
            }
            (ctx.t_s > duration + TRAJECTORY_GRACE_S)
                .then_some(SkillOutcome::Failed(FailureReason::TrajectoryFailed))
        }
        Skill::Unscoop => {
            let anchor = object_anchor(ctx);
            let (p, _, d) = relative_point(state, s.policy_step, &anchor, ctx.t_s).unwrap_or((
                tool.translation.vector,
                0,
                0.0,
            ));
            if ctx.t_s >= d && (p - tool.translation.vector).norm() < 2.0 * REACH_TOL_M {
                return Some(SkillOutcome::GoalReached);
            }
            (ctx.t_s > d + TRAJECTORY_GRACE_S)
                .then_some(SkillOutcome::Failed(FailureReason::TrajectoryFailed))
        }
        Skill::GuardedMove
            if last.measured_normal_force_n.abs() > GUARD_FORCE_N || last.sensed_contact =>
        {
            Some(SkillOutcome::GoalReached)
        }
        Skill::Retract if matches!(law, Law::Joint { .. }) => {
            let home = model.spec.execution.home_q;
            let at_home = state
                .robot
                .q
                .iter()
                .zip(&home)
                .all(|(q, h)| (q - h).abs() < HOME_TOL_RAD);
            let still = state.robot.qd.iter().all(|v| v.abs() < HOME_TOL_RAD);
            (at_home && still && state.exec.camera_frames > state.exec.skill_camera_frame)
                .then_some(SkillOutcome::GoalReached)
        }
        _ => {
            let Law::Reach { goal, orient } = law else {
                return None;
            };
            if !reached(ctx, &goal, &orient, last) {
                return None;
            }
            if s.skill == Skill::Retract
                && state.exec.camera_frames <= state.exec.skill_camera_frame
            {
                // The camera has to see the scene after the contact before the evaluation.
                return None;
            }
            let produce = s
                .object
                .is_some_and(|o| model.objects[o as usize].class.kind == ObjectKind::Produce);
            if matches!(s.skill, Skill::Approach | Skill::VisualServoing)
                && produce
                && ctx.anchor.is_none_or(|a| a.frames < MIN_ANCHOR_FRAMES)
            {
                return None;
            }
            Some(SkillOutcome::GoalReached)
        }
    }
}

/// The stroke's outcome when its trajectory is done: the goal state as the camera sees it now
/// (the attempt's credited visible gain), else the failure its force signature points to.
fn stroke_verdict(ctx: &Ctx<'_>) -> SkillOutcome {
    let state = ctx.state;
    let Some(o) = ctx.started.object else {
        return SkillOutcome::GoalReached;
    };
    let base = state
        .exec
        .seen_peeled_at_contact
        .unwrap_or(ctx.started.seen_peeled_fraction);
    let gain = state.objects[o as usize].seen_peeled_fraction - base;
    if ctx.step.goal_state != "peeled" || gain >= crate::world::sensors::PEELED_STATE_FRACTION {
        return SkillOutcome::GoalReached;
    }
    let engaged = state.exec.stroke.engaged_fraction();
    SkillOutcome::Failed(if engaged < 0.95 {
        FailureReason::TooLittleForce
    } else {
        FailureReason::GoalNotSeen
    })
}
