//! How the learner uses a coach's advice (issue 28; ours, beside the paper's rule, which stays
//! the base of every coached method):
//!
//! - **A completion verdict** (`not_peeled`) overrules a goal the camera saw: the attempt is
//!   then a failure (the paper's −5), and the executor tries the vegetable again
//!   ([`overrules_goal`]; `exec::evaluate`).
//! - **A performance verdict** shapes the reward of that attempt: the paper's completion reward
//!   (+2 / −5) plus [`GOOD_REWARD`] for `good` or [`UNEVEN_REWARD`] for `uneven`, scaled by the
//!   strength (a little ½, unsaid 1, a lot 1½: [`shaping`]). The shaping never flips the sign
//!   of the base, so what the paper's rule reads from Q (penalised or not) stays the robot's.
//! - **A directional verdict** bounds the force of the cluster's next attempt, whichever
//!   vegetable it is on ([`steer`]): the method chooses as it would, and the coach's direction
//!   overrules a choice that does not go far enough its way. The bounds come from the
//!   individuals at hand (the advised attempt's vegetable and the next attempt's): another
//!   individual's gouge is no ceiling for this one. `too_light`: at least one `force_step_n` (a
//!   little ½, a lot 2) above the advised force and every failure short of damage on them, and
//!   below the gentlest force called too hard or seen damaging on them (halfway to it when the
//!   step would reach it). `too_hard`: at most between the advised force and the strongest
//!   lighter failure on them (halfway; a little ¾ of the way up, a lot ¼). An overruled
//!   attempt's choice is `ActionChoice::Coached`; its action is the set's own when one has that
//!   force, else a new one.
//! - **A partial demonstration** replaces the demonstrated stroke's trajectory (the reducer
//!   folds it into the policy's `move_with_contact` segment; `coach::partial` infers it).
//!
//! It is pure: advice and self-evaluations in, a force out.

use lfd_core::event::{Advice, AdviceGiven, CoachVerdict, Strength};

use crate::percepts::SelfEvaluation;

/// The reward a `good` adds to its attempt's completion reward (strength unsaid; ours).
pub const GOOD_REWARD: f64 = 1.0;
/// The reward an `uneven` adds (strength unsaid; ours).
pub const UNEVEN_REWARD: f64 = -1.0;

fn scale(s: Strength) -> f64 {
    match s {
        Strength::ALittle => 0.5,
        Strength::Unsaid => 1.0,
        Strength::ALot => 1.5,
    }
}

/// Whether `advice` overrules the goal the camera saw (`not_peeled`).
pub fn overrules_goal(advice: Option<&Advice>) -> bool {
    matches!(
        advice,
        Some(Advice::Verdict {
            verdict: CoachVerdict::NotPeeled,
            ..
        })
    )
}

/// What a performance verdict adds to the attempt's reward (0 for any other advice).
pub fn shaping(advice: Option<&Advice>) -> f64 {
    match advice {
        Some(Advice::Verdict {
            verdict: CoachVerdict::Good,
            strength,
        }) => GOOD_REWARD * scale(*strength),
        Some(Advice::Verdict {
            verdict: CoachVerdict::Uneven,
            strength,
        }) => UNEVEN_REWARD * scale(*strength),
        _ => 0.0,
    }
}

/// The verdict the coach gave on `attempt`, when it gave one.
fn verdict_on(advice: &[AdviceGiven], attempt: u32) -> Option<(CoachVerdict, Strength)> {
    advice
        .iter()
        .rev()
        .find(|a| a.attempt == attempt)
        .and_then(|a| match a.advice {
            Advice::Verdict { verdict, strength } => Some((verdict, strength)),
            _ => None,
        })
}

