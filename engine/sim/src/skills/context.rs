//! The running skill's context (DESIGN §8): everything its control law and goal check read in
//! one tick, gathered once from the robot's percepts — the `SkillStarted`, the policy step, what the hand
//! holds, the camera anchor after this tick's frame, the attempt's stroke (through the run's
//! memo, [`super::scratch`]) and the arm's kinematics at the state's q. It owns this gathering
//! (which object the stroke is planned on is [`super::aim`]'s); it computes no law and must not
//! write the State.

use std::sync::Arc;

use crate::knowledge::Knowledge;
use crate::percepts::{Percepts, RunningSkill};
use lfd_core::event::{AnchorEstimate, PolicyStep, SegmentClassified};
use lfd_core::types::{Joints, ObjectId, Skill, Vec3};
use lfd_core::Model;

use super::aim::{plan_object, slot_object};
use super::plan::{self, Stroke};
use super::scratch::{Scratch, StrokeKey};
use super::sensing::{believed_position, updated_anchor};
use crate::world::{ToolJacobian, DT_S};

/// Everything a skill's law reads, gathered from the robot's percepts.
#[derive(Debug)]
pub struct SkillContext<'a> {
    pub model: &'a Model,
    pub kn: &'a Knowledge,
    pub p: &'a Percepts<'a>,
    pub scratch: &'a Scratch,
    pub started: &'a RunningSkill,
    pub step: &'a PolicyStep,
    pub held: Option<ObjectId>,
    /// The camera anchor of the skill's object after this tick's frame.
    pub anchor: Option<AnchorEstimate>,
    /// The attempt's stroke when the skill works on the policy's contact object.
    pub stroke: Option<Arc<Stroke>>,
    /// Seconds since the skill started (its commands so far).
    pub t_s: f64,
    /// The kinematics at the state's q, computed once per tick.
    pub kinematics: ArmKinematics,
}

/// The arm's kinematics at the state's q for what the hand holds: one forward-kinematics pass
/// serves the tool pose, the tool Jacobian, the hand pose and the F/T payload's Jacobian (the
/// same numbers, bit for bit, as the separate calls).
#[derive(Debug, Clone, Copy)]
pub struct ArmKinematics {
    /// The tool point's pose (hand orientation).
    pub tool: nalgebra::Isometry3<f64>,
    pub tool_jac: ToolJacobian,
    /// The hand (tip link) pose.
    pub hand: nalgebra::Isometry3<f64>,
    /// The Jacobian at the F/T payload's centre of mass.
    pub com_jac: ToolJacobian,
}

impl ArmKinematics {
    pub fn at(kn: &Knowledge, held: Option<ObjectId>, q: &Joints) -> ArmKinematics {
        let tip = kn.held_geometry(held).tip_in_hand_m;
        let com = kn.payload(held).com_in_hand_m;
        let (hand, [tool_jac, com_jac]) = kn.arm(held).tip_and_jacobians(q, [&tip, &com]);
        ArmKinematics {
            tool: hand * nalgebra::Translation3::from(tip),
            tool_jac,
            hand,
            com_jac,
        }
    }
}

