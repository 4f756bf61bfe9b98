//! Inverse dynamics by the recursive Newton–Euler algorithm (Featherstone 2008, table 5.1). It
//! owns `τ = RNEA(q, q̇, q̈ [, tip wrench])` and `g(q) = RNEA(q, 0, 0)`, with gravity −9.81 z in
//! the root frame. Rigid-body terms only: it must not add damping, springs, torque limits or
//! joint stops (the integrator does), must not allocate, must not use `Dyn` matrices, and must
//! not call std transcendentals.
//!
//! Gravity enters as the base acceleration `a₀ = −g` (the usual trick), so body accelerations
//! inside the recursion are offset by gravity. An external wrench acts on the tip body;
//! `RNEA(q, q̇, q̈, w) = RNEA(q, q̇, q̈) − Jᵀ(p)·[f; n]` for a force f at point p plus moment n.

use super::chain::{Arm, DOF};
use super::spatial::{ExternalWrench, Force, Motion, Xform};

/// The shared recursion; `wrench` in the root frame.
#[inline]
fn rnea_impl(
    model: &Arm,
    q: &[f64; DOF],
    qd: &[f64; DOF],
    qdd: &[f64; DOF],
    wrench: Option<&ExternalWrench>,
) -> [f64; DOF] {
    let x = model.xforms(q);
    let mut f = [Force::ZERO; DOF];
    let mut v = Motion::ZERO;
    let mut a = Motion::new(nalgebra::Vector3::zeros(), -model.gravity);
    // The tip wrench, carried body by body into the tip's frame (cheaper than composing the
    // transforms root → tip: two 3×3 products and a cross product per joint instead of a 3×3
    // product and more).
    let mut fe = wrench.map(|w| w.to_spatial());
    for i in 0..DOF {
        let j = &model.joints[i];
        if j.axis_z {
            // S = [z; 0]: vj = [0 0 q̇; 0] and v × vj = [ω_y q̇, −ω_x q̇, 0; v_y q̇, −v_x q̇, 0].
            v = x[i].apply_motion(&v);
            v.ang.z += qd[i];
            a = x[i].apply_motion(&a);
            a.ang.z += qdd[i];
            a.ang.x += v.ang.y * qd[i];
            a.ang.y += -v.ang.x * qd[i];
            a.lin.x += v.lin.y * qd[i];
            a.lin.y += -v.lin.x * qd[i];
        } else {
            let axis = &j.axis;
            let s = Motion::new(*axis, nalgebra::Vector3::zeros());
            let vj = Motion::new(axis * qd[i], nalgebra::Vector3::zeros());
            v = x[i].apply_motion(&v).add(&vj);
            a = x[i]
                .apply_motion(&a)
                .add_scaled(&s, qdd[i])
                .add(&v.cross_motion(&vj));
        }
        let body = &model.bodies[i];
        f[i] = body
            .mul_motion(&a)
            .add(&v.cross_force(&body.mul_motion(&v)));
        if let Some(f) = fe.as_mut() {
            *f = x[i].apply_force(f);
        }
    }
    if let Some(fe) = fe {
        f[DOF - 1] = f[DOF - 1].sub(&fe);
    }
    backward(model, &x, f)
}

/// The backward pass shared by both recursions: each body's force projected on its joint axis,
/// then carried to the parent.
#[inline]
fn backward(model: &Arm, x: &[Xform; DOF], mut f: [Force; DOF]) -> [f64; DOF] {
    let mut tau = [0.0; DOF];
    for i in (0..DOF).rev() {
        tau[i] = model.joints[i].axis_dot(&f[i].ang);
        if i > 0 {
            let up = x[i].transpose_apply_force(&f[i]);
            f[i - 1] = f[i - 1].add(&up);
        }
    }
    tau
}

impl Arm {
    /// Inverse dynamics: the joint torques (N·m) that produce `qdd` at `(q, qd)` under gravity.
    pub fn rnea(&self, q: &[f64; DOF], qd: &[f64; DOF], qdd: &[f64; DOF]) -> [f64; DOF] {
        rnea_impl(self, q, qd, qdd, None)
    }

    /// Inverse dynamics with an external wrench acting on the tip body (root frame).
    pub fn rnea_with_wrench(
        &self,
        q: &[f64; DOF],
        qd: &[f64; DOF],
        qdd: &[f64; DOF],
        wrench: &ExternalWrench,
    ) -> [f64; DOF] {
        rnea_impl(self, q, qd, qdd, Some(wrench))
    }

    /// Gravity torques `g(q) = RNEA(q, 0, 0)`: what the motors must apply to hold still (N·m).
    pub fn gravity(&self, q: &[f64; DOF]) -> [f64; DOF] {
        rnea_impl(self, q, &[0.0; DOF], &[0.0; DOF], None)
    }

