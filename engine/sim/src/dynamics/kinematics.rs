//! Forward kinematics and the geometric Jacobian of an [`Arm`]. It owns body and tip poses
//! in the root frame and the 6×DOF Jacobian at a point on the tip link. It must not do dynamics,
//! must not allocate, must not use `Dyn` matrices, and must not call std transcendentals (joint
//! rotations use `libm` half-angle sin/cos through the model).
//!
//! It also owns the per-joint kinematics the hot paths share ([`JointGeom`]'s rotations: the
//! joint quaternion, the rotation matrix, the Plücker transform to the body, the axis in the
//! root frame), each with the exact specialised formula for a +z axis.
//!
//! Poses are `Isometry3` (unit quaternion + translation) of a body/link frame in the URDF root
//! frame. The Jacobian maps q̇ to `[v_p; ω]`: rows 0–2 the linear velocity of the point, rows 3–5
//! the angular velocity of the tip, both in the root frame (linear rows first).

use nalgebra::{Isometry3, Matrix3, UnitQuaternion, Vector3};

use super::chain::{Arm, DOF};
use super::spatial::Xform;
use super::Jacobian;

/// The fixed geometry of one movable joint, precomputed for the hot paths.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct JointGeom {
    /// Pose of the joint frame (before rotation) in the parent body frame (or the root frame).
    pub origin: Isometry3<f64>,
    /// `R_oᵀ`: the origin rotation, transposed (parent → joint-frame coordinates).
    pub origin_rot_t: Matrix3<f64>,
    /// The origin translation.
    pub origin_pos: Vector3<f64>,
    /// Unit rotation axis, in the joint (= child body) frame.
    pub axis: Vector3<f64>,
    /// The axis is exactly +z (every Baxter joint, and most URDFs): the hot paths then use the
    /// specialised formulas (rotation about z, `S·f = f_z`), which skip the multiplications by
    /// the axis' zero components; any other axis takes the general formulas.
    pub axis_z: bool,
}

impl JointGeom {
    /// Geometry of a joint with `origin` in its parent and unit `axis`.
    pub(crate) fn new(origin: Isometry3<f64>, axis: Vector3<f64>) -> JointGeom {
        JointGeom {
            origin,
            origin_rot_t: origin
                .rotation
                .to_rotation_matrix()
                .into_inner()
                .transpose(),
            origin_pos: origin.translation.vector,
            axis,
            axis_z: axis == Vector3::z(),
        }
    }

    /// `S·f` for a revolute joint's motion subspace `S = [axis; 0]`: `axis·v` (exactly `v.z`
    /// on a z axis: the general dot product adds two exact zeros to it).
    #[inline(always)]
    pub fn axis_dot(&self, v: &Vector3<f64>) -> f64 {
        if self.axis_z {
            v.z
        } else {
            self.axis.dot(v)
        }
    }

    /// The joint axis expressed in the root frame, given the body's orientation `rot` in the root
    /// frame (the third column of the rotation matrix on a z axis).
    #[inline(always)]
    pub fn axis_in(&self, rot: &UnitQuaternion<f64>) -> Vector3<f64> {
        if self.axis_z {
            let (w, x, y, z) = (rot.w, rot.i, rot.j, rot.k);
            Vector3::new(
                2.0 * (x * z + w * y),
                2.0 * (y * z - w * x),
                1.0 - 2.0 * (x * x + y * y),
            )
        } else {
            rot.transform_vector(&self.axis)
        }
    }

