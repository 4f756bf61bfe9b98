//! One tick of the running skill's controller (paper §III-B eqs. 1–2, §IV-C; DESIGN §8): the
//! law's set-point (eq. 1 on position or force), one step of the joint set-point (a DLS IK step,
//! or the minimum-jerk profile of a joint transfer), and the torque — joint tracking
//! `τ = M(q)·(Ω²·e + 2ζΩ·ė) + g(q)` for the positional laws, eq. (2)'s `JᵀF_d + K1·(f + K2·ḟ)
//! + g(q)` for contact — as one `SkillCommanded`. It owns this arithmetic only: a pure function
//! of the [`SkillContext`], which must not step the world, draw randomness or write the State.

use nalgebra::{UnitQuaternion, Vector3, Vector6};

use crate::knowledge::Knowledge;
use crate::percepts::Percepts;
use lfd_core::event::SkillCommanded;
use lfd_core::types::{Joints, Skill, DOF};
use lfd_core::Model;

use super::context::{context, SkillContext};
use super::control::{
    cartesian_stiffness_torque, clamp_norm, dls_step, force_torque, joint_tracking_accel, lowpass,
    orientation_error, point_velocity,
};
use super::gains::{
    ADMITTANCE_M_PER_S_PER_N, CONTACT_I_ROT_KG_M2, CONTACT_K2_S, CONTACT_K_LIN_N_PER_M,
    CONTACT_K_ROT_NM_PER_RAD, CONTACT_MAX_SPEED_M_PER_S, CONTACT_M_LIN_KG, CONTACT_SPEED_PER_N,
    DLS_LAMBDA, ERROR_FILTER_S, FORCE_FILTER_S, FORCE_RAMP_S, IK_SPEED_FRACTION,
    JOINT_LIMIT_MARGIN_RAD, JOINT_OMEGA, JOINT_ZETA, LIMIT_REPULSION, LIMIT_ZONE_RAD, MAX_LEAD_M,
    NORMAL_DAMPING_N_S_PER_M, NULL_OMEGA, ORIENT_RATE_PER_TICK, POSTURE_GAIN,
    REACH_MAX_SPEED_M_PER_S,
};
use super::laws::{law, phase_now, ControlLaw};
use super::plan;
use super::scratch::Scratch;
use super::sensing::{sense_contact, ArmNow, ContactSensing, Sensed};
use crate::world::{inertia_hold_torque, tool_pose_and_jacobian, DT_S};

/// One tick of the running skill's controller. None when no skill runs.
pub fn command(
    model: &Model,
    kn: &Knowledge,
    scratch: &Scratch,
    p: &Percepts<'_>,
) -> Option<SkillCommanded> {
    let ctx = context(model, kn, scratch, p)?;
    Some(command_in(&ctx))
}

