//! The goal conditions of the skills (paper §III-B, §IV-C; DESIGN §8): when the running skill
//! ends, reached or failed — a reach settled on its goal, move to contact's (and a guarded
//! move's) low-passed F/T force at its target, a stroke's trajectory done (judged by the camera's visible gain), the closing
//! retract at home, contact lost, gouged flesh seen, a grasp the hand did not achieve or a held
//! object lost, visual servoing's object not found in its search window, a timeout. It owns these checks only: they
//! read the last `SkillCommanded` and the sensors, never the world's truth, and write nothing.

use nalgebra::{UnitQuaternion, Vector3};

use crate::knowledge::Knowledge;
use crate::percepts::Percepts;
use lfd_core::event::{SkillCommanded, SkillOutcome};
use lfd_core::scenario::ObjectKind;
use lfd_core::types::{FailureReason, Skill, NS_PER_S, TICK_NS};
use lfd_core::Model;

use super::context::{context, SkillContext};
use super::control::{orientation_error, point_velocity};
use super::gains::{
    APPROACH_CLEARANCE_M, CONTACT_LOSS_TICKS, CONTACT_OVERTRAVEL_M, HOME_TOL_RAD,
    MIN_ANCHOR_FRAMES, ORIENT_TOL_RAD, REACH_TOL_M, SETTLE_SPEED_M_PER_S, STROKE_END_TOL_M,
    TRAJECTORY_GRACE_S,
};
use super::laws::{law, lifts_to_next_stroke, ControlLaw, SkillPhase};
use super::plan;
use super::scratch::Scratch;
use super::sighting::for_servo;
use super::targets::{object_anchor, pour_orientation, relative_point};
use crate::world::sensors::{DAMAGED_STATE, PEELED_STATE, PEELED_STATE_FRACTION};
use crate::world::FINGER_MAX_RAD;

/// The goal condition of the running skill: Some(outcome) when it ends now.
pub fn goal(
    model: &Model,
    kn: &Knowledge,
    scratch: &Scratch,
    p: &Percepts<'_>,
) -> Option<SkillOutcome> {
    let ctx = context(model, kn, scratch, p)?;
    goal_in(&ctx)
}

/// The goal check of one tick: the timeouts, then the running skill's own condition against the
/// law its last command ran.
#[inline(never)] // Its own entry in a profile (tools/bench/profile_tick.sh); a few calls a tick.
pub(crate) fn goal_in(ctx: &SkillContext<'_>) -> Option<SkillOutcome> {
    if timed_out(ctx) {
        // A grasp that times out never reached the grasp force: the hand did not achieve it.
        return failed(if ctx.started.skill == Skill::Grasp {
            FailureReason::GraspFailed
        } else {
            FailureReason::TrajectoryFailed
        });
    }
    if already_held(ctx) {
        return Some(SkillOutcome::GoalReached);
    }
    let last = ctx.p.exec.last_command.as_ref()?;
    let tool = ctx.kinematics.tool;
    let phase = SkillPhase::of_last(last);
    if ctx.started.skill == Skill::Retract && phase.phase == 0 && lifts_to_next_stroke(ctx) {
        // Lifting off between two strokes: the retract goes on to the next stroke.
        return None;
    }
    let (law, _) = law(ctx, &tool, &phase);
    match ctx.started.skill {
        // The servo's object left its search window (or the camera never reported it).
        Skill::VisualServoing
            if ctx
                .started
                .object
                .is_some_and(|o| for_servo(ctx.kn, ctx.p, o).is_none()) =>
        {
            failed(FailureReason::ObjectNotFound)
        }
        Skill::Grasp => grasped(ctx),
        // A transport carries what the grasp took: an empty hand has lost it.
        Skill::Transport if ctx.p.robot.grasped.is_none() => failed(FailureReason::GraspFailed),
        Skill::Release => (ctx.p.robot.grasped.is_none()
            && ctx.p.robot.finger_rad.iter().all(|f| *f < 0.05))
        .then_some(SkillOutcome::GoalReached),
        // Both end on the F/T: move to contact at its contact force, a guarded move at
        // GUARD_FORCE_N (the law's F_d), never on a position.
        Skill::MoveToContact | Skill::GuardedMove => contact_made(ctx, &law, last),
        Skill::MoveWithContact | Skill::Scoop => stroke_done(ctx, last),
        Skill::Unscoop => unscooped(ctx),
        Skill::Retract if matches!(law, ControlLaw::Joint { .. }) => home_reached(ctx),
        _ => match law {
            ControlLaw::Reach { goal, orient } => reach_done(ctx, &goal, &orient, last),
            _ => None,
        },
    }
}

/// A reach to, or a grasp of, the object the hand already holds is done before it starts: a
/// tool picked up in an earlier attempt and kept (`vegetables.toml` picks the peeler up once).
fn already_held(ctx: &SkillContext<'_>) -> bool {
    matches!(
        ctx.started.skill,
        Skill::Approach | Skill::Grasp | Skill::VisualServoing | Skill::GuardedMove
    ) && ctx.started.object.is_some()
        && ctx.p.robot.grasped == ctx.started.object
}

