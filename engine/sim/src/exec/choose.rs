//! Choose: what the executor does next — the learner's action for a new attempt on the
//! vegetable on the board (`ActionAdded` when it explores a new force, then `AttemptStarted`),
//! and within an attempt the skill that runs next (the policy's next step, visual servoing
//! inserted before a grasp, or the closing retract). It owns these two choices; it must not run a skill's tick, judge an attempt or
//! update Q.

use crate::knowledge::Knowledge;
use crate::percepts::{Percepts, SelfEvaluation};
use lfd_core::event::{AttemptStarted, ClustersAssigned, Event, PolicyInferred, SkillStarted};
use lfd_core::scenario::ObjectKind;
use lfd_core::types::{ObjectId, Skill};
use lfd_core::Model;

use super::batch::Batch;
use super::perceive::OnBoard;
use crate::learn::{self, kmeans};
use crate::skills;

/// The skill whose force the learner chooses: the policy's first contact skill.
pub fn learned_skill(p: &Percepts<'_>) -> Skill {
    p.inference
        .policy
        .as_ref()
        .and_then(|p| {
            p.steps
                .iter()
                .find(|s| matches!(s.skill, Skill::MoveWithContact | Skill::Scoop))
        })
        .map_or(Skill::MoveWithContact, |s| s.skill)
}

/// The index of the Q state labelled `label`.
pub(super) fn state_index(clusters: &ClustersAssigned, label: &str) -> Option<u16> {
    clusters
        .state_labels
        .iter()
        .position(|l| l == label)
        .map(|i| i as u16)
}

/// Every evaluated attempt on the cluster's vegetables, oldest first.
pub fn cluster_attempts(p: &Percepts<'_>, cluster: u8) -> Vec<SelfEvaluation> {
    p.learner
        .attempts
        .iter()
        .filter(|a| a.cluster == cluster)
        .collect()
}

/// Pushes the learner's choice for the next attempt on `veg` (`ActionAdded`?, `AttemptStarted`);
/// Err (the `RunFinished`'s reason) when the vegetable has no cluster or Q table. `oracle` is
/// the individual's true force window, handed by the house to `Method::Oracle` alone.
#[allow(clippy::too_many_arguments)]
pub(super) fn start_attempt(
    model: &Model,
    kn: &Knowledge,
    p: &Percepts<'_>,
    policy: &PolicyInferred,
    clusters: &ClustersAssigned,
    veg: &OnBoard<'_>,
    oracle: Option<(f64, f64)>,
    batch: &mut Batch<'_>,
) -> Result<(), String> {
    let (class, object) = (veg.class, veg.object);
    // A task on an object that is not produce (a pick-and-place, a scoop) has no stiffness
    // cluster: it learns in cluster 0's table.
    let produce = model.object(object).class.kind == ObjectKind::Produce;
    let cluster = match kmeans::cluster_of(clusters, class) {
        Some(c) => c,
        None if !produce => 0,
        None => return Err(format!("vegetable class `{class}` is not in the stiffness clusters (it has no youngs_modulus_pa)")),
    };
    let initial = model.object(object).class.initial_state().to_string();
    let s = state_index(clusters, &initial).unwrap_or(0);
    let slot = p.exec.slot;
    let history: Vec<_> = p
        .learner
        .attempts
        .iter()
        .filter(|a| a.slot == slot)
        .collect();
    let Some(table) = p.learner.tables.get(cluster as usize) else {
        return Err(format!("no Q table for cluster {cluster}"));
    };
    let resistance_n = database_resistances(model, kn);
    let run: Vec<SelfEvaluation> = p.learner.attempts.iter().collect();
    let input = learn::ChoiceInput {
        spec: &model.spec.learning,
        skill: learned_skill(p),
        cluster,
        table,
        s,
        history: &history,
        cluster_history: &cluster_attempts(p, cluster),
        seed: p.seed,
        rng_explore_word_pos: p.rng_explore,
        oracle_window_n: oracle,
        advice: &p.coach.advice,
        slot,
        prior: learn::signature::Prior {
            run: &run,
            resistance_n: &resistance_n,
            object,
            spread: kn.produce(object).map_or(0.0, |pm| pm.individual_spread),
        },
    };
    // A policy without a force skill has no force to learn: its attempts repeat it.
    let choice = if learn::learns_force(&policy.steps) {
        learn::choose(&input).map_err(|e| e.to_string())?
    } else {
        learn::repeat(p.rng_explore)
    };
    if let Some(a) = choice.added.clone() {
        batch.push(Event::ActionAdded(a));
    }
    batch.push(Event::AttemptStarted(AttemptStarted {
        attempt: p.exec.attempts_started + 1,
        vegetable: object,
        slot,
        slot_attempt: p.exec.slot_attempts + 1,
        cluster,
        action: choice.action,
        target_force_n: choice.target_force_n,
        choice: choice.choice,
        state: s,
        rng_explore_word_pos: choice.rng_explore_word_pos,
    }));
    Ok(())
}

/// The object database's cutting resistance G_c·w of every scene object (0: not produce): class
/// values, the a-priori knowledge the controller's engagement sensing uses too.
fn database_resistances(model: &Model, kn: &Knowledge) -> Vec<f64> {
    (0..model.objects.len() as ObjectId)
        .map(|o| kn.produce(o).map_or(0.0, |pm| pm.cutting_resistance_n))
        .collect()
}

/// The skill that runs for policy step `step` (its `skill`, on `object`): visual servoing,
/// inserted before it, when the step is a grasp, servoing is allowed and the camera sees the
/// object away from where the approach took the hand ([`skills::servo_before_grasp`]); the
/// step's own skill else. The reducer leaves the step to run after an inserted servo.
fn servo_or(
    model: &Model,
    kn: &Knowledge,
    p: &Percepts<'_>,
    step: u32,
    skill: Skill,
    object: Option<ObjectId>,
) -> Skill {
    let servo = skill == Skill::Grasp
        && model.spec.execution.visual_servoing
        && skills::servo_before_grasp(model, kn, p, step, object);
    if servo {
        Skill::VisualServoing
    } else {
        skill
    }
}

/// The `SkillStarted` of the attempt's next skill: the policy's next step unless a skill
/// failed (or visual servoing inserted before a grasp), then the closing retract; None when the
/// closing retract has ended (the attempt is to be evaluated).
pub(super) fn next_skill(
    model: &Model,
    kn: &Knowledge,
    p: &Percepts<'_>,
    policy: &PolicyInferred,
    attempt: &AttemptStarted,
) -> Option<SkillStarted> {
    let n_steps = policy.steps.len() as u32;
    let next = p.exec.next_step;
    if p.exec.failure.is_none() && next < n_steps {
        let step = &policy.steps[next as usize];
        let object = skills::slot_object(model, attempt.vegetable, step.object);
        let force = attempt.target_force_n;
        let skill = servo_or(model, kn, p, next, step.skill, object);
        return Some(skills::start(
            model, kn, p, next, skill, object, false, force,
        ));
    }
    if p.exec.retracted {
        return None;
    }
    let after = next.min(n_steps.saturating_sub(1));
    let obj = skills::slot_object(
        model,
        attempt.vegetable,
        policy.steps.get(after as usize).and_then(|s| s.object),
    )
    .or(Some(attempt.vegetable));
    Some(skills::start(
        model,
        kn,
        p,
        after,
        Skill::Retract,
        obj,
        true,
        0.0,
    ))
}