/// The command of one tick, as a sequence of named steps: the phase and the law, what the F/T
/// senses along the law's normal, the law's tool set-point, the joint set-point, the torque.
#[inline(never)] // Its own entry in a profile (tools/bench/profile_tick.sh); a few calls a tick.
pub(crate) fn command_in(ctx: &SkillContext<'_>) -> SkillCommanded {
    let p = ctx.p;
    let prev = p.exec.last_command.as_ref();
    let tool = ctx.kinematics.tool;
    // The F/T payload's velocity at (q, q̇), once per tick (sensing and the command's
    // `payload_velocity_m_per_s` use the same numbers).
    let payload_v = point_velocity(&ctx.kinematics.com_jac, &p.robot.qd);
    let ph = phase_now(ctx, &tool);
    let (law, waypoint) = law(ctx, &tool, &ph);
    let n_sense = sensing_normal(ctx, &law);
    let sensing = sense_tick(ctx, &n_sense, &payload_v);
    let set_point = tool_set_point(ctx, &law, &sensing.sensed);
    let qd_prev = prev.map_or(p.robot.q, |c| c.desired_q);
    let desired_q = joint_set_point(ctx, &law, &qd_prev, &set_point);
    let e_q: Joints = core::array::from_fn(|i| desired_q[i] - p.robot.q[i]);
    // Eq. (2) for the contact laws; move to contact is eq. (1) on the force error (its set-point
    // moves; no force is fed forward, so the contact force is the one the descent builds).
    let (tau_nm, error, error_filtered) = match law {
        ControlLaw::Contact { drive, .. } => {
            let (tau, ff) = contact_torque(
                ctx, &drive, &n_sense, &sensing, &set_point, &desired_q, &qd_prev, &e_q,
            );
            (tau, e_q, ff)
        }
        _ => {
            let (tau, ff) = tracking_torque(ctx, &set_point, &desired_q, &qd_prev, &e_q);
            (tau, set_point.error, ff)
        }
    };
    let hand_closed = match ctx.started.skill {
        Skill::Grasp => true,
        Skill::Release => false,
        _ => ctx.held.is_some(),
    };
    SkillCommanded {
        tau_nm,
        desired_tool_in_world_m: set_point.x_next.into(),
        desired_force_n: set_point.desired_force_n,
        error,
        error_filtered,
        force_error_filtered_n: set_point.force_error_filtered_n,
        waypoint,
        phase: ph.phase,
        phase_start_tick: ph.start_tick,
        phase_start_q: ph.start_q,
        desired_q,
        hand_closed,
        measured_normal_force_n: sensing.sensed.normal_n,
        measured_tangential_force_n: sensing.sensed.tangential_n,
        sensed_contact: sensing.contact,
        sensed_engaged: sensing.engaged,
        payload_velocity_m_per_s: payload_v.into(),
        sliding: sensing.sliding,
        steady: ctx.started.skill == Skill::MoveWithContact
            && ctx.t_s >= FORCE_RAMP_S
            && ctx.stroke.as_ref().is_none_or(|k| ctx.t_s < k.duration_s),
        no_contact_ticks: sensing.no_contact_ticks,
        anchor: ctx.anchor,
    }
}

/// This tick's contact sensing along `n` at the context's kinematics; `payload_v` is the F/T
/// payload's velocity at (q, q̇).
fn sense_tick(
    ctx: &SkillContext<'_>,
    n: &Vector3<f64>,
    payload_v: &Vector3<f64>,
) -> ContactSensing {
    let arm = ArmNow {
        hand: &ctx.kinematics.hand,
        tool_jac: &ctx.kinematics.tool_jac,
        payload_velocity: payload_v,
    };
    let stroke_object = ctx.stroke.as_ref().map(|k| k.object);
    sense_contact(ctx.kn, ctx.p, &arm, stroke_object, n)
}

/// The normal the F/T is read against: the believed surface's where the tool is (the strip's
/// nominal normal tilts away from it as the blade slides on the curved skin, and would mix
/// friction into F_n), else the law's, else up.
fn sensing_normal(ctx: &SkillContext<'_>, law: &ControlLaw) -> Vector3<f64> {
    let p = ctx.kinematics.tool.translation.vector;
    match (&ctx.stroke, law) {
        (Some(k), _) => plan::normal_at(&k.capsule, k.object, &p),
        (None, ControlLaw::Descend { normal, .. } | ControlLaw::Contact { normal, .. }) => *normal,
        (None, ControlLaw::Reach { .. } | ControlLaw::Joint { .. }) => Vector3::z(),
    }
}

/// The law's tool set-point of this tick and the errors it leaves in the command.
#[derive(Debug, Clone, Copy)]
struct ToolSetPoint {
    /// The set-point, at most [`MAX_LEAD_M`] from the tool (anti-windup).
    x_next: Vector3<f64>,
    orient: UnitQuaternion<f64>,
    /// The feedback error f of eq. (1): the position error of a reach, the force error of a
    /// descent (first component), zero otherwise.
    error: Joints,
    force_error_filtered_n: f64,
    desired_force_n: f64,
}

/// What eq. (1) carries from the last command: the set-point, the low-passed f, the low-passed
/// force error.
#[derive(Debug, Clone, Copy)]
struct Memory {
    x_prev: Vector3<f64>,
    f_prev_filt: Joints,
    fe_prev: f64,
}

impl Memory {
    fn of(ctx: &SkillContext<'_>) -> Memory {
        let prev = ctx.p.exec.last_command.as_ref();
        Memory {
            x_prev: prev.map_or(Vector3::from(ctx.started.start_tool_m), |c| {
                Vector3::from(c.desired_tool_in_world_m)
            }),
            f_prev_filt: prev.map_or([0.0; DOF], |c| c.error_filtered),
            fe_prev: prev.map_or(0.0, |c| c.force_error_filtered_n),
        }
    }
}

