//! Our exploration rule (`learning.method = "signature"`): the next target force from the force
//! signatures of a vegetable's failed attempts, instead of the paper's blind +0.3 N. It owns the
//! rule only; it reads the evaluated attempts (what the robot sensed: F/T statistics during the
//! stroke, the sensed engaged fraction, the camera's verdicts), never the world's truth.
//!
//! The evidence and what it implies, with the blade engaging when the normal force exceeds the
//! (unknown) engagement force F_e and the flesh gouging above the (unknown) damage force F_dmg:
//! - **Partly engaged** (0 < e < 1, sensed): the stroke's normal force samples are ≈ N(F̄, σ), so
//!   F_e ≈ F̄ + σ·Φ⁻¹(1 − e): the force quantile at the engaged fraction. The next target is
//!   F_e + z·σ, which engages ≈ Φ(z) = 98% of the stroke (z = 2).
//! - **Never engaged** (e = 0): F_e is above the largest sensed force P_max of the stroke, so no
//!   target below P_max + z·σ can engage most of a stroke: that is the next target (the least
//!   force consistent with the evidence), at least one paper step above the last target.
//! - **Damage** (the camera saw gouged flesh): F_dmg ≤ that attempt's P_max, so every target at
//!   or above the damaging target is excluded; the next target bisects the bracket between the
//!   strongest failing-too-low target and the weakest damaging one whenever the rule above would
//!   leave it. The paper's rule only ever adds force, so after a damage it damages again.
//! - **Engaged but too little peeled** (e ≈ 1, gain below the goal): force was not the limit;
//!   one paper step up (a deeper cut peels a wider strip).

use lfd_core::event::AttemptEvaluated;
use lfd_core::state::QTable;
use lfd_core::types::FailureReason;

/// The engaged-fraction margin: the next target engages ≈ Φ(Z) of the stroke.
pub const Z_MARGIN: f64 = 2.0;

/// The smallest force spread the rule assumes (N): the F/T noise alone is ±0.2 N (paper), ≈ 2σ.
pub const SIGMA_FLOOR_N: f64 = 0.1;

/// An engaged fraction at or above this counts as fully engaged.
pub const FULLY_ENGAGED: f64 = 0.98;

/// Whether an evaluated attempt damaged the vegetable (as the robot saw it).
pub fn damaged(h: &AttemptEvaluated) -> bool {
    h.damage_seen || h.reason == Some(FailureReason::Damage)
}

/// The lowest target among the damaging attempts (∞ without one).
pub fn damage_bound(attempts: &[AttemptEvaluated]) -> f64 {
    attempts
        .iter()
        .filter(|h| damaged(h))
        .map(|h| h.target_force_n)
        .fold(f64::INFINITY, f64::min)
}

/// What the rule chooses: an existing action, or a new one at a force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SignatureChoice {
    Existing(u32),
    New(f64),
}

/// The choice for an attempt: on a vegetable's first attempt the best action of the table
/// (ties: the newest) among those below the cluster's damage bound (a force that gouged one
/// individual of the cluster is not exploited again), else a new action just below the bound;
/// after a failure the force from [`next_force`].
pub fn choose(
    table: &QTable,
    s: u16,
    vegetable: &[AttemptEvaluated],
    cluster: &[AttemptEvaluated],
    step_n: f64,
) -> SignatureChoice {
    let hi = damage_bound(cluster);
    let floor = step_n / 3.0;
    if vegetable.is_empty() {
        let row = table.q.get(s as usize);
        let mut best: Option<(u32, f64)> = None;
        for (a, act) in table.actions.iter().enumerate() {
            if act.target_force_n >= hi - floor {
                continue;
            }
            let q = row.and_then(|r| r.get(a)).copied().unwrap_or(0.0);
            if best.is_none_or(|(_, b)| q >= b) {
                best = Some((a as u32, q));
            }
        }
        return match best {
            Some((a, _)) => SignatureChoice::Existing(a),
            None => SignatureChoice::New((hi - step_n).max(floor)),
        };
    }
    SignatureChoice::New(next_force(vegetable, hi, step_n))
}

