//! Evaluate: the robot's self-evaluation of an attempt after its closing retract, from the
//! camera and the F/T statistics of its stroke — the credited verdict, the reason, the next Q
//! state and whether the executor is done with the individual. It owns the `AttemptEvaluated`'s
//! contents; it must not push events, update Q, or let the world's truth into the verdict (the
//! truth is only recorded beside it, `goal_reached_true`, `damaged_true`).
//!
//! **Credit** (issue 5: each attempt is credited only with what it achieved). The goal state of
//! the peeling task is `peeled`: at least 10% of the visible surface peeled (paper §IV-B). With
//! `Credit::FreshStrip` (the default, and what `cucumber.toml` and `vegetables.toml` use) every
//! attempt on a vegetable cuts a fresh strip next to the earlier ones, and it succeeds only if
//! *its own* visible peeled gain — the camera's visible peeled fraction after the closing
//! retract minus the camera's value when the attempt's first force skill started — reaches 10%;
//! earlier strips never count twice. With `Credit::FreshVegetable` every attempt gets a fresh
//! individual of the slot's class (the gain is then the whole visible peeled fraction). The Q
//! state s of an attempt is the credited surface's state at its start (the class's initial state:
//! a fresh strip or vegetable is unpeeled) and s' its state after (the goal state on success,
//! `damaged` when the camera saw gouged flesh and the class has that state, else s).
//!
//! A gouged vegetable is spoiled: the executor takes the next one. Every method, the `fixed`
//! baseline included, is judged by the robot's own self-evaluation (camera and F/T): the
//! verdict, the reward, the reason and when to move on never read the world's truth, which is
//! only recorded beside them (`goal_reached_true`, `damaged_true`) for the agreement check.
//! `Method::Fixed` only differs in that it never updates Q or changes its force.
//!
//! **Reasons** (the first that applies): `no_force_window` (a gouge while the blade was never felt
//! engaged: [`no_force_window`]), `damage` (seen or felt), the first failed skill's
//! reason (`contact_lost` is a skill failure only: the sensed contact dropped out for
//! `skills::CONTACT_LOSS_TICKS` consecutive commands), for a goal that is an amount (a scoop's
//! cup: [`amount_verdict`]) `spilled` (material seen on the table) else `too_little_scooped`,
//! `trajectory_failed` (no stroke),
//! `too_little_force` (engaged on < 95% of the sliding stroke), else `goal_not_seen`. A shorter
//! flicker of the sensed contact is counted in `contact_losses` but is not a reason.

use crate::knowledge::Knowledge;
use crate::percepts::{Percepts, SelfEvaluation};
use lfd_core::event::{AttemptEvaluated, AttemptStarted, ClustersAssigned};
use lfd_core::scenario::Credit;
use lfd_core::types::{FailureReason, ObjectId};
use lfd_core::Model;

use super::choose::state_index;
use crate::learn;
use crate::skills::{self, plan};
use crate::world::sensors::{
    DAMAGED_STATE as DAMAGED, PEELED_STATE as PEELED, PEELED_STATE_FRACTION,
};

/// A stroke felt engaged over at least this fraction of its sliding contact that gained less
/// than this visible peeled fraction gouged the vegetable (see `evaluate`).
pub const GOUGE_ENGAGED_FRACTION: f64 = 0.5;
pub const GOUGE_MAX_GAIN: f64 = 0.01;