    /// `M(q)·q̈ + g(q)` (N·m): inverse dynamics at rest, without forming `M` (a controller's
    /// inertia-scaled PD plus gravity compensation in one pass, ≈ 40% of a CRBA and an RNEA).
    /// The velocity terms of [`Arm::rnea`] are left out, not multiplied by zero.
    #[inline(never)] // Its own entry in a profile (tools/bench/profile_tick.sh); a few calls a tick.
    pub fn inertia_gravity_torque(&self, q: &[f64; DOF], qdd: &[f64; DOF]) -> [f64; DOF] {
        let x = self.xforms(q);
        let mut f = [Force::ZERO; DOF];
        let mut a = Motion::new(nalgebra::Vector3::zeros(), -self.gravity);
        for i in 0..DOF {
            let j = &self.joints[i];
            a = x[i].apply_motion(&a);
            if j.axis_z {
                a.ang.z += qdd[i];
            } else {
                a = a.add_scaled(&Motion::new(j.axis, nalgebra::Vector3::zeros()), qdd[i]);
            }
            f[i] = self.bodies[i].mul_motion(&a);
        }
        backward(self, &x, f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::test_support::{baxter, Lcg};
    use nalgebra::Vector3;

    #[test]
    fn wrench_equals_jacobian_transpose() {
        let m = baxter();
        let mut rng = Lcg::new(3);
        for _ in 0..10 {
            let (q, qd, qdd) = (rng.q(&m), rng.vec(1.0), rng.vec(2.0));
            let point = Vector3::new(0.02, 0.01, 0.1);
            let f = Vector3::new(
                rng.uniform(-5.0, 5.0),
                rng.uniform(-5.0, 5.0),
                rng.uniform(-5.0, 5.0),
            );
            let n = Vector3::new(0.3, -0.2, 0.1);
            let p_root = m.fk_tip(&q).transform_point(&point.into()).coords;
            let w = ExternalWrench {
                force: f,
                point: p_root,
                torque: n,
            };
            let t0 = m.rnea(&q, &qd, &qdd);
            let t1 = m.rnea_with_wrench(&q, &qd, &qdd, &w);
            let jac = m.jacobian(&q, &point);
            let mut wv = nalgebra::Vector6::zeros();
            wv.fixed_rows_mut::<3>(0).copy_from(&f);
            wv.fixed_rows_mut::<3>(3).copy_from(&n);
            let jt = jac.transpose() * wv;
            for i in 0..DOF {
                assert!((t0[i] - jt[i] - t1[i]).abs() < 1e-10, "joint {i}");
            }
        }
    }

    #[test]
    fn inertia_gravity_torque_is_rnea_at_rest_and_m_qdd_plus_g() {
        // Both axis formulas: Baxter's z axes and the general path.
        for m in [baxter(), baxter().with_general_axis_formulas()] {
            let mut rng = Lcg::new(5);
            for _ in 0..20 {
                let (q, qdd) = (rng.q(&m), rng.vec(3.0));
                let t = m.inertia_gravity_torque(&q, &qdd);
                // The same recursion without the velocity terms: the same numbers (the left-out
                // terms add exact zeros), up to the sign of a zero.
                let r = m.rnea(&q, &[0.0; DOF], &qdd);
                for i in 0..DOF {
                    assert!(t[i] == r[i], "joint {i}: {} vs {}", t[i], r[i]);
                }
                let mq = m.mass_matrix(&q) * nalgebra::SVector::<f64, DOF>::from(qdd);
                let g = m.gravity(&q);
                for i in 0..DOF {
                    let want = mq[i] + g[i];
                    assert!(
                        (t[i] - want).abs() < 1e-11 * (1.0 + want.abs()),
                        "joint {i}"
                    );
                }
            }
            assert_eq!(
                m.inertia_gravity_torque(&[0.3; DOF], &[0.0; DOF]),
                m.gravity(&[0.3; DOF])
            );
        }
    }

    #[test]
    fn gravity_is_power_consistent_with_potential_energy() {
        // g(q) = ∂V/∂q: compare with central differences of the potential energy.
        let m = baxter();
        let mut rng = Lcg::new(11);
        for _ in 0..5 {
            let q = rng.q(&m);
            let g = m.gravity(&q);
            for i in 0..DOF {
                let h = 1e-6;
                let (mut qp, mut qm) = (q, q);
                qp[i] += h;
                qm[i] -= h;
                let dv = (m.potential_energy(&qp) - m.potential_energy(&qm)) / (2.0 * h);
                assert!((g[i] - dv).abs() < 1e-6, "joint {i}: {} vs {dv}", g[i]);
            }
        }
    }
}