fn failed(reason: FailureReason) -> Option<SkillOutcome> {
    Some(SkillOutcome::Failed(reason))
}

/// The skill's timeout, or the run's simulated-time budget, is used up.
fn timed_out(ctx: &SkillContext<'_>) -> bool {
    let exec = &ctx.model.spec.execution;
    let timeout_ticks = (exec.skill_timeout_s * 1000.0).round() as u32;
    let max_time_ns = (exec.max_sim_time_s * NS_PER_S as f64) as u64;
    ctx.p.sim_time_ns + TICK_NS > max_time_ns || ctx.p.exec.skill_ticks >= timeout_ticks
}

/// Grasp: the hand holds the skill's object; `grasp_failed` when the fingers closed on nothing
/// (or on another object: the hand's tactile grip names what it holds).
fn grasped(ctx: &SkillContext<'_>) -> Option<SkillOutcome> {
    let robot = &ctx.p.robot;
    if let Some(o) = ctx.started.object {
        if robot.grasped == Some(o) {
            return Some(SkillOutcome::GoalReached);
        }
    }
    if robot.finger_rad.iter().all(|f| *f >= FINGER_MAX_RAD - 0.01)
        || robot.grasped.is_some_and(|g| Some(g) != ctx.started.object)
    {
        return failed(FailureReason::GraspFailed);
    }
    None
}

/// Move to contact and a guarded move: the low-passed F/T force along the descent reached the
/// law's target with contact sensed; failed after [`CONTACT_OVERTRAVEL_M`] of travel past the
/// believed surface (a guarded move starts [`super::gains::GUARD_CLEARANCE_M`] above its support, the same
/// stand-off).
fn contact_made(
    ctx: &SkillContext<'_>,
    law: &ControlLaw,
    last: &SkillCommanded,
) -> Option<SkillOutcome> {
    if last.force_error_filtered_n <= 0.0 && last.sensed_contact {
        return Some(SkillOutcome::GoalReached);
    }
    let n = match law {
        ControlLaw::Descend { normal, .. } => *normal,
        _ => Vector3::z(),
    };
    let tool = ctx.kinematics.tool;
    let start = Vector3::from(ctx.started.start_tool_m);
    let travel = (start - tool.translation.vector).dot(&n);
    // The surface is the approach's clearance below its end, or a container's material where
    // the robot believes its level to be (the camera's fill over the database's opening).
    let to_surface = ctx
        .started
        .object
        .and_then(|o| super::sensing::believed_level_z(ctx.kn, ctx.p, o))
        .map_or(APPROACH_CLEARANCE_M, |z| {
            (start.z - z).max(APPROACH_CLEARANCE_M)
        });
    (travel > to_surface + CONTACT_OVERTRAVEL_M)
        .then_some(SkillOutcome::Failed(FailureReason::TrajectoryFailed))
}

/// Move with contact and scoop: failed on gouged flesh seen or contact lost; when the
/// trajectory is done, the camera's verdict ([`stroke_verdict`]); failed when it runs
/// [`TRAJECTORY_GRACE_S`] late.
fn stroke_done(ctx: &SkillContext<'_>, last: &SkillCommanded) -> Option<SkillOutcome> {
    let (p, s) = (ctx.p, ctx.started);
    let tool = ctx.kinematics.tool;
    let object = s.object?;
    if p.objects
        .get(object)
        .is_some_and(|o| o.state == DAMAGED_STATE)
    {
        return failed(FailureReason::Damage);
    }
    // A scoop leaves the material by design (its trajectory rises out of the bowl): what it
    // lifted is the camera's to judge after the pour, not a lost contact.
    if s.skill != Skill::Scoop && last.no_contact_ticks >= CONTACT_LOSS_TICKS {
        return failed(FailureReason::ContactLost);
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
            let (p, _, d) = relative_point(p, s.policy_step, &anchor, ctx.t_s)?;
            let mut off = p - tool.translation.vector;
            if s.skill == Skill::Scoop {
                // Its force, not the path, sets how deep it is: only the way across counts.
                off.z = 0.0;
            }
            (ctx.t_s >= d && off.norm() < 2.0 * REACH_TOL_M, d)
        }
    };
    if done {
        return Some(if judged_at_stroke_end(ctx) {
            stroke_verdict(ctx)
        } else {
            SkillOutcome::GoalReached
        });
    }
    (ctx.t_s > duration + TRAJECTORY_GRACE_S)
        .then_some(SkillOutcome::Failed(FailureReason::TrajectoryFailed))
}