/// The self-evaluation of the running attempt after its skills (and the closing retract).
pub fn evaluate(
    model: &Model,
    kn: &Knowledge,
    p: &Percepts<'_>,
    attempt: &AttemptStarted,
    clusters: &ClustersAssigned,
) -> AttemptEvaluated {
    let l = &model.spec.learning;
    let exec = &p.exec;
    let st = &exec.stroke;
    let goal_state = model.spec.task.goal_state.as_str();
    let mut v = verdict(model, kn, p, attempt.vegetable);
    // A coach's word on the attempt (issue 28): `not_peeled` overrules a goal the camera saw,
    // and a performance verdict shapes the reward below (`learn::coached`).
    let advice = p.coach.on(attempt.attempt).map(|a| &a.advice);
    if learn::coached::overrules_goal(advice) {
        v.goal_reached = false;
    }
    let frac = |n: u32| {
        if st.ticks == 0 {
            0.0
        } else {
            n as f64 / st.ticks as f64
        }
    };
    let reason = reason(p, goal_state, &v);
    let next_state = if v.goal_reached {
        state_index(clusters, goal_state).unwrap_or(attempt.state)
    } else if v.damaged {
        state_index(clusters, DAMAGED).unwrap_or(attempt.state)
    } else {
        attempt.state
    };
    // Done with this individual? The next attempt needs a fresh strip on it.
    let limit = exec.slot_attempts >= model.spec.execution.max_attempts_per_vegetable;
    let mut eval = AttemptEvaluated {
        attempt: attempt.attempt,
        vegetable: attempt.vegetable,
        slot: attempt.slot,
        cluster: attempt.cluster,
        action: attempt.action,
        target_force_n: attempt.target_force_n,
        goal_reached: v.goal_reached,
        // The house records the world's truth in these two (`super::truth`).
        goal_reached_true: false,
        reward: learn::reward(l, v.goal_reached) + learn::coached::shaping(advice),
        reason,
        peeled_fraction_gained: v.gain,
        mean_normal_force_n: st.mean_normal_n(),
        min_normal_force_n: st.min_normal_n,
        max_normal_force_n: st.max_normal_n,
        std_normal_force_n: st.std_normal_n(),
        contact_fraction: frac(st.contact_ticks),
        engaged_fraction: st.engaged_fraction(),
        contact_losses: st.contact_losses,
        stroke_ticks: st.ticks,
        damage_seen: v.damaged,
        damaged_true: false,
        next_state,
        vegetable_done: v.goal_reached || v.damaged || limit,
    };
    if !eval.vegetable_done && l.credit == Credit::FreshStrip {
        eval.vegetable_done = !next_strip_exists(model, kn, p, attempt, &eval);
    }
    eval
}

/// The robot's verdict on the attempt's credited surface (camera and F/T).
struct Verdict {
    /// The credited visible peeled gain (camera).
    gain: f64,
    goal_reached: bool,
    damaged: bool,
    /// For a goal that is an amount: whether the camera saw material spilled.
    spilled: Option<bool>,
}

/// The robot's verdict on a task whose goal is an amount (issue 27): the demonstration's camera
/// saw the task's container gain some material, and none on the table. The attempt reached it
/// when the container, as the camera sees it now, gained at least that much since the attempt
/// started (both as the cameras read them, with their noise) and nothing was spilled: the camera
/// sees no more material on the table than when the attempt started, beyond 3σ of the
/// difference of two readings. None for any other task.
fn amount_verdict(kn: &Knowledge, p: &Percepts<'_>, veg: ObjectId) -> Option<(bool, bool)> {
    use crate::world::contents::SPILL_NOISE_M3;
    let seen = p.objects.get(veg)?;
    let demonstrated = seen.demo_fill_m3? - seen.demo_fill_start_m3?;
    kn.contents.vessel(veg)?;
    let two = core::f64::consts::SQRT_2;
    let gained = seen.fill_m3? - p.exec.seen_fill_at_attempt_m3.unwrap_or(0.0);
    let enough = gained >= demonstrated;
    let more = p.exec.seen_spilled_m3 - p.exec.seen_spilled_at_attempt_m3;
    Some((enough, more > 3.0 * two * SPILL_NOISE_M3))
}

