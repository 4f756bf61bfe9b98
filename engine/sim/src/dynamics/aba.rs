//! Forward dynamics by Featherstone's articulated-body algorithm (Featherstone 2008, table 7.1):
//! `q̈ = ABA(q, q̇, τ [, tip wrench])`, gravity −9.81 z in the root frame. It owns forward dynamics
//! of the rigid chain only: it must not add damping, springs, torque limits or joint stops (the
//! integrator does), must not allocate, must not use `Dyn` matrices or factorise `M`, and must
//! not call std transcendentals.
//!
//! Revolute joints only: the motion subspace of joint i is `S = [axisᵢ; 0]` in body i's frame, so
//! `U = I·S` is a column pair of the articulated inertia and `D = S·U` a scalar.

use super::chain::{ArmModel, DOF};
use super::spatial::{ArticulatedInertia, ExternalWrench, Force, Motion, Xform};

#[inline]
fn aba_impl(
    model: &ArmModel,
    q: &[f64; DOF],
    qd: &[f64; DOF],
    tau: &[f64; DOF],
    wrench: Option<&ExternalWrench>,
) -> [f64; DOF] {
    let x = model.xforms(q);
    let zero3 = nalgebra::Vector3::zeros();

    // Pass 1: velocities, velocity-product accelerations, bias forces.
    let mut c = [Motion::ZERO; DOF];
    let mut ia = [ArticulatedInertia::from_rigid(&model.bodies[0]); DOF];
    let mut pa = [Force::ZERO; DOF];
    let mut v = Motion::ZERO;
    let mut root_to_body = Xform::identity();
    for i in 0..DOF {
        let body = &model.bodies[i];
        let vj = Motion::new(model.joints[i].axis * qd[i], zero3);
        v = x[i].apply_motion(&v).add(&vj);
        c[i] = v.cross_motion(&vj);
        ia[i] = ArticulatedInertia::from_rigid(body);
        pa[i] = v.cross_force(&body.mul_motion(&v));
        if wrench.is_some() {
            root_to_body = x[i].compose(&root_to_body);
        }
    }
    if let Some(w) = wrench {
        let fe = root_to_body.apply_force(&w.to_spatial());
        pa[DOF - 1] = pa[DOF - 1].sub(&fe);
    }

    // Pass 2: articulated inertias and bias forces, tip to root.
    let mut u_col = [Force::ZERO; DOF];
    let mut inv_d = [0.0; DOF];
    let mut u = [0.0; DOF];
    for i in (0..DOF).rev() {
        let axis = &model.joints[i].axis;
        let uc = ia[i].mul_revolute_axis(axis);
        let d = axis.dot(&uc.ang);
        let id = 1.0 / d;
        let ui = tau[i] - axis.dot(&pa[i].ang);
        u_col[i] = uc;
        inv_d[i] = id;
        u[i] = ui;
        if i > 0 {
            let ia_a = ia[i].sub_outer(&uc, id);
            let pa_a = pa[i].add(&ia_a.mul_motion(&c[i])).add_scaled(&uc, ui * id);
            ia[i - 1] = ia[i - 1].add(&ia_a.to_parent(&x[i]));
            pa[i - 1] = pa[i - 1].add(&x[i].transpose_apply_force(&pa_a));
        }
    }

    // Pass 3: accelerations, root to tip.
    let mut qdd = [0.0; DOF];
    let mut a = Motion::new(zero3, -model.gravity);
    for i in 0..DOF {
        let a_prime = x[i].apply_motion(&a).add(&c[i]);
        qdd[i] = (u[i] - a_prime.dot(&u_col[i])) * inv_d[i];
        a = a_prime.add(&Motion::new(model.joints[i].axis * qdd[i], zero3));
    }
    qdd
}

impl ArmModel {
    /// Forward dynamics: joint accelerations (rad/s²) for joint torques `tau` (N·m) at `(q, qd)`.
    pub fn aba(&self, q: &[f64; DOF], qd: &[f64; DOF], tau: &[f64; DOF]) -> [f64; DOF] {
        aba_impl(self, q, qd, tau, None)
    }

    /// Forward dynamics with an external wrench acting on the tip body (root frame).
    pub fn aba_with_wrench(
        &self,
        q: &[f64; DOF],
        qd: &[f64; DOF],
        tau: &[f64; DOF],
        wrench: &ExternalWrench,
    ) -> [f64; DOF] {
        aba_impl(self, q, qd, tau, Some(wrench))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::test_support::{baxter, Lcg};
    use nalgebra::{SVector, Vector3};

    #[test]
    fn aba_inverts_rnea() {
        let m = baxter();
        let mut rng = Lcg::new(1);
        for _ in 0..50 {
            let (q, qd, qdd) = (rng.q(&m), rng.vec(2.0), rng.vec(5.0));
            let tau = m.rnea(&q, &qd, &qdd);
            let back = m.aba(&q, &qd, &tau);
            for i in 0..DOF {
                assert!((back[i] - qdd[i]).abs() < 1e-9, "joint {i}");
            }
        }
    }

    #[test]
    fn aba_inverts_rnea_with_a_wrench() {
        let m = baxter();
        let mut rng = Lcg::new(2);
        for _ in 0..20 {
            let (q, qd, qdd) = (rng.q(&m), rng.vec(2.0), rng.vec(5.0));
            let w = ExternalWrench {
                force: Vector3::new(rng.uniform(-10.0, 10.0), 3.0, -4.0),
                point: Vector3::new(0.8, -0.5, 0.2),
                torque: Vector3::new(0.1, 0.2, -0.3),
            };
            let tau = m.rnea_with_wrench(&q, &qd, &qdd, &w);
            let back = m.aba_with_wrench(&q, &qd, &tau, &w);
            for i in 0..DOF {
                assert!((back[i] - qdd[i]).abs() < 1e-9, "joint {i}");
            }
        }
    }

    #[test]
    fn aba_agrees_with_mass_matrix_solve() {
        let m = baxter();
        let mut rng = Lcg::new(4);
        for _ in 0..10 {
            let (q, qd, tau) = (rng.q(&m), rng.vec(1.0), rng.vec(10.0));
            let bias = SVector::<f64, DOF>::from(m.rnea(&q, &qd, &[0.0; DOF]));
            let rhs = SVector::<f64, DOF>::from(tau) - bias;
            let qdd = m.mass_matrix(&q).cholesky().unwrap().solve(&rhs);
            let aba = m.aba(&q, &qd, &tau);
            for i in 0..DOF {
                assert!((aba[i] - qdd[i]).abs() < 1e-9, "joint {i}");
            }
        }
    }
}
