//! The learner (paper §III-D, §IV-D; DESIGN §8): the stiffness clusters, the action sets, the
//! choice of each attempt's action and the Q-learning update. It is pure: it reads the
//! learner's part of the State (tables, the vegetable's evaluated attempts) and the scenario's
//! `[learning]` table and returns facts (`ClustersAssigned`, `ActionAdded`, `QUpdated`) and
//! choices; it must not touch the world, the controllers or the State (the reducer folds what it
//! returns). Its only randomness is the exploration stream (`Stream::Explore`) at the position
//! the caller passes, and it returns the position after drawing.
//!
//! Methods (`learning.method`):
//! - `paper` — the paper's rule (§III-D): greedy towards the skill goal over a growing action
//!   set. The attempt takes the best action of the state (ties: the newest); a new action
//!   (`force_step_n` = 0.3 N above the strongest) is added and tried only when every existing
//!   action of the state has been penalised (all Q(s,·) < 0; an untried action keeps Q = 0, and a
//!   success makes it positive). After a failure on a vegetable the attempt is, with probability
//!   ε, a uniformly random existing action instead. Learning on a vegetable stops at its first
//!   success. Ties go to the newest action: actions are added in increasing force, and the
//!   paper's premise is that the most recently added (strongest) one is the most likely to
//!   complete the task. α, γ's use and ε are ours (the paper gives no values): see the README's
//!   sensitivity table.
//! - `paper_eager` — our earlier reading of the paper, kept for comparison: after any failure
//!   (a gouge included) it adds a new action with probability 1−ε, else retries a random one.
//! - `epsilon_greedy` — plain ε-greedy Q-learning over the fixed grid `grid_n` (all actions exist
//!   from the start): with ε a uniformly random action, else the best, ties broken uniformly at
//!   random (no force-ordering prior: that is what makes it the plain baseline).
//! - `fixed` — one action at `fixed_force_n`, no choice and no Q update.
//! - `oracle` — the floor, not a learner: the middle of the individual's true window
//!   (engagement and damage force), which the executor passes in `ChoiceInput::oracle_window_n`
//!   for this method only. Its failures are the world's (sensor noise, controller excursions, an
//!   individual without a window), not a learner's.
//! - `signature` (ours) — the first attempt on a vegetable exploits its cluster's proven force
//!   (the mean of the targets that reached the goal on the cluster); without a success yet, the
//!   cluster's earlier attempts stand for this vegetable. After a failure the next force comes
//!   from the failed attempts' force signatures ([`signature`]): the sensed engaged fraction and
//!   force profile, bracketed above by the cluster's damages (sensed peaks), instead of a blind
//!   +0.3 N.
//!
//! A scoop that spilled (too deep) bounds its force from above: the paper rule's and the eager
//! rule's next new action is then halfway below it ([`new_force`]), not +0.3 N.

pub mod coached;
pub mod kmeans;
pub mod signature;

use crate::percepts::SelfEvaluation;
use lfd_core::event::{ActionAdded, ActionChoice, QUpdated};
use lfd_core::scenario::{LearningSpec, Method};
use lfd_core::state::QTable;
use lfd_core::types::Skill;

use crate::rng::{Stream, StreamRng};

pub use kmeans::{assign_clusters, cluster_of, kmeans_1d};

/// The actions every cluster starts with, for `n_clusters` clusters.
pub fn initial_actions(spec: &LearningSpec, skill: Skill, n_clusters: u8) -> Vec<ActionAdded> {
    let forces: Vec<f64> = match spec.method {
        Method::Paper | Method::PaperEager | Method::Signature | Method::Oracle => {
            vec![spec.first_force_n]
        }
        Method::EpsilonGreedy => spec.grid_n.clone(),
        Method::Fixed => vec![spec.fixed_force_n],
    };
    (0..n_clusters)
        .flat_map(|cluster| {
            forces.iter().enumerate().map(move |(i, f)| ActionAdded {
                cluster,
                skill,
                action: i as u32,
                target_force_n: *f,
            })
        })
        .collect()
}