/// The context of the running skill (None when no skill runs or the policy is missing).
#[inline(never)] // Its own entry in a profile (tools/bench/profile_tick.sh); a few calls a tick.
pub fn context<'a>(
    model: &'a Model,
    kn: &'a Knowledge,
    scratch: &'a Scratch,
    p: &'a Percepts<'a>,
) -> Option<SkillContext<'a>> {
    let started = p.exec.skill.as_ref()?;
    let step = p
        .inference
        .policy
        .as_ref()?
        .steps
        .get(started.policy_step as usize)?;
    let object = started.object;
    let anchor = object.and_then(|o| updated_anchor(p, o));
    // A transport that carries the tool to a stroke plans on the stroke's object.
    let stroke_object = plan_object(model, p, started.skill, started.policy_step, object);
    let stroke_anchor = if stroke_object == object {
        anchor
    } else {
        stroke_object.and_then(|o| updated_anchor(p, o))
    };
    // In contact the geometry is frozen at the skill's start: every camera frame would move the
    // believed surface by the centroid noise (a set-point step the force loop feels as a kick).
    let frozen = matches!(
        started.skill,
        Skill::MoveToContact | Skill::MoveWithContact | Skill::Scoop
    );
    let (plan_object, plan_anchor) = if frozen {
        let a = object.map(|o| AnchorEstimate {
            object: o,
            position_m: started.anchor_m,
            frames: 0,
            camera_frame: 0,
        });
        (object, a)
    } else {
        (stroke_object, stroke_anchor)
    };
    let stroke = stroke_memo(
        scratch,
        model,
        kn,
        p,
        started.policy_step,
        plan_object,
        plan_anchor.as_ref(),
    );
    let held = p.robot.grasped;
    Some(SkillContext {
        model,
        kn,
        p,
        scratch,
        started,
        step,
        held,
        anchor,
        stroke,
        t_s: p.exec.skill_ticks as f64 * DT_S,
        kinematics: ArmKinematics::at(kn, held, &p.robot.q),
    })
}

/// What [`plan::stroke`] needs for the attempt's stroke on `object`, and its memo key.
struct StrokeInputs<'s> {
    key: StrokeKey,
    object: ObjectId,
    seg: &'s SegmentClassified,
    position_m: Vec3,
    rate_hz: f64,
    strip: plan::StripChoice,
}

impl StrokeInputs<'_> {
    fn stroke(&self, kn: &Knowledge) -> Option<Stroke> {
        plan::stroke(
            kn,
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
    kn: &Knowledge,
    p: &'s Percepts<'s>,
    policy_step: u32,
    object: Option<ObjectId>,
    anchor: Option<&AnchorEstimate>,
) -> Option<StrokeInputs<'s>> {
    let (cstep, policy_obj, k) = plan::stroke_step(model, p, policy_step)?;
    let attempt = p.exec.attempt.as_ref()?;
    let cobj = slot_object(model, attempt.vegetable, Some(policy_obj))?;
    if object != Some(cobj) {
        return None;
    }
    let seg = plan::segment_of(p, cstep)?;
    let strokes = plan::stroke_count(model, p);
    let history = plan::slot_history(p, attempt.slot);
    let strip = plan::StripChoice {
        used: plan::strips_used(model.spec.learning.credit, history, strokes),
        stroke: k,
    };
    let pos = anchor.map_or_else(|| believed_position(kn, p, cobj), |a| a.position_m);
    let rate = if p.demo.rate_hz > 0.0 {
        p.demo.rate_hz
    } else {
        lfd_core::types::CAMERA_HZ as f64
    };
    let yaw = kn.scene_yaw_rad(cobj);
    Some(StrokeInputs {
        key: StrokeKey {
            object: cobj,
            anchor_bits: pos.map(f64::to_bits),
            yaw_bits: yaw.to_bits(),
            contact_step: cstep,
            rate_bits: rate.to_bits(),
            strip: strip.used as u64,
        },
        object: cobj,
        seg,
        position_m: pos,
        rate_hz: rate,
        strip,
    })
}

/// The attempt's stroke that policy step `policy_step` works towards on `object` (when it is
/// the policy's contact object; [`plan::stroke_step`]).
pub fn stroke_of(
    model: &Model,
    kn: &Knowledge,
    p: &Percepts<'_>,
    policy_step: u32,
    object: Option<ObjectId>,
    anchor: Option<&AnchorEstimate>,
) -> Option<Stroke> {
    stroke_inputs(model, kn, p, policy_step, object, anchor)?.stroke(kn)
}

/// [`stroke_of`] through the run's memo.
fn stroke_memo(
    scratch: &Scratch,
    model: &Model,
    kn: &Knowledge,
    p: &Percepts<'_>,
    policy_step: u32,
    object: Option<ObjectId>,
    anchor: Option<&AnchorEstimate>,
) -> Option<Arc<Stroke>> {
    let i = stroke_inputs(model, kn, p, policy_step, object, anchor)?;
    scratch.stroke(i.key, &i.seg.relative_trajectory_m, || i.stroke(kn))
}