/// Eq. (1)/(2)'s tool set-point for `law`, given what the F/T sensed.
fn tool_set_point(ctx: &SkillContext<'_>, law: &ControlLaw, sensed: &Sensed) -> ToolSetPoint {
    let tool = ctx.kinematics.tool;
    let p = tool.translation.vector;
    let mem = Memory::of(ctx);
    let sp = match *law {
        ControlLaw::Reach { goal, orient } => reach_set_point(ctx, &mem, &goal, orient),
        ControlLaw::Descend {
            normal,
            orient,
            force_n,
            max_speed_m_per_s,
        } => descend_set_point(
            ctx,
            &mem,
            &normal,
            orient,
            (force_n, max_speed_m_per_s),
            sensed,
        ),
        ControlLaw::Contact {
            point,
            normal,
            orient,
            force_n,
            free_normal,
            ..
        } => contact_set_point(&mem, &point, &normal, orient, force_n, free_normal, sensed),
        // A joint transfer holds the tool set-point where the tool is.
        ControlLaw::Joint { .. } => ToolSetPoint {
            x_next: p,
            orient: tool.rotation,
            error: [0.0; DOF],
            force_error_filtered_n: mem.fe_prev,
            desired_force_n: 0.0,
        },
    };
    ToolSetPoint {
        x_next: p + clamp_norm(sp.x_next - p, MAX_LEAD_M),
        ..sp
    }
}

/// Eq. (1) on the position error towards `goal`, at most [`REACH_MAX_SPEED_M_PER_S`].
fn reach_set_point(
    ctx: &SkillContext<'_>,
    mem: &Memory,
    goal: &Vector3<f64>,
    orient: UnitQuaternion<f64>,
) -> ToolSetPoint {
    let g = ctx.started.gains;
    let fp = mem.f_prev_filt;
    let f = goal - mem.x_prev;
    let ff = Vector3::new(
        lowpass(fp[0], f.x, DT_S, g.filter_tau_s),
        lowpass(fp[1], f.y, DT_S, g.filter_tau_s),
        lowpass(fp[2], f.z, DT_S, g.filter_tau_s),
    );
    let fdot = (ff - Vector3::new(fp[0], fp[1], fp[2])) / DT_S;
    let step = clamp_norm((f + fdot * g.k2) * g.k1, REACH_MAX_SPEED_M_PER_S * DT_S);
    let mut error = [0.0; DOF];
    error[..3].copy_from_slice(f.as_slice());
    ToolSetPoint {
        x_next: mem.x_prev + step,
        orient,
        error,
        force_error_filtered_n: mem.fe_prev,
        desired_force_n: 0.0,
    }
}

/// Move to contact and a guarded move: eq. (1) on the force error f = F_d − F_n (positive: push
/// on), the set-point moving along −n at most at the law's speed; `(force_n, max_speed)` are
/// F_d (N) and that speed (m/s).
fn descend_set_point(
    ctx: &SkillContext<'_>,
    mem: &Memory,
    normal: &Vector3<f64>,
    orient: UnitQuaternion<f64>,
    (force_n, max_speed_m_per_s): (f64, f64),
    sensed: &Sensed,
) -> ToolSetPoint {
    // The filter starts from "no contact yet" (f = F_d), so a single noisy reading cannot end
    // the skill.
    let first = ctx.p.exec.last_command.is_none();
    let fe_prev = if first { force_n } else { mem.fe_prev };
    let f = force_n - sensed.normal_n;
    let force_err_filt = lowpass(fe_prev, f, DT_S, FORCE_FILTER_S);
    let fdot = (force_err_filt - fe_prev) / DT_S;
    let v = (CONTACT_SPEED_PER_N * (force_err_filt + CONTACT_K2_S * fdot))
        .clamp(-max_speed_m_per_s, max_speed_m_per_s);
    let mut error = [0.0; DOF];
    error[0] = f;
    ToolSetPoint {
        x_next: mem.x_prev - normal * (v * DT_S),
        orient,
        error,
        force_error_filtered_n: force_err_filt,
        desired_force_n: force_n,
    }
}