/// The reward of an attempt (paper §IV-D: +2 on reaching the goal state, −5 otherwise).
pub fn reward(spec: &LearningSpec, goal_reached: bool) -> f64 {
    if goal_reached {
        spec.reward_success
    } else {
        spec.reward_failure
    }
}

/// The Q-learning update `Q(s,a) ← Q(s,a) + α[r + γ·max_a' Q(s',a') − Q(s,a)]` on `table`
/// (cluster `cluster`). Returns None when s, s' or a is outside the table.
#[allow(clippy::too_many_arguments)]
pub fn q_update(
    table: &QTable,
    cluster: u8,
    s: u16,
    a: u32,
    r: f64,
    next_state: u16,
    alpha: f64,
    gamma: f64,
) -> Option<QUpdated> {
    let q_old = *table.q.get(s as usize)?.get(a as usize)?;
    let next_row = table.q.get(next_state as usize)?;
    let max_next = next_row.iter().copied().reduce(f64::max).unwrap_or(0.0);
    let q_new = q_old + alpha * (r + gamma * max_next - q_old);
    Some(QUpdated {
        cluster,
        state: s,
        action: a,
        reward: r,
        next_state,
        alpha,
        gamma,
        q_old,
        q_new,
    })
}

/// The best action of row `s` (ties: the newest); None for an empty row.
pub fn best_action_newest(table: &QTable, s: u16) -> Option<u32> {
    let row = table.q.get(s as usize)?;
    let mut best: Option<(u32, f64)> = None;
    for (a, q) in row.iter().enumerate() {
        if best.is_none_or(|(_, b)| *q >= b) {
            best = Some((a as u32, *q));
        }
    }
    best.map(|(a, _)| a)
}

/// The strongest action's force of a table (−∞ for an empty one).
fn strongest(table: &QTable) -> f64 {
    table
        .actions
        .iter()
        .map(|a| a.target_force_n)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The force of the paper rule's new action: `force_step_n` above the strongest, unless this
/// vegetable's attempts say a force was too much in a way the robot can see the direction of —
/// a scoop that spilled — then halfway between the strongest attempt below it that lifted too
/// little (0 without one) and the gentlest that spilled. (Ours, beside the paper: its rule only
/// ever adds force, and its task only ever failed with too little; a damaged vegetable is done
/// anyway, so this never applies to peeling.)
fn new_force(spec: &LearningSpec, table: &QTable, history: &[SelfEvaluation]) -> f64 {
    use lfd_core::types::FailureReason::{Spilled, TooLittleScooped};
    let spilled = history
        .iter()
        .filter(|h| h.reason == Some(Spilled))
        .map(|h| h.target_force_n)
        .fold(f64::INFINITY, f64::min);
    if !spilled.is_finite() {
        return strongest(table) + spec.force_step_n;
    }
    let little = history
        .iter()
        .filter(|h| h.reason == Some(TooLittleScooped) && h.target_force_n < spilled)
        .map(|h| h.target_force_n)
        .fold(0.0, f64::max);
    0.5 * (little + spilled)
}

/// What the learner needs to choose an attempt's action.
#[derive(Debug, Clone)]
pub struct ChoiceInput<'a> {
    pub spec: &'a LearningSpec,
    /// The skill whose action is learnt (the contact skill).
    pub skill: Skill,
    pub cluster: u8,
    pub table: &'a QTable,
    /// The attempt's Q-learning state.
    pub s: u16,
    /// This vegetable's evaluated attempts, oldest first (empty: its first attempt).
    pub history: &'a [SelfEvaluation],
    /// Every evaluated attempt on the cluster's vegetables, oldest first.
    pub cluster_history: &'a [SelfEvaluation],
    pub seed: u64,
    /// The exploration stream's word position before the choice.
    pub rng_explore_word_pos: u128,
    /// The database's a-priori class values for the signature rule (G_c·w per scene object,
    /// this vegetable's object and its class's individual spread) and the run's attempts.
    pub prior: signature::Prior<'a>,
    /// `Method::Oracle` only: the individual's true (engagement, damage) force, N. The executor
    /// fills it for that method alone; every learner gets None.
    pub oracle_window_n: Option<(f64, f64)>,
    /// The run's slot of the vegetable this attempt is on.
    pub slot: lfd_core::types::Slot,
    /// What the coach said so far (empty without a coach): a directional verdict on the
    /// cluster's last attempt sets this attempt's force ([`coached`]).
    pub advice: &'a [lfd_core::event::AdviceGiven],
}

