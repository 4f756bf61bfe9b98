//! One fixed time step of the arm: torque limits, passive joint torques (viscous damping and
//! offload springs), forward dynamics (ABA), semi-implicit Euler and hard joint stops. It owns
//! [`ArmState`] and [`step`]; it must not do control (callers pass the commanded torque), contact
//! (callers pass the tip wrench), I/O or logging, must not allocate, and must be a pure,
//! deterministic function of its inputs.
//!
//! One step, in this order:
//! 1. `τ_motor = clamp(τ_cmd, −effort, +effort)` per joint (a NaN command counts as 0).
//! 2. `τ_passive = −damping·q̇ + τ_spring(q)`; passive torques are not subject to the effort
//!    limit (the spring and the friction are not the motor).
//! 3. `q̈ = ABA(q, q̇, τ_motor + τ_passive, tip wrench)`.
//! 4. Semi-implicit (symplectic) Euler: `q̇ += dt·q̈`, then `q += dt·q̇` (the new q̇).
//! 5. Hard stops: a q beyond a limit is clamped to it and the velocity component pushing
//!    outward is zeroed (an inelastic stop). Velocity limits are not enforced here; they are
//!    for the controllers.
//!
//! Damping is explicit, as specified; it stays stable while `dt·damping < 2·D` with `D` the
//! articulated inertia about the joint axis. The bare Baxter wrist w2 (D ≈ 5.7e-4 kg·m²) gives
//! `dt·b/D ≈ 1.23` at 1 kHz: stable, but its damped velocity alternates sign tick to tick; with the
//! hand payload (D ≈ 4.4e-3 kg·m²) it is 0.16. Energy is not exactly conserved by this scheme
//! (M depends on q); see the drift test in tests/src/physics.rs.
//!
//! **Baxter s1 gravity offload.** At q = 0 the nominal arm needs ≈ 52.9 N·m on s1 against
//! gravity, above the 50 N·m effort limit, so the real robot offloads s1 with springs. We model
//! it as a torsion spring on s1, `τ_spring = τ_offset − k·(q_s1 − q0)` with `q0 = 0`,
//! `τ_offset = g_s1(q = 0)` of the nominal (no payload) model, so the spring exactly cancels s1's
//! gravity torque at q = 0; built by
//! `Arm::with_gravity_offload("right_s1", BAXTER_S1_OFFLOAD_STIFFNESS)`. The stiffness
//! `k = 15 N·m/rad` is the minimax linear fit of `g_s1(q_s1)` (other joints at 0) over the whole
//! s1 range [−2.147, 1.047]: the torque left for the motor to hold the nominal arm stays below
//! 46.1 N·m (at the ends of the range; 0 at q = 0), within the 50 N·m limit. A steeper or flatter
//! spring leaves more (k = 0, a constant offset, would leave 77.8 N·m at s1 = −2.147). The
//! payload (hand, tool) is not offloaded: the controllers' gravity compensation carries it.

use serde::{Deserialize, Serialize};

use super::chain::{Arm, DOF};
use super::spatial::ExternalWrench;

/// Stiffness of the Baxter s1 offload spring (N·m/rad); see the module doc.
pub const BAXTER_S1_OFFLOAD_STIFFNESS: f64 = 15.0;

/// Joint positions (rad) and velocities (rad/s), root to tip.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ArmState {
    /// Joint positions (rad).
    pub q: [f64; DOF],
    /// Joint velocities (rad/s).
    pub qd: [f64; DOF],
}

/// The outcome of one [`step`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepResult {
    /// The state after the step.
    pub state: ArmState,
    /// The motor torque actually applied: the command after the effort limits (N·m).
    pub tau_applied: [f64; DOF],
    /// The passive torque applied: damping plus springs, at the start of the step (N·m).
    pub tau_passive: [f64; DOF],
    /// The acceleration used for the step, before the hard stops (rad/s²).
    pub qdd: [f64; DOF],
}

