//! The control arithmetic the skills share: the low-pass filter on the feedback error, the
//! orientation error, one damped-least-squares IK step with a posture task in the null space,
//! and the joint-level tracking acceleration (the torque is `world::inertia_hold_torque` of it).
//! Pure functions of their arguments on fixed-size nalgebra types (DESIGN §6); no State, no
//! world, no memory (the caller keeps the filtered values and set-points in `SkillCommanded`,
//! so they live in State).

use nalgebra::{Matrix6, SMatrix, SVector, UnitQuaternion, Vector3, Vector6};

use lfd_core::types::{Joints, DOF};

/// The 6×7 geometric Jacobian (linear rows first).
pub type Jac = SMatrix<f64, 6, DOF>;
type Vec7 = SVector<f64, DOF>;

/// One step of the first-order low-pass `y ← y + dt/(τ + dt)·(x − y)` (the backward-Euler
/// discretisation: stable for every τ ≥ 0; τ = 0 passes x through).
#[inline]
pub fn lowpass(prev: f64, x: f64, dt_s: f64, tau_s: f64) -> f64 {
    prev + dt_s / (tau_s + dt_s) * (x - prev)
}

/// The rotation vector (axis·angle, world frame) that turns `current` into `target`.
pub fn orientation_error(
    target: &UnitQuaternion<f64>,
    current: &UnitQuaternion<f64>,
) -> Vector3<f64> {
    let d = target * current.inverse();
    // The shortest way round: q and −q are the same rotation.
    let (w, v) = (d.w, d.vector());
    let (w, v) = if w < 0.0 {
        (-w, -v)
    } else {
        (w, v.into_owned())
    };
    let s = v.norm();
    if s < 1e-12 {
        return v * 2.0;
    }
    let angle = 2.0 * libm::atan2(s, w);
    v * (angle / s)
}

/// One damped-least-squares IK step: `Δq = Jᵀ(JJᵀ + λ²I)⁻¹·e + (I − J⁺J)·k_null·posture_err`
/// with `J⁺ = Jᵀ(JJᵀ + λ²I)⁻¹`. `e` is the
/// task error `[position; rotation vector]` (world frame). The step is then scaled as a whole so
/// that no joint moves more than `max_step_rad`.
pub fn dls_step(
    jac: &Jac,
    e: &Vector6<f64>,
    lambda: f64,
    posture_err: &Joints,
    k_null: f64,
    max_step_rad: f64,
) -> Joints {
    let jjt: Matrix6<f64> = jac * jac.transpose() + Matrix6::identity() * (lambda * lambda);
    let Some(ch) = jjt.cholesky() else {
        return [0.0; DOF];
    };
    let y = ch.solve(e);
    let mut dq: Vec7 = jac.transpose() * y;
    if k_null != 0.0 {
        let z = Vec7::from_column_slice(posture_err) * k_null;
        // (I − J⁺J)·z = z − Jᵀ(JJᵀ + λ²I)⁻¹(J·z)
        let jz = jac * z;
        dq += z - jac.transpose() * ch.solve(&jz);
    }
    // Scale the whole step (not each joint) so the joint-space direction is kept: clamping
    // components one by one bends the step and makes the set-point velocity jump.
    if dq.iter().any(|d| !d.is_finite()) {
        return [0.0; DOF];
    }
    let biggest = dq.iter().fold(0.0f64, |m, d| m.max(d.abs()));
    let scale = if biggest > max_step_rad {
        max_step_rad / biggest
    } else {
        1.0
    };
    core::array::from_fn(|i| dq[i] * scale)
}

/// Solves the pose (`target_pos`, `target_rot`) of the point whose pose and Jacobian `fk` gives,
/// by damped-least-squares iterations from `seed` with a posture pull towards `posture` in the
/// null space, within `[lower, upper]`. Returns the configuration reached and whether it is
/// within 1 mm and 0.01 rad of the target.
#[allow(clippy::too_many_arguments)]
pub fn ik_solve(
    fk: &dyn Fn(&Joints) -> (nalgebra::Isometry3<f64>, Jac),
    seed: &Joints,
    target_pos: &Vector3<f64>,
    target_rot: &UnitQuaternion<f64>,
    lower: &Joints,
    upper: &Joints,
    posture: &Joints,
    iterations: u32,
) -> (Joints, bool) {
    let mut q = *seed;
    for _ in 0..iterations {
        let (pose, jac) = fk(&q);
        let ep = target_pos - pose.translation.vector;
        let er = orientation_error(target_rot, &pose.rotation);
        if ep.norm() < 1e-3 && er.norm() < 1e-2 {
            return (q, true);
        }
        let e = Vector6::new(ep.x, ep.y, ep.z, er.x, er.y, er.z);
        let post: Joints = core::array::from_fn(|i| posture[i] - q[i]);
        let dq = dls_step(&jac, &e, 0.05, &post, 0.05, 0.1);
        for i in 0..DOF {
            q[i] = (q[i] + dq[i]).clamp(lower[i], upper[i]);
        }
    }
    let (pose, _) = fk(&q);
    let ok = (target_pos - pose.translation.vector).norm() < 1e-3
        && orientation_error(target_rot, &pose.rotation).norm() < 1e-2;
    (q, ok)
}