/// The learner's choice of an attempt's action.
#[derive(Debug, Clone, PartialEq)]
pub struct Choice {
    /// A new action to add to the cluster's set before the attempt starts.
    pub added: Option<ActionAdded>,
    pub action: u32,
    pub target_force_n: f64,
    pub choice: ActionChoice,
    /// The exploration stream's word position after the choice.
    pub rng_explore_word_pos: u128,
}

/// Why the learner cannot choose (the table is empty: the initial actions were not added).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LearnError {
    #[error(
        "cluster {cluster}: the action set is empty (the initial ActionAdded facts are missing)"
    )]
    EmptyTable { cluster: u8 },
    #[error("cluster {cluster}: no Q row for state {s}")]
    NoState { cluster: u8, s: u16 },
}

/// Whether the policy has a skill whose contact force the learner learns (move with contact,
/// scoop). A policy without one (a pick-and-place) has no force to explore: its attempts
/// repeat it ([`repeat`]).
pub fn learns_force(steps: &[lfd_core::event::PolicyStep]) -> bool {
    steps
        .iter()
        .any(|s| matches!(s.skill, Skill::MoveWithContact | Skill::Scoop))
}

/// The choice of an attempt of a policy without a force to learn: action 0 again, no target
/// force, no exploration draw.
pub fn repeat(rng_explore_word_pos: u128) -> Choice {
    Choice {
        added: None,
        action: 0,
        target_force_n: 0.0,
        choice: ActionChoice::Repeat,
        rng_explore_word_pos,
    }
}

/// Chooses the action of the next attempt.
pub fn choose(input: &ChoiceInput<'_>) -> Result<Choice, LearnError> {
    let ChoiceInput {
        spec,
        table,
        cluster,
        s,
        ..
    } = *input;
    let n = table.actions.len() as u32;
    if n == 0 {
        return Err(LearnError::EmptyTable { cluster });
    }
    if table
        .q
        .get(s as usize)
        .is_none_or(|row| row.len() as u32 != n)
    {
        return Err(LearnError::NoState { cluster, s });
    }
    let mut rng = StreamRng::at(input.seed, Stream::Explore, input.rng_explore_word_pos);
    let force = |a: u32| table.actions[a as usize].target_force_n;
    let pick = |action: u32, choice: ActionChoice, rng: &StreamRng| Choice {
        added: None,
        action,
        target_force_n: force(action),
        choice,
        rng_explore_word_pos: rng.word_pos(),
    };
    let add = |f: f64, choice: ActionChoice, rng: &StreamRng| Choice {
        added: Some(ActionAdded {
            cluster,
            skill: input.skill,
            action: n,
            target_force_n: f,
        }),
        action: n,
        target_force_n: f,
        choice,
        rng_explore_word_pos: rng.word_pos(),
    };
    let first_on_vegetable = input.history.is_empty();
    let by_method = choose_by_method(input, &mut rng, pick, add, first_on_vegetable);
    // The coach's direction bounds the method's choice ([`coached`]); a method that learns
    // nothing (fixed, the oracle) is not steered.
    let learns = !matches!(spec.method, Method::Fixed | Method::Oracle);
    let steered = coached::steer(
        by_method.target_force_n,
        input.advice,
        input.cluster_history,
        input.slot,
        spec.force_step_n,
    )
    .filter(|f| learns && f.is_finite() && *f > 0.0);
    let Some(f) = steered else {
        return Ok(by_method);
    };
    Ok(
        match table
            .actions
            .iter()
            .position(|x| (x.target_force_n - f).abs() < 1e-9)
        {
            Some(a) => pick(a as u32, ActionChoice::Coached, &rng),
            None => add(f, ActionChoice::Coached, &rng),
        },
    )
}