/// The next target force after the failed attempts `history` (oldest first) of one vegetable,
/// below the damage bound `hi` (∞ without one); `step_n` is the paper's increment (the
/// resolution under the sensor noise).
pub fn next_force(history: &[AttemptEvaluated], hi: f64, step_n: f64) -> f64 {
    let floor = step_n / 3.0;
    let lo = history
        .iter()
        .filter(|h| !damaged(h))
        .map(|h| h.target_force_n)
        .fold(0.0, f64::max);
    let hi = hi.min(damage_bound(history));
    let Some(last) = history.last() else {
        return step_n;
    };
    let sigma = |h: &AttemptEvaluated| h.std_normal_force_n.max(SIGMA_FLOOR_N);
    // The most recent partly engaged stroke gives the quantile estimate of F_e.
    let quantile = history.iter().rev().find(|h| {
        h.contact_fraction > 0.0 && h.engaged_fraction > 0.0 && h.engaged_fraction < FULLY_ENGAGED
    });
    let mut candidate = if let Some(h) = quantile {
        let fe = h.mean_normal_force_n + sigma(h) * inverse_normal_cdf(1.0 - h.engaged_fraction);
        fe + Z_MARGIN * sigma(h)
    } else if !damaged(last) && last.engaged_fraction >= FULLY_ENGAGED {
        // Engaged all along yet short of the goal gain: force was not what limited it.
        last.target_force_n + step_n
    } else {
        // Never engaged (or damaged without a partial stroke): F_e > every sensed force so far.
        let pmax = history
            .iter()
            .filter(|h| !damaged(h))
            .map(|h| h.max_normal_force_n + Z_MARGIN * sigma(h))
            .fold(0.0, f64::max);
        pmax.max(lo + step_n)
    };
    if candidate <= lo {
        candidate = lo + floor;
    }
    if candidate >= hi - floor {
        // Inside the bracket (lo, hi): bisect. Without a failing-too-low attempt below the
        // damage, back off by the damaging target's spread.
        candidate = if lo > 0.0 {
            0.5 * (lo + hi)
        } else {
            (hi - Z_MARGIN * sigma(last)).max(0.5 * hi)
        };
    }
    candidate.max(floor)
}

/// Φ⁻¹(p) for p in (0, 1) (Acklam's rational approximation, relative error < 1.2·10⁻⁹); clamps
/// p to [10⁻¹², 1 − 10⁻¹²].
pub fn inverse_normal_cdf(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let p = p.clamp(1e-12, 1.0 - 1e-12);
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail(libm::sqrt(-2.0 * libm::log(p)))
    } else if p > 1.0 - 0.02425 {
        -tail(libm::sqrt(-2.0 * libm::log(1.0 - p)))
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn failed(target: f64, mean: f64, max: f64, engaged: f64, damage: bool) -> AttemptEvaluated {
        AttemptEvaluated {
            attempt: 1,
            vegetable: 0,
            vegetable_index: 0,
            cluster: 0,
            action: 0,
            target_force_n: target,
            goal_reached: false,
            goal_reached_true: false,
            reward: -5.0,
            reason: Some(if damage {
                FailureReason::Damage
            } else {
                FailureReason::TooLittleForce
            }),
            peeled_fraction_gained: 0.0,
            mean_normal_force_n: mean,
            min_normal_force_n: mean - 0.3,
            max_normal_force_n: max,
            std_normal_force_n: 0.1,
            contact_fraction: 1.0,
            engaged_fraction: engaged,
            contact_losses: 0,
            stroke_ticks: 2000,
            damage_seen: damage,
            damaged_true: damage,
            s_next: 0,
            vegetable_done: false,
        }
    }

    #[test]
    fn inverse_cdf_matches_known_quantiles() {
        assert!(inverse_normal_cdf(0.5).abs() < 1e-9);
        assert!((inverse_normal_cdf(0.975) - 1.959_963_985).abs() < 1e-8);
        assert!((inverse_normal_cdf(0.001) + 3.090_232_306).abs() < 1e-8);
    }

    #[test]
    fn never_engaged_jumps_past_the_largest_sensed_force() {
        let f = next_force(&[failed(0.5, 0.5, 0.85, 0.0, false)], f64::INFINITY, 0.3);
        assert!((f - 1.05).abs() < 1e-12, "{f}");
    }

    #[test]
    fn partial_engagement_targets_the_quantile_plus_margin() {
        // Half engaged at a mean of 1.0 N: F_e ≈ 1.0, next ≈ 1.0 + 2·0.1.
        let f = next_force(&[failed(1.0, 1.0, 1.35, 0.5, false)], f64::INFINITY, 0.3);
        assert!((f - 1.2).abs() < 1e-9, "{f}");
    }

    #[test]
    fn damage_bisects_the_bracket() {
        let h = [
            failed(1.0, 1.0, 1.3, 0.0, false),
            failed(2.0, 2.0, 2.3, 1.0, true),
        ];
        let f = next_force(&h, f64::INFINITY, 0.3);
        assert!((f - 1.5).abs() < 1e-12, "{f}");
    }
}
