//! The sines and cosines of the joint angles, memoised. One 1 ms tick evaluates the same
//! configuration several times (the world's ABA and forward kinematics, the controller's
//! kinematics, `M(q)` and `g(q)`), and `libm::sincos` was ≈ 7% of the simulation thread. This
//! module owns a per-thread memo of the last two configurations seen, for the full angles (the
//! spatial transforms) and for the half angles (the quaternions), keyed on the exact bits of `q`.
//!
//! A hit returns the very numbers `libm::sincos` returned for those bits, so results are
//! bit-identical with or without the memo (tested). The memo is scratch, not State: it holds
//! nothing a run depends on, and it must not be read for anything but these values.

use std::cell::RefCell;

use super::chain::DOF;

/// `sin` and `cos` of every joint's angle (or half angle), joint by joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct JointTrig {
    pub sin: [f64; DOF],
    pub cos: [f64; DOF],
}

impl JointTrig {
    /// `sincos(scale·qᵢ)` for every joint, computed (no memo).
    fn compute(q: &[f64; DOF], scale: f64) -> JointTrig {
        let sc = q.map(|x| libm::sincos(scale * x));
        JointTrig {
            sin: sc.map(|(s, _)| s),
            cos: sc.map(|(_, c)| c),
        }
    }
}

/// Two slots per angle kind, most recent first: a tick alternates between the measured
/// configuration and the controller's set-point, so one slot would miss every time.
#[derive(Clone, Copy)]
struct Slots {
    keys: [Option<[u64; DOF]>; 2],
    values: [JointTrig; 2],
}

impl Slots {
    const EMPTY: Slots = Slots {
        keys: [None, None],
        values: [JointTrig {
            sin: [0.0; DOF],
            cos: [0.0; DOF],
        }; 2],
    };

    fn get(&mut self, q: &[f64; DOF], scale: f64) -> JointTrig {
        let key = q.map(f64::to_bits);
        if self.keys[0] == Some(key) {
            return self.values[0];
        }
        if self.keys[1] == Some(key) {
            self.keys.swap(0, 1);
            self.values.swap(0, 1);
            return self.values[0];
        }
        let t = JointTrig::compute(q, scale);
        self.keys = [Some(key), self.keys[0]];
        self.values = [t, self.values[0]];
        t
    }
}

thread_local! {
    /// [full angles, half angles].
    static MEMO: RefCell<[Slots; 2]> = const { RefCell::new([Slots::EMPTY; 2]) };
}

/// `sincos(qᵢ)` for every joint.
pub(crate) fn full(q: &[f64; DOF]) -> JointTrig {
    MEMO.with_borrow_mut(|m| m[0].get(q, 1.0))
}

/// `sincos(qᵢ / 2)` for every joint (the joint quaternions).
pub(crate) fn half(q: &[f64; DOF]) -> JointTrig {
    MEMO.with_borrow_mut(|m| m[1].get(q, 0.5))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn direct(q: &[f64; DOF], scale: f64) -> JointTrig {
        JointTrig::compute(q, scale)
    }

    #[test]
    fn hits_and_misses_give_the_computed_bits() {
        let a = [0.1, -0.7, 1.3, 2.9, -3.1, 0.0, 1e-9];
        let b = [0.2, -0.6, 1.2, 2.8, -3.0, 0.1, -1e-9];
        let c = [-0.0, 0.6, 4.0, -2.8, 3.0, 0.3, 7.0];
        // Miss, miss, hit in slot 1, hit in slot 0, miss evicting the oldest, then the evicted one.
        for q in [&a, &b, &a, &a, &c, &b, &a, &c] {
            assert_eq!(full(q), direct(q, 1.0));
            assert_eq!(half(q), direct(q, 0.5));
        }
        // −0.0 and 0.0 are different keys but (here) the same values: the memo must not confuse
        // configurations that compare equal as floats.
        let mut z = a;
        z[5] = -0.0;
        assert_eq!(full(&z).sin[5].to_bits(), (-0.0f64).to_bits());
        assert_eq!(full(&a).sin[5].to_bits(), 0.0f64.to_bits());
    }

    #[test]
    fn memo_is_per_angle_kind() {
        let q = [0.5; DOF];
        let f = full(&q);
        let h = half(&q);
        assert_ne!(f, h);
        assert_eq!(f.sin[0], libm::sincos(0.5).0);
        assert_eq!(h.sin[0], libm::sincos(0.25).0);
    }
}
