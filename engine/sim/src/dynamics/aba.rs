//! Forward dynamics by Featherstone's articulated-body algorithm (Featherstone 2008, table 7.1):
//! `q̈ = ABA(q, q̇, τ [, tip wrench])`, gravity −9.81 z in the root frame. It owns forward dynamics
//! of the rigid chain only: it must not add damping, springs, torque limits or joint stops (the
//! integrator does), must not allocate, must not use `Dyn` matrices or factorise `M`, and must
//! not call std transcendentals.
//!
//! Revolute joints only. Every spatial quantity is kept in root coordinates about the root
//! origin (the "world-frame" form of the algorithm): the motion subspace of joint i is
//! `S = [zᵢ; oᵢ × zᵢ]` (its axis zᵢ through its origin oᵢ, both in the root frame), each body's
//! rigid inertia is moved into the root frame once, and a child's projected articulated inertia
//! adds to its parent's as it is. The body-frame form pays three 3×3 congruences per joint to carry
//! each articulated inertia into its parent's frame; this form pays one, on the rigid inertia, and
//! takes 20% fewer instructions for the world tick (BENCHMARKS.md). The price is conditioning:
//! inertias about the root origin carry parallel-axis terms (m·|p|² ≈ 1–5 kg·m² at 1 m) far larger
//! than the wrist's own (≈ 10⁻⁴ kg·m²), so the wrist's accelerations are good to ≈ 10⁻¹² relative
//! instead of ≈ 10⁻¹⁵ — far below the integration error of a 1 ms step.

use super::chain::{Arm, DOF};
use super::spatial::{ArticulatedInertia, ExternalWrench, Force, Motion};

#[inline(never)] // Its own entry in a profile (tools/bench/profile_tick.sh); one call a tick.
fn aba_impl(
    model: &Arm,
    q: &[f64; DOF],
    qd: &[f64; DOF],
    tau: &[f64; DOF],
    wrench: Option<&ExternalWrench>,
) -> [f64; DOF] {
    let x = model.xforms(q);
    let zero3 = nalgebra::Vector3::zeros();

    // Pass 1, root to tip: each body's transform from the root, its joint's motion subspace
    // S = [z; o × z] in root coordinates (axis z through the joint origin o), the body
    // velocity, the velocity-product acceleration c = v × S q̇ and the bias force v ×* I v, with
    // the rigid inertia moved into the root frame.
    let mut s = [Motion::ZERO; DOF];
    let mut c = [Motion::ZERO; DOF];
    let mut ia = [ArticulatedInertia::from_rigid(&model.bodies[0]); DOF];
    let mut pa = [Force::ZERO; DOF];
    let mut v = Motion::ZERO;
    let mut x_root = x[0];
    for i in 0..DOF {
        if i > 0 {
            x_root = x[i].compose(&x_root);
        }
        let j = &model.joints[i];
        let z = if j.axis_z {
            let e = &x_root.e;
            nalgebra::Vector3::new(e[(2, 0)], e[(2, 1)], e[(2, 2)])
        } else {
            x_root.e.tr_mul(&j.axis)
        };
        s[i] = Motion::new(z, x_root.r.cross(&z));
        let vj = Motion::new(s[i].ang * qd[i], s[i].lin * qd[i]);
        v = v.add(&vj);
        c[i] = v.cross_motion(&vj);
        let body = model.bodies[i].in_parent_of(&x_root);
        ia[i] = ArticulatedInertia::from_rigid(&body);
        pa[i] = v.cross_force(&body.mul_motion(&v));
    }
    if let Some(w) = wrench {
        pa[DOF - 1] = pa[DOF - 1].sub(&w.to_spatial());
    }

    // Pass 2, tip to root: articulated inertias and bias forces, all in root coordinates, so a
    // child's projected inertia adds to its parent's without a transform.
    let mut u_col = [Force::ZERO; DOF];
    let mut inv_d = [0.0; DOF];
    let mut u = [0.0; DOF];
    for i in (0..DOF).rev() {
        let uc = ia[i].mul_motion(&s[i]);
        let id = 1.0 / s[i].dot(&uc);
        let ui = tau[i] - s[i].dot(&pa[i]);
        u_col[i] = uc;
        inv_d[i] = id;
        u[i] = ui;
        if i > 0 {
            let ia_a = ia[i].sub_outer(&uc, id);
            let pa_a = pa[i].add(&ia_a.mul_motion(&c[i])).add_scaled(&uc, ui * id);
            ia[i - 1] = ia[i - 1].add(&ia_a);
            pa[i - 1] = pa[i - 1].add(&pa_a);
        }
    }

    // Pass 3, root to tip: accelerations (gravity as the root's upward acceleration).
    let mut qdd = [0.0; DOF];
    let mut a = Motion::new(zero3, -model.gravity);
    for i in 0..DOF {
        let a_prime = a.add(&c[i]);
        qdd[i] = (u[i] - a_prime.dot(&u_col[i])) * inv_d[i];
        a = a_prime.add_scaled(&s[i], qdd[i]);
    }
    qdd
}

impl Arm {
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
        let m = Arm::from_urdf(&urdf, "right_hand").unwrap();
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
                assert!(
                    (got[i] - want[i]).abs() < 1e-11 * (1.0 + want[i].abs()),
                    "joint {i}: {} vs {}",
                    got[i],
                    want[i]
                );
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
                // Relative: random torques on the light wrist give q̈ of 10³–10⁴ rad/s².
                assert!(
                    (aba[i] - qdd[i]).abs() < 1e-11 * (1.0 + qdd[i].abs()),
                    "joint {i}: {} vs {}",
                    aba[i],
                    qdd[i]
                );
            }
        }
    }
}