/// The force the coach's directional verdict on the cluster's last attempt makes of the
/// method's choice `method_force_n`: None when that attempt got no directional verdict or the
/// choice already goes the way the coach said. `cluster_history` is every evaluated attempt on
/// the cluster, oldest first; `step_n` the learner's `force_step_n`.
pub fn steer(
    method_force_n: f64,
    advice: &[AdviceGiven],
    cluster_history: &[SelfEvaluation],
    next_slot: lfd_core::types::Slot,
    step_n: f64,
) -> Option<f64> {
    let last = cluster_history.last()?;
    let (verdict, strength) = verdict_on(advice, last.attempt)?;
    let too_hard = |h: &SelfEvaluation| {
        h.damage_seen
            || verdict_on(advice, h.attempt).is_some_and(|(v, _)| v == CoachVerdict::TooHard)
    };
    // The bounds come from the individuals at hand: the advised attempt's and the next
    // attempt's (the same one while a vegetable has strips left). Another individual's too
    // hard is no ceiling for this one: individuals of a cluster differ.
    let at_hand = || {
        cluster_history
            .iter()
            .filter(move |h| h.slot == last.slot || h.slot == next_slot)
    };
    // The gentlest force called too hard (or seen damaging) on them.
    let ceiling = at_hand()
        .filter(|h| too_hard(h))
        .map(|h| h.target_force_n)
        .fold(f64::INFINITY, f64::min);
    // The strongest force that failed short of damage on them, below `below`.
    let floor = |below: f64| {
        at_hand()
            .filter(|h| !h.goal_reached && !too_hard(h) && h.target_force_n < below)
            .map(|h| h.target_force_n)
            .fold(0.0, f64::max)
    };
    let f = match verdict {
        CoachVerdict::TooLight => {
            let steps = match strength {
                Strength::ALittle => 0.5,
                Strength::Unsaid => 1.0,
                Strength::ALot => 2.0,
            };
            let lo = floor(f64::INFINITY).max(last.target_force_n);
            let at_least = lo + steps * step_n;
            let f = method_force_n.max(at_least);
            if f < ceiling {
                f
            } else {
                0.5 * (lo.min(ceiling) + ceiling)
            }
        }
        CoachVerdict::TooHard => {
            let hi = ceiling.min(last.target_force_n);
            let w = match strength {
                Strength::ALittle => 0.75,
                Strength::Unsaid => 0.5,
                Strength::ALot => 0.25,
            };
            let lo = floor(hi);
            method_force_n.min(lo + w * (hi - lo))
        }
        _ => return None,
    };
    ((f - method_force_n).abs() > 1e-9).then_some(f)
}

#[cfg(test)]
mod tests {
    use super::*;
    use lfd_core::event::CoachSource;

    fn eval(attempt: u32, f: f64, reached: bool, damage: bool) -> SelfEvaluation {
        SelfEvaluation {
            attempt,
            vegetable: 1,
            slot: 0,
            cluster: 0,
            action: attempt - 1,
            target_force_n: f,
            goal_reached: reached,
            reward: if reached { 2.0 } else { -5.0 },
            reason: None,
            peeled_fraction_gained: 0.0,
            mean_normal_force_n: f,
            min_normal_force_n: f,
            max_normal_force_n: f,
            std_normal_force_n: 0.0,
            contact_fraction: 1.0,
            engaged_fraction: 0.0,
            contact_losses: 0,
            stroke_ticks: 100,
            damage_seen: damage,
            next_state: 0,
            vegetable_done: false,
        }
    }

    fn said(attempt: u32, verdict: CoachVerdict, strength: Strength) -> AdviceGiven {
        AdviceGiven {
            attempt,
            source: CoachSource::Person,
            advice: Advice::Verdict { verdict, strength },
        }
    }