fn verdict(model: &Model, kn: &Knowledge, p: &Percepts<'_>, veg: ObjectId) -> Verdict {
    let exec = &p.exec;
    let (seen_now, seen_state) = p
        .objects
        .get(veg)
        .map_or((0.0, ""), |o| (o.peeled_fraction, o.state));
    let goal_state = model.spec.task.goal_state.as_str();
    // The credited gain (camera).
    let gain = seen_now - exec.seen_peeled_at_contact.unwrap_or(seen_now);
    let st = &exec.stroke;
    // Gouging as the robot sees it: the camera's `damaged` label (when the class has that
    // state), or a stroke whose blade the F/T felt cutting most of the way (sensed engagement
    // while sliding) that peeled nothing: the blade went into the flesh instead of lifting a
    // strip (a gouge leaves no peeled skin to see).
    let engaged_fraction = st.engaged_fraction();
    let gouge_felt =
        st.sliding_ticks > 0 && engaged_fraction >= GOUGE_ENGAGED_FRACTION && gain < GOUGE_MAX_GAIN;
    let damage_seen = seen_state == DAMAGED || gouge_felt;
    let amount = amount_verdict(kn, p, veg);
    let goal_seen = if let Some((enough, spilled)) = amount {
        enough && !spilled
    } else if goal_state == PEELED {
        gain >= PEELED_STATE_FRACTION && !damage_seen
    } else {
        seen_state == goal_state
    };
    #[cfg(test)]
    let goal_seen = crate::percepts::plant::peeled_cells(p, veg).unwrap_or(goal_seen);
    Verdict {
        gain,
        goal_reached: goal_seen,
        damaged: damage_seen,
        spilled: amount.map(|(_, spilled)| spilled),
    }
}

/// The attempt's failure reason (see the module doc), None when it reached the goal.
fn reason(p: &Percepts<'_>, goal_state: &str, v: &Verdict) -> Option<FailureReason> {
    let st = &p.exec.stroke;
    if v.goal_reached {
        None
    } else if v.damaged && no_force_window(st) {
        Some(FailureReason::NoForceWindow)
    } else if v.damaged {
        Some(FailureReason::Damage)
    } else if let Some(r) = p.exec.failure {
        Some(r)
    } else if let Some(spilled) = v.spilled {
        Some(if spilled {
            FailureReason::Spilled
        } else {
            FailureReason::TooLittleScooped
        })
    } else if goal_state != PEELED {
        // Every skill reached its control goal but the camera does not see the goal state.
        Some(FailureReason::GoalNotSeen)
    } else if st.ticks == 0 {
        Some(FailureReason::TrajectoryFailed)
    } else if st.engaged_fraction() < 0.95 {
        Some(FailureReason::TooLittleForce)
    } else {
        // A stroke that ran to its end engaged: a flicker of the sensed contact on the way
        // (`contact_losses`) is no `contact_lost`, which is the skill's 200 ms dropout above.
        Some(FailureReason::GoalNotSeen)
    }
}

/// A gouging stroke that slid in contact with the blade felt engaged on less than this fraction
/// of it gouged before the skin broke (see [`no_force_window`]).
pub const NO_WINDOW_ENGAGED_FRACTION: f64 = 0.05;

/// Whether a gouging stroke says the individual has no force window, from the sensed stroke
/// alone: it slid in contact, yet the blade was (almost) never felt cutting. With a window
/// (F_e < F_dmg) every force that gouges also engages the blade; only flesh that yields below
/// the skin's engagement force gouges an unengaged blade. The individual is given up (it is
/// done after a damage anyway); the next individual of its class may differ, so it is tried.
pub fn no_force_window(st: &lfd_core::state::StrokeStats) -> bool {
    st.sliding_ticks > 0 && st.engaged_fraction() < NO_WINDOW_ENGAGED_FRACTION
}

/// Whether the individual has a strip left for the attempt after `attempt`, whose evaluation
/// `eval` is not folded yet.
fn next_strip_exists(
    model: &Model,
    kn: &Knowledge,
    p: &Percepts<'_>,
    attempt: &AttemptStarted,
    eval: &AttemptEvaluated,
) -> bool {
    let steps = plan::contact_steps(model, p);
    let Some(&(cstep, policy_obj)) = steps.first() else {
        return true;
    };
    let cobj = skills::slot_object(model, attempt.vegetable, Some(policy_obj))
        .unwrap_or(attempt.vegetable);
    let Some(seg) = plan::segment_of(p, cstep) else {
        return true;
    };
    let pos = skills::believed_position(kn, p, cobj);
    let rate = if p.demo.rate_hz > 0.0 {
        p.demo.rate_hz
    } else {
        30.0
    };
    let history = plan::slot_history(p, attempt.slot).chain([SelfEvaluation::of(eval)]);
    let strip = plan::StripChoice {
        used: plan::strips_used(model.spec.learning.credit, history, steps.len()),
        stroke: 0,
    };
    plan::stroke(kn, cobj, &pos, seg, rate, strip).is_some()
}