/// Eq. (2)'s set-point: the trajectory's `point`; along the normal (when `free_normal`, within
/// that distance of the point) the set-point moves by eq. (1) on the force error (an
/// admittance: too little force, deeper), so the joint PD keeps its stiffness there and the
/// position the force needs is found without a model of the vegetable's (or the rice's)
/// stiffness.
fn contact_set_point(
    mem: &Memory,
    point: &Vector3<f64>,
    normal: &Vector3<f64>,
    orient: UnitQuaternion<f64>,
    force_n: f64,
    free_normal: Option<f64>,
    sensed: &Sensed,
) -> ToolSetPoint {
    let f = force_n - sensed.normal_n;
    let force_err_filt = lowpass(mem.fe_prev, f, DT_S, FORCE_FILTER_S);
    let x = match free_normal {
        Some(max_m) => {
            let h_prev = (mem.x_prev - point).dot(normal);
            let dh = (ADMITTANCE_M_PER_S_PER_N * force_err_filt)
                .clamp(-CONTACT_MAX_SPEED_M_PER_S, CONTACT_MAX_SPEED_M_PER_S)
                * DT_S;
            point + normal * (h_prev - dh).clamp(-max_m, max_m)
        }
        None => *point,
    };
    ToolSetPoint {
        x_next: x,
        orient,
        error: [0.0; DOF],
        force_error_filtered_n: force_err_filt,
        desired_force_n: force_n,
    }
}

/// One step on the joint set-point from `qd_prev`: the min-jerk profile of a joint transfer, or
/// one DLS step towards the tool set-point (the set-point's kinematics are only needed for the
/// latter); kept [`JOINT_LIMIT_MARGIN_RAD`] inside the joint limits.
fn joint_set_point(
    ctx: &SkillContext<'_>,
    law: &ControlLaw,
    qd_prev: &Joints,
    sp: &ToolSetPoint,
) -> Joints {
    let params = ctx.kn.arm(ctx.held).joint_params();
    let dq: Joints = if let ControlLaw::Joint {
        from,
        to,
        t_s,
        duration_s,
    } = *law
    {
        let u = plan::min_jerk(if duration_s > 0.0 {
            (t_s + DT_S) / duration_s
        } else {
            1.0
        });
        core::array::from_fn(|i| from[i] + (to[i] - from[i]) * u - qd_prev[i])
    } else {
        dls_towards(ctx, qd_prev, &sp.x_next, &sp.orient)
    };
    core::array::from_fn(|i| {
        let v = qd_prev[i] + dq[i];
        v.clamp(
            params[i].lower + JOINT_LIMIT_MARGIN_RAD,
            params[i].upper - JOINT_LIMIT_MARGIN_RAD,
        )
    })
}