/// Whether the camera judges the attempt when this stroke's trajectory is done: after the
/// policy's last stroke, unless the tool is put down after it (the whole demonstration: the
/// strokes before the last one and the put-down run, and the attempt's self-evaluation after
/// the closing retract judges them all).
fn judged_at_stroke_end(ctx: &SkillContext<'_>) -> bool {
    let steps = plan::contact_steps(ctx.model, ctx.p);
    let last = steps
        .last()
        .is_some_and(|(i, _)| *i == ctx.started.policy_step);
    let puts_down = ctx.p.inference.policy.as_ref().is_some_and(|p| {
        p.steps
            .iter()
            .skip(ctx.started.policy_step as usize + 1)
            .any(|st| st.skill == Skill::Release)
    });
    last && !(puts_down && ctx.held.is_some())
}

/// Unscoop: the relative trajectory is done, the tool at its end and turned over.
fn unscooped(ctx: &SkillContext<'_>) -> Option<SkillOutcome> {
    let tool = ctx.kinematics.tool;
    let anchor = object_anchor(ctx);
    let (p, _, d) = relative_point(ctx.p, ctx.started.policy_step, &anchor, ctx.t_s).unwrap_or((
        tool.translation.vector,
        0,
        0.0,
    ));
    let turned = orientation_error(&pour_orientation(ctx), &tool.rotation).norm() < ORIENT_TOL_RAD;
    if ctx.t_s >= d && turned && (p - tool.translation.vector).norm() < 2.0 * REACH_TOL_M {
        return Some(SkillOutcome::GoalReached);
    }
    (ctx.t_s > d + TRAJECTORY_GRACE_S)
        .then_some(SkillOutcome::Failed(FailureReason::TrajectoryFailed))
}

/// The closing retract's way home: at home, still, and the camera has seen the scene since.
fn home_reached(ctx: &SkillContext<'_>) -> Option<SkillOutcome> {
    let p = ctx.p;
    let home = ctx.model.spec.execution.home_q;
    let at_home = p
        .robot
        .q
        .iter()
        .zip(&home)
        .all(|(q, h)| (q - h).abs() < HOME_TOL_RAD);
    let still = p.robot.qd.iter().all(|v| v.abs() < HOME_TOL_RAD);
    (at_home && still && p.exec.camera_frames > p.exec.skill_camera_frame)
        .then_some(SkillOutcome::GoalReached)
}

/// A reach is done when the tool settled on its goal, the camera saw the scene after a
/// retract, and an approach to produce has a steady anchor estimate.
fn reach_done(
    ctx: &SkillContext<'_>,
    goal: &Vector3<f64>,
    orient: &UnitQuaternion<f64>,
    last: &SkillCommanded,
) -> Option<SkillOutcome> {
    let (model, p, s) = (ctx.model, ctx.p, ctx.started);
    if !reached(ctx, goal, orient, last) {
        return None;
    }
    if s.skill == Skill::Retract && p.exec.camera_frames <= p.exec.skill_camera_frame {
        // The camera has to see the scene after the contact before the evaluation.
        return None;
    }
    let produce = s
        .object
        .is_some_and(|o| model.objects[o as usize].class.kind == ObjectKind::Produce);
    // Visual servoing ends on a steady estimate of any object: its goal is the camera's.
    if ((s.skill == Skill::Approach && produce) || s.skill == Skill::VisualServoing)
        && ctx.anchor.is_none_or(|a| a.frames < MIN_ANCHOR_FRAMES)
    {
        return None;
    }
    Some(SkillOutcome::GoalReached)
}

fn reached(
    ctx: &SkillContext<'_>,
    goal: &Vector3<f64>,
    orient: &UnitQuaternion<f64>,
    last: &SkillCommanded,
) -> bool {
    let (tool, jac) = (ctx.kinematics.tool, ctx.kinematics.tool_jac);
    let v = point_velocity(&jac, &ctx.p.robot.qd);
    (goal - tool.translation.vector).norm() < REACH_TOL_M
        && (goal - Vector3::from(last.desired_tool_in_world_m)).norm() < 0.2 * REACH_TOL_M
        && orientation_error(orient, &tool.rotation).norm() < ORIENT_TOL_RAD
        && v.norm() < SETTLE_SPEED_M_PER_S
}

/// The stroke's outcome when its trajectory is done: the goal state as the camera sees it now
/// (the attempt's credited visible gain), else the failure its force signature points to.
fn stroke_verdict(ctx: &SkillContext<'_>) -> SkillOutcome {
    let p = ctx.p;
    let Some(o) = ctx.started.object else {
        return SkillOutcome::GoalReached;
    };
    let base = p
        .exec
        .seen_peeled_at_contact
        .unwrap_or(ctx.started.seen_peeled_fraction);
    let gain = p.objects.get(o).map_or(0.0, |x| x.peeled_fraction) - base;
    if ctx.step.goal_state != PEELED_STATE || gain >= PEELED_STATE_FRACTION {
        return SkillOutcome::GoalReached;
    }
    let engaged = p.exec.stroke.engaged_fraction();
    SkillOutcome::Failed(if engaged < 0.95 {
        FailureReason::TooLittleForce
    } else {
        FailureReason::GoalNotSeen
    })
}
