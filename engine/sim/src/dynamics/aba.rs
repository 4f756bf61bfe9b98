//! Forward dynamics by Featherstone's articulated-body algorithm (Featherstone 2008, table 7.1):
//! `q̈ = ABA(q, q̇, τ [, tip wrench])`, gravity −9.81 z in the root frame. It owns forward dynamics
//! of the rigid chain only: it must not add damping, springs, torque limits or joint stops (the
//! integrator does), must not allocate, must not use `Dyn` matrices or factorise `M`, and must
//! not call std transcendentals.
//!
//! Revolute joints only: the motion subspace of joint i is `S = [axisᵢ; 0]` in body i's frame, so
//! `U = I·S` is a column pair of the articulated inertia and `D = S·U` a scalar.

use super::chain::{ArmModel, DOF};
use super::spatial::{ArticulatedInertia, ExternalWrench, Force, Motion};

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
    // The tip wrench, carried body by body into the tip's frame (cheaper than composing the
    // transforms root → tip: two 3×3 products and a cross product per joint instead of a 3×3
    // product and more).
    let mut fe = wrench.map(|w| w.to_spatial());
    for i in 0..DOF {
        let body = &model.bodies[i];
        let j = &model.joints[i];
        v = x[i].apply_motion(&v);
        if j.axis_z {
            // vj = [0 0 q̇; 0], so v × vj = [ω_y q̇, −ω_x q̇, 0; v_y q̇, −v_x q̇, 0].
            v.ang.z += qd[i];
            c[i] = Motion::new(
                nalgebra::Vector3::new(v.ang.y * qd[i], -v.ang.x * qd[i], 0.0),
                nalgebra::Vector3::new(v.lin.y * qd[i], -v.lin.x * qd[i], 0.0),
            );
        } else {
            let vj = Motion::new(j.axis * qd[i], zero3);
            v = v.add(&vj);
            c[i] = v.cross_motion(&vj);
        }
        if i > 0 {
            ia[i] = ArticulatedInertia::from_rigid(body);
        }
        pa[i] = v.cross_force(&body.mul_motion(&v));
        if let Some(f) = fe.as_mut() {
            *f = x[i].apply_force(f);
        }
    }
    if let Some(fe) = fe {
        pa[DOF - 1] = pa[DOF - 1].sub(&fe);
    }

    // Pass 2: articulated inertias and bias forces, tip to root.
    let mut u_col = [Force::ZERO; DOF];
    let mut inv_d = [0.0; DOF];
    let mut u = [0.0; DOF];
    for i in (0..DOF).rev() {
        let j = &model.joints[i];
        // U = I·S: on a z axis the third column of the articulated inertia.
        let uc = if j.axis_z {
            Force {
                ang: ia[i].a.column(2).into_owned(),
                lin: ia[i].b.row(2).transpose(),
            }
        } else {
            ia[i].mul_revolute_axis(&j.axis)
        };
        let d = j.axis_dot(&uc.ang);
        let id = 1.0 / d;
        let ui = tau[i] - j.axis_dot(&pa[i].ang);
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
        let j = &model.joints[i];
        let a_prime = x[i].apply_motion(&a).add(&c[i]);
        qdd[i] = (u[i] - a_prime.dot(&u_col[i])) * inv_d[i];
        a = a_prime;
        if j.axis_z {
            a.ang.z += qdd[i];
        } else {
            a.ang += j.axis * qdd[i];
        }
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

    /// The z-axis fast paths (every Baxter joint) give the general formulas' numbers to
    /// rounding: FK, Jacobian, M, g, RNEA and ABA on random states.
    #[test]
    fn z_axis_fast_paths_agree_with_the_general_formulas() {
        let fast = baxter();
        let general = fast.with_general_axis_formulas();
        assert!(fast.joints.iter().all(|j| j.axis_z));
        assert!(general.joints.iter().all(|j| !j.axis_z));
        let mut rng = Lcg::new(21);
        let close = |a: &[f64], b: &[f64], tol: f64, what: &str| {
            for (k, (x, y)) in a.iter().zip(b).enumerate() {
                assert!(
                    (x - y).abs() <= tol * (1.0 + y.abs()),
                    "{what}[{k}]: {x} vs {y}"
                );
            }
        };
        for _ in 0..30 {
            let (q, qd, qdd, tau) = (rng.q(&fast), rng.vec(2.0), rng.vec(5.0), rng.vec(20.0));
            let (tf, tg) = (fast.fk_tip(&q), general.fk_tip(&q));
            close(
                tf.translation.vector.as_slice(),
                tg.translation.vector.as_slice(),
                1e-15,
                "fk",
            );
            close(
                tf.rotation.coords.as_slice(),
                tg.rotation.coords.as_slice(),
                1e-15,
                "fk rot",
            );
            let p = Vector3::new(0.01, 0.02, 0.1);
            let (jf, jg) = (fast.jacobian(&q, &p), general.jacobian(&q, &p));
            close(jf.as_slice(), jg.as_slice(), 1e-14, "jacobian");
            let (mf, mg) = (fast.mass_matrix(&q), general.mass_matrix(&q));
            close(mf.as_slice(), mg.as_slice(), 1e-13, "M");
            close(&fast.gravity(&q), &general.gravity(&q), 1e-13, "g");
            close(
                &fast.rnea(&q, &qd, &qdd),
                &general.rnea(&q, &qd, &qdd),
                1e-13,
                "rnea",
            );
            close(
                &fast.aba(&q, &qd, &tau),
                &general.aba(&q, &qd, &tau),
                1e-10,
                "aba",
            );
        }
    }

    /// Axes other than z take the general formulas and still satisfy ABA(RNEA(q̈)) = q̈ and
    /// ABA = M⁻¹(τ − RNEA(q, q̇, 0)) (the URDF loader accepts any serial chain).
    #[test]
    fn tilted_axes_take_the_general_path() {
        use crate::dynamics::test_support::BAXTER_URDF;
        let axes = [
            "0.3 -0.2 0.9",
            "0 1 0",
            "1 0 0",
            "0.5 0.5 0.7",
            "0 0 1",
            "-1 0.2 0",
            "0 -0.6 0.8",
        ];
        let mut urdf = String::new();
        let mut rest = BAXTER_URDF;
        let mut k = 0;
        while let Some(at) = rest.find("<axis xyz=\"0 0 1\"/>") {
            urdf.push_str(&rest[..at]);
            urdf.push_str(&format!("<axis xyz=\"{}\"/>", axes[k]));
            k += 1;
            rest = &rest[at + "<axis xyz=\"0 0 1\"/>".len()..];
        }
        urdf.push_str(rest);
        assert_eq!(k, DOF);
        let m = ArmModel::from_urdf(&urdf, "right_hand").unwrap();
        let flags: Vec<bool> = m.joints.iter().map(|j| j.axis_z).collect();
        assert_eq!(flags, [false, false, false, false, true, false, false]);
        let mut rng = Lcg::new(22);
        for _ in 0..20 {
            let (q, qd, qdd) = (rng.q(&m), rng.vec(2.0), rng.vec(5.0));
            let back = m.aba(&q, &qd, &m.rnea(&q, &qd, &qdd));
            for i in 0..DOF {
                assert!((back[i] - qdd[i]).abs() < 1e-9, "joint {i}");
            }
            let tau = rng.vec(10.0);
            let bias = SVector::<f64, DOF>::from(m.rnea(&q, &qd, &[0.0; DOF]));
            let rhs = SVector::<f64, DOF>::from(tau) - bias;
            let want = m.mass_matrix(&q).cholesky().unwrap().solve(&rhs);
            let got = m.aba(&q, &qd, &tau);
            for i in 0..DOF {
                assert!((got[i] - want[i]).abs() < 1e-9, "joint {i}");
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