/// The method's own choice (every method's rule, before any coach).
fn choose_by_method(
    input: &ChoiceInput<'_>,
    rng: &mut StreamRng,
    pick: impl Fn(u32, ActionChoice, &StreamRng) -> Choice,
    add: impl Fn(f64, ActionChoice, &StreamRng) -> Choice,
    first_on_vegetable: bool,
) -> Choice {
    let ChoiceInput { spec, table, s, .. } = *input;
    let n = table.actions.len() as u32;
    match spec.method {
        Method::Fixed => pick(0, ActionChoice::Fixed, rng),
        Method::EpsilonGreedy => {
            if rng.chance(spec.epsilon) {
                let a = rng.below(n);
                pick(a, ActionChoice::ExploreRandom, rng)
            } else {
                let row = &table.q[s as usize];
                let best = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                let ties: Vec<u32> = (0..n).filter(|a| row[*a as usize] == best).collect();
                let a = if ties.len() > 1 {
                    ties[rng.below(ties.len() as u32) as usize]
                } else {
                    ties[0]
                };
                pick(a, ActionChoice::Exploit, rng)
            }
        }
        Method::Paper => {
            if !first_on_vegetable && rng.chance(spec.epsilon) {
                let a = rng.below(n);
                pick(a, ActionChoice::ExploreRandom, rng)
            } else {
                let row = &table.q[s as usize];
                match best_action_newest(table, s) {
                    Some(a) if row[a as usize] >= 0.0 => pick(a, ActionChoice::Exploit, rng),
                    // Every action of the state is penalised: the paper's new action.
                    _ => add(
                        new_force(spec, table, input.history),
                        ActionChoice::ExploreNew,
                        rng,
                    ),
                }
            }
        }
        Method::PaperEager if first_on_vegetable => {
            let a = best_action_newest(table, s).unwrap_or(0);
            pick(a, ActionChoice::Exploit, rng)
        }
        Method::PaperEager => {
            if rng.chance(spec.epsilon) {
                let a = rng.below(n);
                pick(a, ActionChoice::ExploreRandom, rng)
            } else {
                add(
                    new_force(spec, table, input.history),
                    ActionChoice::ExploreNew,
                    rng,
                )
            }
        }
        Method::Oracle => {
            let f = input
                .oracle_window_n
                .map_or(spec.first_force_n, |(engage, damage)| {
                    0.5 * (engage + damage)
                });
            match table
                .actions
                .iter()
                .position(|x| (x.target_force_n - f).abs() < 1e-12)
            {
                Some(a) => pick(a as u32, ActionChoice::Exploit, rng),
                None => add(f, ActionChoice::Exploit, rng),
            }
        }
        Method::Signature => {
            match signature::choose(
                table,
                s,
                input.history,
                input.cluster_history,
                spec.force_step_n,
                &input.prior,
            ) {
                signature::SignatureChoice::Existing(a) => {
                    let c = if first_on_vegetable {
                        ActionChoice::Exploit
                    } else {
                        ActionChoice::ExploreRandom
                    };
                    pick(a, c, rng)
                }
                signature::SignatureChoice::New(f) => add(f, ActionChoice::ExploreNew, rng),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(forces: &[f64], q: &[f64]) -> QTable {
        QTable::move_with_contact(forces, vec![q.to_vec(), vec![0.0; q.len()]])
    }

    #[test]
    fn q_update_is_the_bellman_step() {
        let t = table(&[0.5, 0.8], &[-2.5, 0.0]);
        let u = q_update(&t, 0, 0, 0, -5.0, 0, 0.5, 0.3).unwrap();
        // −2.5 + 0.5·(−5 + 0.3·max(−2.5, 0) − (−2.5)) = −2.5 + 0.5·(−2.5) = −3.75
        assert_eq!(u.q_new, -3.75);
        assert_eq!(u.q_old, -2.5);
        assert!(q_update(&t, 0, 2, 0, 1.0, 0, 0.5, 0.3).is_none());
    }

    #[test]
    fn ties_go_to_the_newest() {
        let t = table(&[0.5, 0.8, 1.1], &[0.0, -1.0, 0.0]);
        assert_eq!(best_action_newest(&t, 0), Some(2));
    }
}