    /// `rot · Rot(axis, q)` as quaternions, from `(s, c) = sincos(q/2)`; on a z axis the
    /// product with `(cos q/2, 0, 0, sin q/2)` written out (8 multiplications instead of 16).
    #[inline(always)]
    pub fn rotate_by_joint(
        &self,
        rot: &UnitQuaternion<f64>,
        s: f64,
        c: f64,
    ) -> UnitQuaternion<f64> {
        if self.axis_z {
            let (w, x, y, z) = (rot.w, rot.i, rot.j, rot.k);
            UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(
                w * c - z * s,
                x * c + y * s,
                y * c - x * s,
                z * c + w * s,
            ))
        } else {
            rot * self.joint_quaternion(s, c)
        }
    }

    /// The rotation matrix of the joint at angle `q`: `Rot(axis, q)` (Rodrigues), from
    /// `(s, c) = sincos(q)`.
    #[inline]
    pub fn joint_rotation(&self, s: f64, c: f64) -> Matrix3<f64> {
        let k = &self.axis;
        let t = 1.0 - c;
        Matrix3::new(
            c + t * k.x * k.x,
            t * k.x * k.y - s * k.z,
            t * k.x * k.z + s * k.y,
            t * k.y * k.x + s * k.z,
            c + t * k.y * k.y,
            t * k.y * k.z - s * k.x,
            t * k.z * k.x - s * k.y,
            t * k.z * k.y + s * k.x,
            c + t * k.z * k.z,
        )
    }

    /// The Plücker transform from the parent body frame to this joint's body frame at angle `q`
    /// (given `(s, c) = sincos(q)`): `E = Rot(axis, q)ᵀ R_oᵀ`, `r = p_o`.
    /// On a z axis `Rot(z, q)ᵀ` only mixes the first two rows of `R_oᵀ` (12 multiplications
    /// instead of Rodrigues plus a 3×3 product; the general formula's `c + (1 − c)` on the
    /// diagonal, which can round to 1 − 2⁻⁵³, is exactly 1 here).
    #[inline]
    pub fn xform(&self, s: f64, c: f64) -> Xform {
        if self.axis_z {
            let o = &self.origin_rot_t;
            Xform {
                e: Matrix3::new(
                    c * o[(0, 0)] + s * o[(1, 0)],
                    c * o[(0, 1)] + s * o[(1, 1)],
                    c * o[(0, 2)] + s * o[(1, 2)],
                    c * o[(1, 0)] - s * o[(0, 0)],
                    c * o[(1, 1)] - s * o[(0, 1)],
                    c * o[(1, 2)] - s * o[(0, 2)],
                    o[(2, 0)],
                    o[(2, 1)],
                    o[(2, 2)],
                ),
                r: self.origin_pos,
            }
        } else {
            let rj = self.joint_rotation(s, c);
            Xform {
                e: rj.tr_mul(&self.origin_rot_t),
                r: self.origin_pos,
            }
        }
    }

    /// The joint rotation as a unit quaternion, from `(s, c) = sincos(q/2)`.
    #[inline]
    pub fn joint_quaternion(&self, s: f64, c: f64) -> UnitQuaternion<f64> {
        UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(
            c,
            s * self.axis.x,
            s * self.axis.y,
            s * self.axis.z,
        ))
    }
}

impl Arm {
    /// The pose of every body (the child link of each movable joint) in the root frame.
    pub fn fk_all(&self, q: &[f64; DOF]) -> [Isometry3<f64>; DOF] {
        let mut out = [Isometry3::identity(); DOF];
        let mut parent = Isometry3::identity();
        let t = super::trig::half(q);
        for (i, pose) in out.iter_mut().enumerate() {
            let j = &self.joints[i];
            let mut p = parent * j.origin;
            p.rotation = j.rotate_by_joint(&p.rotation, t.sin[i], t.cos[i]);
            *pose = p;
            parent = p;
        }
        out
    }

    /// The pose of the tip link's frame in the root frame.
    pub fn fk_tip(&self, q: &[f64; DOF]) -> Isometry3<f64> {
        self.fk_all(q)[DOF - 1] * self.tip_offset
    }

    /// The geometric Jacobian at `point_in_tip` (m, tip-link frame): `[v; ω] = J q̇`, linear rows
    /// first, in the root frame.
    pub fn jacobian(&self, q: &[f64; DOF], point_in_tip: &Vector3<f64>) -> Jacobian {
        self.tip_and_jacobian(q, point_in_tip).1
    }

    /// [`Arm::fk_tip`] and [`Arm::jacobian`] from one forward-kinematics pass (the
    /// same numbers, bit for bit, as the two calls).
    #[inline(never)] // Its own entry in a profile (tools/bench/profile_tick.sh); a few calls a tick.
    pub fn tip_and_jacobian(
        &self,
        q: &[f64; DOF],
        point_in_tip: &Vector3<f64>,
    ) -> (Isometry3<f64>, Jacobian) {
        let poses = self.fk_all(q);
        let tip = poses[DOF - 1] * self.tip_offset;
        (tip, self.jacobian_from_poses(&poses, &tip, point_in_tip))
    }