/// Advances the arm by `dt_s` seconds (1 ms in the simulator); see the module doc for the
/// order of operations. `ext_wrench` is the contact wrench on the tip body, root frame.
#[inline(never)] // Its own entry in a profile (tools/bench/profile_tick.sh); a few calls a tick.
pub fn step(
    model: &Arm,
    state: &ArmState,
    tau_cmd: &[f64; DOF],
    ext_wrench: Option<&ExternalWrench>,
    dt_s: f64,
) -> StepResult {
    let params = model.joint_params();
    let springs = model.springs();
    let mut tau_applied = [0.0; DOF];
    let mut tau_passive = [0.0; DOF];
    let mut tau = [0.0; DOF];
    for i in 0..DOF {
        let p = &params[i];
        let cmd = if tau_cmd[i].is_nan() { 0.0 } else { tau_cmd[i] };
        tau_applied[i] = cmd.clamp(-p.effort, p.effort);
        tau_passive[i] = -p.damping * state.qd[i] + springs[i].torque(state.q[i]);
        tau[i] = tau_applied[i] + tau_passive[i];
    }
    let qdd = match ext_wrench {
        Some(w) => model.aba_with_wrench(&state.q, &state.qd, &tau, w),
        None => model.aba(&state.q, &state.qd, &tau),
    };
    let mut next = *state;
    for i in 0..DOF {
        let p = &params[i];
        let mut qd = state.qd[i] + dt_s * qdd[i];
        let mut q = state.q[i] + dt_s * qd;
        if q < p.lower {
            q = p.lower;
            qd = qd.max(0.0);
        } else if q > p.upper {
            q = p.upper;
            qd = qd.min(0.0);
        }
        next.q[i] = q;
        next.qd[i] = qd;
    }
    StepResult {
        state: next,
        tau_applied,
        tau_passive,
        qdd,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::test_support::baxter;

    #[test]
    fn offload_spring_cancels_s1_gravity_at_zero() {
        let m = baxter()
            .with_gravity_offload("right_s1", BAXTER_S1_OFFLOAD_STIFFNESS)
            .unwrap();
        let g = m.gravity(&[0.0; DOF]);
        assert!((g[1] + 52.876).abs() < 0.01, "{}", g[1]);
        let s = m.springs()[1];
        assert_eq!(s.torque(0.0), g[1]);
        // Holding the nominal arm over the whole s1 range stays within the effort limit.
        let p = m.joint_params()[1];
        for k in 0..=100 {
            let mut q = [0.0; DOF];
            q[1] = p.lower + (p.upper - p.lower) * f64::from(k) / 100.0;
            let motor = m.gravity(&q)[1] - s.torque(q[1]);
            assert!(motor.abs() < 46.2, "s1 = {}: {motor}", q[1]);
        }
    }

    #[test]
    fn torque_is_clamped_and_stops_hold() {
        let m = baxter();
        let s = ArmState::default();
        let r = step(
            &m,
            &s,
            &[1e3, -1e3, f64::NAN, 0.0, 0.0, 0.0, f64::INFINITY],
            None,
            1e-3,
        );
        assert_eq!(r.tau_applied[0], 50.0);
        assert_eq!(r.tau_applied[1], -50.0);
        assert_eq!(r.tau_applied[2], 0.0);
        assert_eq!(r.tau_applied[6], 15.0);
        // e1 starts at 0 with its lower stop at −0.05; drive it hard into the stop.
        let mut st = ArmState::default();
        for _ in 0..500 {
            st = step(&m, &st, &[0.0, 0.0, 0.0, -50.0, 0.0, 0.0, 0.0], None, 1e-3).state;
            assert!(st.q[3] >= -0.05);
        }
        assert_eq!(st.q[3], -0.05);
        assert!(st.qd[3] >= 0.0);
    }

    #[test]
    fn step_is_deterministic() {
        let m = baxter()
            .with_gravity_offload("right_s1", BAXTER_S1_OFFLOAD_STIFFNESS)
            .unwrap();
        let run = || {
            let mut s = ArmState::default();
            for _ in 0..200 {
                let g = m.gravity(&s.q);
                s = step(&m, &s, &g, None, 1e-3).state;
            }
            s
        };
        let (a, b) = (run(), run());
        assert_eq!(a, b);
    }
}
