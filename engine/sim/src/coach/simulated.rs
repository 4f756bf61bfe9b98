//! The simulated coach (`--coach sim[:ERROR]`): a person who watches the vegetable and judges
//! each attempt from the world's truth — gouged (`too_hard`), peeled (`good`), not peeled with
//! a force below the individual's engagement force (`too_light`) or for another reason
//! (`not_peeled`; also when the arm never brought the tool to its stroke) — and who is wrong
//! with probability ERROR (then one of the other verdicts,
//! uniformly, without a strength). For a task that is an amount (a scoop), material on the
//! table is `too_hard` and too little in the cup `too_light`. It reads the truth because a
//! coach is the house's; only its verdict reaches the robot.

use lfd_core::event::{Advice, AdviceGiven, CoachSource, CoachVerdict, Strength};

use super::{Asked, Coach, CoachError};
use crate::rng::{Stream, StreamRng};

/// Words of the coach stream per attempt (one ChaCha block): attempt k draws from word 16·k.
const WORDS_PER_ATTEMPT: u128 = 16;

/// A force this far below the engagement force (or above the damage force), as a fraction of
/// it, is `a_lot` too light (too hard); nearer, `a_little`.
const A_LOT_FRACTION: f64 = 0.25;

/// The simulated coach, wrong with probability `error`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Simulated {
    pub error: f64,
}

impl Simulated {
    /// The coach's truthful verdict on the attempt of `asked`.
    pub fn truthful(asked: &Asked<'_>) -> (CoachVerdict, Strength) {
        let e = asked.evaluation;
        let state = asked.state;
        let force = asked.attempt.target_force_n;
        let individual = state
            .objects
            .get(e.vegetable as usize)
            .and_then(|o| o.individual.as_ref());
        let strength = |off: f64, scale: f64| {
            if off > A_LOT_FRACTION * scale {
                Strength::ALot
            } else {
                Strength::ALittle
            }
        };
        if e.damaged_true {
            let over =
                individual.map_or((0.0, 1.0), |i| (force - i.damage_force_n, i.damage_force_n));
            return (CoachVerdict::TooHard, strength(over.0, over.1));
        }
        if e.goal_reached_true {
            return (CoachVerdict::Good, Strength::Unsaid);
        }
        // An arm that never brought the tool to its stroke (a skill failed on the way, or the
        // contact dropped out) tells nothing about the force: the coach sees it not peel.
        use lfd_core::types::FailureReason::{
            ContactLost, GraspFailed, ObjectNotFound, TrajectoryFailed,
        };
        if matches!(
            e.reason,
            Some(TrajectoryFailed | GraspFailed | ObjectNotFound | ContactLost)
        ) {
            return (CoachVerdict::NotPeeled, Strength::Unsaid);
        }
        match individual {
            Some(i) if force < i.engage_force_n => (
                CoachVerdict::TooLight,
                strength(i.engage_force_n - force, i.engage_force_n),
            ),
            Some(_) => (CoachVerdict::NotPeeled, Strength::Unsaid),
            None => {
                let spilled: f64 = state.objects.iter().map(|o| o.spilled_m3).sum::<f64>()
                    - state.exec.true_spilled_at_attempt_m3;
                if spilled > 0.0 {
                    (CoachVerdict::TooHard, Strength::Unsaid)
                } else {
                    (CoachVerdict::TooLight, Strength::Unsaid)
                }
            }
        }
    }
}

impl Coach for Simulated {
    fn advise(&mut self, asked: &Asked<'_>) -> Result<AdviceGiven, CoachError> {
        let attempt = asked.attempt.attempt;
        let (truth, strength) = Self::truthful(asked);
        let mut rng = StreamRng::at(
            asked.state.seed,
            Stream::Coach,
            u128::from(attempt) * WORDS_PER_ATTEMPT,
        );
        let (verdict, strength) = if rng.chance(self.error) {
            let others: Vec<CoachVerdict> = CoachVerdict::ALL
                .into_iter()
                .filter(|v| *v != truth)
                .collect();
            (
                others[rng.below(others.len() as u32) as usize],
                Strength::Unsaid,
            )
        } else {
            (truth, strength)
        };
        Ok(AdviceGiven {
            attempt,
            source: CoachSource::Simulated { error: self.error },
            advice: Advice::Verdict { verdict, strength },
        })
    }
}