    /// [`Arm::tip_and_jacobian`] at two points from one forward-kinematics pass (each
    /// Jacobian the same, bit for bit, as its own call).
    #[inline(never)] // Its own entry in a profile (tools/bench/profile_tick.sh); a few calls a tick.
    pub fn tip_and_jacobians(
        &self,
        q: &[f64; DOF],
        points_in_tip: [&Vector3<f64>; 2],
    ) -> (Isometry3<f64>, [Jacobian; 2]) {
        let poses = self.fk_all(q);
        let tip = poses[DOF - 1] * self.tip_offset;
        let jac = |p: &Vector3<f64>| self.jacobian_from_poses(&poses, &tip, p);
        (tip, [jac(points_in_tip[0]), jac(points_in_tip[1])])
    }

    /// The Jacobian from the body poses of [`Arm::fk_all`] and the tip pose.
    fn jacobian_from_poses(
        &self,
        poses: &[Isometry3<f64>; DOF],
        tip: &Isometry3<f64>,
        point_in_tip: &Vector3<f64>,
    ) -> Jacobian {
        let p = tip.transform_point(&(*point_in_tip).into()).coords;
        let mut jac = Jacobian::zeros();
        for (i, pose) in poses.iter().enumerate() {
            let z = self.joints[i].axis_in(&pose.rotation);
            let lin = z.cross(&(p - pose.translation.vector));
            jac[(0, i)] = lin.x;
            jac[(1, i)] = lin.y;
            jac[(2, i)] = lin.z;
            jac[(3, i)] = z.x;
            jac[(4, i)] = z.y;
            jac[(5, i)] = z.z;
        }
        jac
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::test_support::{baxter, Lcg};

    #[test]
    #[allow(clippy::approx_constant)] // −0.7854 is the URDF's mount yaw, not −π/4
    fn tip_at_zero_matches_the_urdf_offsets() {
        let m = baxter();
        let q = [0.0; DOF];
        let tip = m.fk_tip(&q);
        // With every joint at zero Baxter's arm points straight out along the mount's x axis
        // (yaw −0.7854 from the torso): the x offsets add up to the reach, and the elbow (0.069)
        // and wrist (0.01) offsets lower the hand below the shoulder.
        let reach = 0.055695 + 0.069 + 0.102 + 0.26242 + 0.10359 + 0.2707 + 0.115975 + 0.11355;
        let z = 0.118588 + 0.011038 + 0.27035 - 0.069 - 0.01;
        let (s, c) = (libm::sin(-0.7854), libm::cos(-0.7854));
        let expect = Vector3::new(0.024645 + reach * c, -0.219645 + reach * s, z);
        assert!(
            (tip.translation.vector - expect).norm() < 1e-12,
            "{}",
            tip.translation.vector
        );
        // The hand's z axis points along the arm.
        let zt = tip.rotation * Vector3::z();
        assert!((zt - Vector3::new(c, s, 0.0)).norm() < 1e-12, "{zt}");
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let m = baxter();
        let mut rng = Lcg::new(7);
        let point = Vector3::new(0.01, -0.02, 0.05);
        for _ in 0..10 {
            let q = rng.q(&m);
            let jac = m.jacobian(&q, &point);
            let h = 1e-6;
            for i in 0..DOF {
                let (mut qp, mut qm) = (q, q);
                qp[i] += h;
                qm[i] -= h;
                let (tp, tm) = (m.fk_tip(&qp), m.fk_tip(&qm));
                let pp = tp.transform_point(&point.into()).coords;
                let pm = tm.transform_point(&point.into()).coords;
                let dv = (pp - pm) / (2.0 * h);
                let dr = tp.rotation * tm.rotation.inverse();
                let dw = dr.scaled_axis() / (2.0 * h);
                for r in 0..3 {
                    assert!((jac[(r, i)] - dv[r]).abs() < 1e-8, "lin {r} {i}");
                    assert!((jac[(r + 3, i)] - dw[r]).abs() < 1e-8, "ang {r} {i}");
                }
            }
        }
    }
}