/// One damped-least-squares step of the joint set-point `qd_prev` towards the tool pose
/// (`x_next`, `orient`), with the posture task (home, and away from joint limits) in the null
/// space and the step bounded by the slowest joint's velocity limit.
fn dls_towards(
    ctx: &SkillContext<'_>,
    qd_prev: &Joints,
    x_next: &Vector3<f64>,
    orient: &UnitQuaternion<f64>,
) -> Joints {
    let (kn, held) = (ctx.kn, ctx.held);
    let (tool_d, jac_d) = tool_pose_and_jacobian(kn, held, qd_prev);
    let pos_err = x_next - tool_d.translation.vector;
    let rot_err = orientation_error(orient, &tool_d.rotation) * ORIENT_RATE_PER_TICK;
    let e6 = Vector6::new(
        pos_err.x, pos_err.y, pos_err.z, rot_err.x, rot_err.y, rot_err.z,
    );
    let home = ctx.model.spec.execution.home_q;
    let params = kn.arm(held).joint_params();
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

/// The joint tracking torque `M(q)·(Ω²·e + 2ζΩ·ė) + g(q)` for what the hand holds.
fn joint_tracking_torque(
    ctx: &SkillContext<'_>,
    e: &Joints,
    e_dot: &Joints,
    omega: &Joints,
) -> Joints {
    inertia_hold_torque(
        ctx.kn,
        ctx.held,
        &ctx.p.robot.q,
        &joint_tracking_accel(e, e_dot, omega, JOINT_ZETA),
    )
}

/// The positional laws' torque: joint tracking of the set-point at [`JOINT_OMEGA`] plus the
/// joints' known viscous damping fed forward; and the low-passed feedback error.
fn tracking_torque(
    ctx: &SkillContext<'_>,
    sp: &ToolSetPoint,
    desired_q: &Joints,
    qd_prev: &Joints,
    e_q: &Joints,
) -> (Joints, Joints) {
    let params = ctx.kn.arm(ctx.held).joint_params();
    let qd = ctx.p.robot.qd;
    let g = ctx.started.gains;
    let f_prev_filt = Memory::of(ctx).f_prev_filt;
    let qdot_d: Joints = core::array::from_fn(|i| (desired_q[i] - qd_prev[i]) / DT_S);
    let e_dot: Joints = core::array::from_fn(|i| qdot_d[i] - qd[i]);
    let mut t = joint_tracking_torque(ctx, e_q, &e_dot, &JOINT_OMEGA);
    // The joints' own viscous damping (known from the arm model) is fed forward at the
    // set-point velocity: on the light wrist joints it would otherwise dominate the PD.
    for i in 0..DOF {
        t[i] += params[i].damping * qdot_d[i];
    }
    let ff: Joints =
        core::array::from_fn(|i| lowpass(f_prev_filt[i], sp.error[i], DT_S, g.filter_tau_s));
    (t, ff)
}

/// Eq. (2)'s torque for the contact law: `JᵀF_d + K1·(f + K2·ḟ)` with f = θ(x_d) − θ(x) (`e_q`),
/// ḟ from the low-passed f, K1 = JᵀKJ; F_d the set-point's force corrected by the low-passed
/// force error, damped along the normal, plus the sliding resistance along `drive`. Returns the
/// torque and the low-passed f.
#[allow(clippy::too_many_arguments)]
fn contact_torque(
    ctx: &SkillContext<'_>,
    drive: &Vector3<f64>,
    n: &Vector3<f64>,
    sensing: &ContactSensing,
    sp: &ToolSetPoint,
    desired_q: &Joints,
    qd_prev: &Joints,
    e_q: &Joints,
) -> (Joints, Joints) {
    let prev = ctx.p.exec.last_command.as_ref();
    let params = ctx.kn.arm(ctx.held).joint_params();
    let jac = ctx.kinematics.tool_jac;
    let g = ctx.started.gains;
    let f_prev_filt = Memory::of(ctx).f_prev_filt;
    let ff: Joints =
        core::array::from_fn(|i| lowpass(f_prev_filt[i], e_q[i], DT_S, ERROR_FILTER_S));
    let fdot: Joints = core::array::from_fn(|i| (ff[i] - f_prev_filt[i]) / DT_S);
    let fdot = if prev.is_none() { [0.0; DOF] } else { fdot };
    // K1 = JᵀKJ (isotropic at the tool) plus a weak joint PD for the redundant direction;
    // the joints' viscous damping at the set-point velocity is fed forward: uncompensated,
    // its reaction at the tool has a normal component the force loop would have to absorb.
    let cart = cartesian_stiffness_torque(
        &jac,
        e_q,
        &fdot,
        CONTACT_K_LIN_N_PER_M,
        CONTACT_K_ROT_NM_PER_RAD,
        CONTACT_M_LIN_KG,
        CONTACT_I_ROT_KG_M2,
    );
    let null = joint_tracking_torque(ctx, e_q, &fdot, &[NULL_OMEGA; DOF]);
    let mut t: Joints = core::array::from_fn(|i| {
        cart[i] + null[i] + params[i].damping * (desired_q[i] - qd_prev[i]) / DT_S
    });
    let v = sensing.tool_velocity;
    let push = sp.desired_force_n + g.k_force * sp.force_error_filtered_n;
    // The sliding resistance the database predicts — blade friction on the commanded
    // force, plus the cutting resistance G_c·w while the blade was sensed engaged — is fed
    // forward along the stroke, so the position loop does not have to build it up as lag
    // (which it releases as a jump when the blade lets go).
    let (mu, gw) = sensing.cutting.unwrap_or((0.0, 0.0));
    let was_engaged = prev.is_some_and(|c| c.sensed_engaged);
    let resist = mu * sp.desired_force_n.max(0.0) + if was_engaged { gw } else { 0.0 };
    let f_cart = -n * push - n * (NORMAL_DAMPING_N_S_PER_M * v.dot(n)) + drive * resist;
    let tf = force_torque(&jac, &f_cart);
    for i in 0..DOF {
        t[i] += tf[i];
    }
    (t, ff)
}
