//! The reducer's part for coaching (schema version 7): the check and the fold of
//! `AdviceGiven`. Advice comes between an attempt's closing retract and its `AttemptEvaluated`,
//! once per attempt; a partial demonstration replaces the demonstrated stroke's trajectory
//! (the Xᵢ of the segment of every `move_with_contact` step of the policy). Called only from
//! [`super`]'s check and apply, in the same two steps; like it, no physics, no I/O.

use super::{ensure, expect, expect_phase};
use crate::advice::{Advice, AdviceGiven};
use crate::state::{Phase, State};
use crate::types::Skill;

/// The most samples a partial demonstration's stroke may hold (a recording of 10 minutes at
/// 30 Hz): a crafted log cannot make the fold allocate more.
pub const MAX_PARTIAL_SAMPLES: usize = 18_000;

pub(super) fn check_advice(state: &State, a: &AdviceGiven) -> Result<(), String> {
    expect_phase(state, &[Phase::Execution])?;
    let cur = state.exec.attempt.as_ref().ok_or("no attempt is running")?;
    expect(cur.attempt == a.attempt, || {
        format!(
            "advice on attempt {} but attempt {} runs",
            a.attempt, cur.attempt
        )
    })?;
    ensure(state.exec.skill.is_none(), "a skill is still running")?;
    ensure(
        state.exec.retracted,
        "advice before the attempt's closing retract ended",
    )?;
    expect(state.coach.on(a.attempt).is_none(), || {
        format!("attempt {} has been advised already", a.attempt)
    })?;
    if let crate::advice::CoachSource::Simulated { error } = a.source {
        expect((0.0..=1.0).contains(&error), || {
            format!("a simulated coach's error probability {error} outside [0, 1]")
        })?;
    }
    let Advice::PartialDemonstration {
        relative_trajectory_m: xs,
        ..
    } = &a.advice
    else {
        return Ok(());
    };
    expect(!xs.is_empty() && xs.len() <= MAX_PARTIAL_SAMPLES, || {
        format!(
            "a partial demonstration of {} samples (1 to {MAX_PARTIAL_SAMPLES})",
            xs.len()
        )
    })?;
    ensure(
        xs.iter().flatten().all(|v| v.is_finite()),
        "a partial demonstration with a non-finite sample",
    )?;
    expect(!contact_segments(state).is_empty(), || {
        "a partial demonstration for a policy without a demonstrated move_with_contact".into()
    })
}

/// The 0-based indices of the segments of the policy's `move_with_contact` steps.
fn contact_segments(state: &State) -> Vec<usize> {
    let Some(policy) = state.inference.policy.as_ref() else {
        return Vec::new();
    };
    let n = state.inference.segments.len();
    let mut out: Vec<usize> = policy
        .steps
        .iter()
        .filter(|s| s.skill == Skill::MoveWithContact)
        .filter_map(|s| s.segment?.checked_sub(1).map(|i| i as usize))
        .filter(|i| *i < n)
        .collect();
    out.dedup();
    out
}

pub(super) fn apply_advice(state: &mut State, a: &AdviceGiven) {
    if let Advice::PartialDemonstration {
        relative_trajectory_m,
        ..
    } = &a.advice
    {
        for i in contact_segments(state) {
            state.inference.segments[i].relative_trajectory_m = relative_trajectory_m.clone();
        }
    }
    state.coach.advice.push(a.clone());
}