/// The joint tracking acceleration `Ω²·e + 2ζΩ·ė` of a PD whose bandwidth Ω = diag(ωᵢ) is set
/// per joint. The torque is `M(q)` times it plus gravity compensation (the mass matrix scales
/// the gains and decouples the joints): `world::inertia_hold_torque` computes that in one
/// inverse-dynamics pass.
pub fn joint_tracking_accel(e: &Joints, e_dot: &Joints, omega: &Joints, zeta: f64) -> Joints {
    core::array::from_fn(|i| omega[i] * omega[i] * e[i] + 2.0 * zeta * omega[i] * e_dot[i])
}

/// Eq. (2)'s `K1·(f + K2·ḟ)` with the joint gain `K1 = Jᵀ·K·J` that an isotropic Cartesian
/// stiffness K at the tool maps to (translational `k_lin`, rotational `k_rot`, critically damped
/// with the tool's effective mass `m_lin` and inertia `i_rot`), so that a tracking error across
/// the stroke produces no force along the surface normal (a joint-space diagonal gain would:
/// the arm's Cartesian stiffness is not isotropic). `f` and `ḟ` are joint-space errors.
pub fn cartesian_stiffness_torque(
    jac: &Jac,
    f: &Joints,
    f_dot: &Joints,
    k_lin: f64,
    k_rot: f64,
    m_lin: f64,
    i_rot: f64,
) -> Joints {
    let e: Vector6<f64> = jac * Vec7::from_column_slice(f);
    let ed: Vector6<f64> = jac * Vec7::from_column_slice(f_dot);
    let d_lin = 2.0 * (k_lin * m_lin).sqrt();
    let d_rot = 2.0 * (k_rot * i_rot).sqrt();
    let w = Vector6::from_fn(|i, _| {
        if i < 3 {
            k_lin * e[i] + d_lin * ed[i]
        } else {
            k_rot * e[i] + d_rot * ed[i]
        }
    });
    let t: Vec7 = jac.transpose() * w;
    core::array::from_fn(|i| t[i])
}

/// `Jᵀ·[f; 0]`: the joint torques that exert force `f` (world, N) at the Jacobian's point.
pub fn force_torque(jac: &Jac, f: &Vector3<f64>) -> Joints {
    let w = Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0);
    let t: Vec7 = jac.transpose() * w;
    core::array::from_fn(|i| t[i])
}

/// `J·q̇`, the tool point's linear velocity (world, m/s).
pub fn point_velocity(jac: &Jac, qd: &Joints) -> Vector3<f64> {
    let v: Vector6<f64> = jac * Vec7::from_column_slice(qd);
    Vector3::new(v[0], v[1], v[2])
}

/// Clamps `v` to length `max` (unchanged if shorter).
pub fn clamp_norm(v: Vector3<f64>, max: f64) -> Vector3<f64> {
    let n = v.norm();
    if n > max && n > 0.0 {
        v * (max / n)
    } else {
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lowpass_converges_and_passes_through() {
        let mut y = 0.0;
        for _ in 0..1000 {
            y = lowpass(y, 1.0, 0.001, 0.01);
        }
        assert!((y - 1.0).abs() < 1e-12);
        assert_eq!(lowpass(0.3, 2.0, 0.001, 0.0), 2.0);
    }

    #[test]
    fn orientation_error_is_the_rotation_vector() {
        let a = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.3);
        let b = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -0.2);
        let e = orientation_error(&a, &b);
        assert!((e - Vector3::new(0.0, 0.0, 0.5)).norm() < 1e-12, "{e}");
        assert!(orientation_error(&a, &a).norm() < 1e-12);
    }

    #[test]
    fn dls_step_reduces_a_linear_error() {
        // A Jacobian with full row rank: the step solves J·Δq ≈ e for small λ.
        let jac = Jac::from_fn(|r, c| {
            if r == c {
                1.0
            } else {
                0.1 * (r as f64 - c as f64)
            }
        });
        let e = Vector6::new(0.01, -0.02, 0.005, 0.0, 0.01, 0.0);
        let dq = dls_step(&jac, &e, 1e-4, &[0.0; DOF], 0.0, 1.0);
        let r = jac * Vec7::from_column_slice(&dq) - e;
        assert!(r.norm() < 1e-6, "{r}");
        // The null-space posture term does not disturb the task.
        let dq2 = dls_step(&jac, &e, 1e-4, &[0.1; DOF], 0.5, 1.0);
        let r2 = jac * Vec7::from_column_slice(&dq2) - e;
        assert!(r2.norm() < 1e-5, "{r2}");
    }
}