    #[test]
    fn too_light_goes_above_the_strongest_failure() {
        let h = [eval(1, 0.5, false, false), eval(2, 0.8, false, false)];
        let a = [said(2, CoachVerdict::TooLight, Strength::ALot)];
        // The paper rule's +0.3 N is not far enough for "a lot".
        let f = steer(1.1, &a, &h, 0, 0.3).unwrap();
        assert!((f - 1.4).abs() < 1e-12, "{f}");
        // A method that goes up by more than the coach asks is left alone; one that goes down
        // is brought up.
        let a = [said(2, CoachVerdict::TooLight, Strength::ALittle)];
        assert_eq!(steer(1.1, &a, &h, 0, 0.3), None);
        assert!((steer(0.6, &a, &h, 0, 0.3).unwrap() - 0.95).abs() < 1e-12);
    }

    #[test]
    fn another_individuals_too_hard_is_no_ceiling() {
        // Attempt 1 gouged vegetable 0 at 1.0 N; vegetable 1 was too light at 0.9 N.
        let mut other = eval(1, 1.0, false, true);
        other.slot = 0;
        let mut this = eval(2, 0.9, false, false);
        this.slot = 1;
        let h = [other, this];
        let a = [said(2, CoachVerdict::TooLight, Strength::ALittle)];
        // Not bisected towards the other individual's 1.0 N: half a step above.
        assert!((steer(0.9, &a, &h, 1, 0.3).unwrap() - 1.05).abs() < 1e-12);
    }

    #[test]
    fn too_light_stays_below_what_was_too_hard() {
        let h = [eval(1, 1.2, false, true), eval(2, 0.6, false, false)];
        let a = [said(2, CoachVerdict::TooLight, Strength::ALot)];
        // 0.6 + 0.6 reaches the 1.2 N that damaged: halfway between instead.
        assert_eq!(steer(0.9, &a, &h, 0, 0.3), None);
        assert!((steer(1.3, &a, &h, 0, 0.3).unwrap() - 0.9).abs() < 1e-12);
    }

    #[test]
    fn too_hard_goes_between_the_lighter_failure_and_it() {
        let h = [eval(1, 0.5, false, false), eval(2, 1.5, false, true)];
        let a = [said(2, CoachVerdict::TooHard, Strength::Unsaid)];
        assert!((steer(1.8, &a, &h, 0, 0.3).unwrap() - 1.0).abs() < 1e-12);
        let a = [said(2, CoachVerdict::TooHard, Strength::ALot)];
        assert!((steer(1.8, &a, &h, 0, 0.3).unwrap() - 0.75).abs() < 1e-12);
        // A method that already goes below is left alone.
        assert_eq!(steer(0.6, &a, &h, 0, 0.3), None);
    }

    #[test]
    fn other_verdicts_and_older_advice_leave_the_force_to_the_method() {
        let h = [eval(1, 0.5, false, false), eval(2, 0.8, false, false)];
        let not_peeled = [said(2, CoachVerdict::NotPeeled, Strength::Unsaid)];
        assert_eq!(steer(0.2, &not_peeled, &h, 0, 0.3), None);
        // Advice on attempt 1 does not steer the attempt after attempt 2.
        let older = [said(1, CoachVerdict::TooLight, Strength::ALot)];
        assert_eq!(steer(0.2, &older, &h, 0, 0.3), None);
        assert_eq!(steer(0.2, &[], &h, 0, 0.3), None);
    }

    #[test]
    fn performance_shapes_without_flipping_the_sign() {
        let good = Advice::Verdict {
            verdict: CoachVerdict::Good,
            strength: Strength::ALot,
        };
        let uneven = Advice::Verdict {
            verdict: CoachVerdict::Uneven,
            strength: Strength::ALot,
        };
        assert!(-5.0 + shaping(Some(&good)) < 0.0);
        assert!(2.0 + shaping(Some(&uneven)) > 0.0);
        assert_eq!(shaping(None), 0.0);
        assert!(overrules_goal(Some(&Advice::Verdict {
            verdict: CoachVerdict::NotPeeled,
            strength: Strength::Unsaid
        })));
        assert!(!overrules_goal(Some(&good)));
    }
}
