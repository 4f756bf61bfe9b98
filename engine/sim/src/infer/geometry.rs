//! Contact geometry of the inference (and of the demonstrator's ground truth): the object
//! shapes of the database as convex primitives at a centroid, their signed distance functions,
//! and the signed gap between two shapes. It owns the shape conventions of perception; it must
//! not hold state, draw noise or know about frames.
//!
//! Gaps are signed (negative = overlapping) whenever one of the two shapes is rounded (capsule,
//! sphere): the gap is the minimum of the other shape's SDF along the rounded shape's core
//! segment, less its radius — exact, because the SDF of a convex set is convex along a line, so
//! a golden-section search finds the minimum. Between two unrounded shapes (box, cylinder) the
//! gap is the unsigned distance from alternating projections (0 when they overlap); only static
//! fixtures and containers form such pairs.

use lfd_core::scenario::objects::{ObjectClass, Shape as ClassShape};
use nalgebra::Vector3;

/// A position or direction.
pub type V3 = Vector3<f64>;

/// A convex primitive in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// Segment `a`–`b` swept by a sphere of `radius` (a sphere when a = b).
    Capsule { a: V3, b: V3, radius: f64 },
    /// A box of half extents `half` along the unit axes `ax` (x) and `ay` (y); z is up.
    Box {
        center: V3,
        ax: V3,
        ay: V3,
        half: V3,
    },
    /// An upright cylinder.
    Cylinder {
        center: V3,
        radius: f64,
        half_height: f64,
    },
}

/// Closest point of segment a–b to p, and its parameter in [0, 1].
pub fn closest_on_segment(a: &V3, b: &V3, p: &V3) -> (V3, f64) {
    let ab = b - a;
    let l2 = ab.dot(&ab);
    if l2 <= 1e-18 {
        return (*a, 0.0);
    }
    let t = ((p - a).dot(&ab) / l2).clamp(0.0, 1.0);
    (a + ab * t, t)
}

impl Shape {
    /// Signed distance from `p` to the surface (negative inside).
    pub fn sdf(&self, p: &V3) -> f64 {
        match *self {
            Shape::Capsule { a, b, radius } => {
                (p - closest_on_segment(&a, &b, p).0).norm() - radius
            }
            Shape::Box {
                center,
                ax,
                ay,
                half,
            } => {
                let d = p - center;
                let az = ax.cross(&ay);
                let q = V3::new(
                    d.dot(&ax).abs() - half.x,
                    d.dot(&ay).abs() - half.y,
                    d.dot(&az).abs() - half.z,
                );
                let outside = V3::new(q.x.max(0.0), q.y.max(0.0), q.z.max(0.0)).norm();
                outside + q.x.max(q.y).max(q.z).min(0.0)
            }
            Shape::Cylinder {
                center,
                radius,
                half_height,
            } => {
                let d = p - center;
                let dr = (d.x * d.x + d.y * d.y).sqrt() - radius;
                let dz = d.z.abs() - half_height;
                let outside = (dr.max(0.0) * dr.max(0.0) + dz.max(0.0) * dz.max(0.0)).sqrt();
                outside + dr.max(dz).min(0.0)
            }
        }
    }

    /// The closest point of the solid to `p` (p itself when inside).
    pub fn project(&self, p: &V3) -> V3 {
        match *self {
            Shape::Capsule { a, b, radius } => {
                let q = closest_on_segment(&a, &b, p).0;
                let d = p - q;
                let n = d.norm();
                if n <= radius {
                    *p
                } else {
                    q + d * (radius / n)
                }
            }
            Shape::Box {
                center,
                ax,
                ay,
                half,
            } => {
                let d = p - center;
                let az = ax.cross(&ay);
                let x = d.dot(&ax).clamp(-half.x, half.x);
                let y = d.dot(&ay).clamp(-half.y, half.y);
                let z = d.dot(&az).clamp(-half.z, half.z);
                center + ax * x + ay * y + az * z
            }
            Shape::Cylinder {
                center,
                radius,
                half_height,
            } => {
                let d = p - center;
                let r = (d.x * d.x + d.y * d.y).sqrt();
                let s = if r > radius { radius / r } else { 1.0 };
                V3::new(
                    center.x + d.x * s,
                    center.y + d.y * s,
                    center.z + d.z.clamp(-half_height, half_height),
                )
            }
        }
    }

    /// A point inside the shape (its centre).
    pub fn center(&self) -> V3 {
        match *self {
            Shape::Capsule { a, b, .. } => (a + b) * 0.5,
            Shape::Box { center, .. } | Shape::Cylinder { center, .. } => center,
        }
    }
}

/// Minimum of a convex function on [0, 1] by golden-section search (plus the end points).
fn min_on_unit<F: Fn(f64) -> f64>(f: F) -> f64 {
    const INV_PHI: f64 = 0.618_033_988_749_894_9;
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    let mut x1 = hi - INV_PHI * (hi - lo);
    let mut x2 = lo + INV_PHI * (hi - lo);
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..40 {
        if f1 <= f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - INV_PHI * (hi - lo);
            f1 = f(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + INV_PHI * (hi - lo);
            f2 = f(x2);
        }
    }
    f1.min(f2).min(f(0.0)).min(f(1.0))
}

/// Signed gap between two shapes (see the module doc).
pub fn gap(a: &Shape, b: &Shape) -> f64 {
    match (a, b) {
        (Shape::Capsule { a: p, b: q, radius }, other)
        | (other, Shape::Capsule { a: p, b: q, radius }) => {
            let d = q - p;
            if d.norm() <= 1e-12 {
                return other.sdf(p) - radius;
            }
            min_on_unit(|t| other.sdf(&(p + d * t))) - radius
        }
        _ => {
            // Alternating projections converge to a closest pair of two disjoint convex sets.
            let mut xb = b.project(&a.center());
            let mut xa = a.project(&xb);
            for _ in 0..32 {
                xb = b.project(&xa);
                xa = a.project(&xb);
            }
            (xa - xb).norm()
        }
    }
}

/// Smallest half extent of a class: the scale of its shape model's error, which the contact
/// thresholds grow with.
pub fn contact_scale_m(c: &ObjectClass) -> f64 {
    match c.shape {
        ClassShape::Box => c.size_m.map_or(0.01, |s| 0.5 * s[0].min(s[1]).min(s[2])),
        ClassShape::Cylinder => c.radius_m.min(0.5 * c.length_m),
        ClassShape::Capsule | ClassShape::Sphere => c.radius_m,
    }
}

/// Largest extent of a class (m): a capsule's length, a box's longest side.
pub fn extent_m(c: &ObjectClass) -> f64 {
    let box_max = c.size_m.map_or(0.0, |s| s[0].max(s[1]).max(s[2]));
    c.length_m.max(2.0 * c.radius_m).max(box_max)
}

/// Radius of a tool's capsule when held: its radius, or half the thinner of a box's two
/// smaller sides (a peeler's blade is wide but thin).
pub fn tool_radius_m(c: &ObjectClass) -> f64 {
    match (c.shape, c.size_m) {
        (ClassShape::Box, Some(s)) => {
            let mut v = [s[0], s[1], s[2]];
            v.sort_by(f64::total_cmp);
            0.5 * v[0].max(1e-3)
        }
        _ => c.radius_m.max(1e-3),
    }
}

/// The shape of an object of class `c` with its centroid at `center` and yaw `yaw_rad`, lying
/// or standing as the database says (produce and tools lie along their yaw axis).
pub fn object_shape(c: &ObjectClass, center: V3, yaw_rad: f64) -> Shape {
    let ax = V3::new(libm::cos(yaw_rad), libm::sin(yaw_rad), 0.0);
    let ay = V3::new(-ax.y, ax.x, 0.0);
    match c.shape {
        ClassShape::Capsule => {
            let h = (0.5 * c.length_m - c.radius_m).max(0.0);
            Shape::Capsule {
                a: center - ax * h,
                b: center + ax * h,
                radius: c.radius_m,
            }
        }
        ClassShape::Sphere => Shape::Capsule {
            a: center,
            b: center,
            radius: c.radius_m,
        },
        ClassShape::Box => {
            let s = c.size_m.unwrap_or([0.02, 0.02, 0.02]);
            Shape::Box {
                center,
                ax,
                ay,
                half: V3::new(0.5 * s[0], 0.5 * s[1], 0.5 * s[2]),
            }
        }
        ClassShape::Cylinder => Shape::Cylinder {
            center,
            radius: c.radius_m,
            half_height: 0.5 * c.length_m,
        },
    }
}

/// A held tool of class `c`: a capsule through its centroid along the hand's pointing
/// direction `dir` (unit), as long as the tool.
pub fn held_tool_shape(c: &ObjectClass, center: V3, dir: V3) -> Shape {
    let r = tool_radius_m(c);
    let h = (0.5 * extent_m(c) - r).max(0.0);
    Shape::Capsule {
        a: center - dir * h,
        b: center + dir * h,
        radius: r,
    }
}

/// The working end of a held tool: its centroid plus half its length along `dir`.
pub fn held_tool_tip(c: &ObjectClass, center: V3, dir: V3) -> V3 {
    center + dir * (0.5 * extent_m(c))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn capsule_on_box_touches() {
        let board = Shape::Box {
            center: V3::new(0.0, 0.0, -0.01),
            ax: V3::x(),
            ay: V3::y(),
            half: V3::new(0.15, 0.1, 0.01),
        };
        let cuc = Shape::Capsule {
            a: V3::new(-0.08, 0.0, 0.02),
            b: V3::new(0.08, 0.0, 0.02),
            radius: 0.02,
        };
        assert!(gap(&cuc, &board).abs() < 1e-9);
        assert!(gap(&board, &cuc).abs() < 1e-9);
        let lifted = Shape::Capsule {
            a: V3::new(-0.08, 0.0, 0.05),
            b: V3::new(0.08, 0.0, 0.07),
            radius: 0.02,
        };
        assert!((gap(&lifted, &board) - 0.03).abs() < 1e-6);
    }

    #[test]
    fn signed_inside_and_unrounded_pairs() {
        let cyl = Shape::Cylinder {
            center: V3::zeros(),
            radius: 0.08,
            half_height: 0.035,
        };
        let s = Shape::Capsule {
            a: V3::zeros(),
            b: V3::zeros(),
            radius: 0.04,
        };
        assert!((gap(&s, &cyl) - (-0.075)).abs() < 1e-9);
        let b = Shape::Box {
            center: V3::new(0.2, 0.0, 0.0),
            ax: V3::x(),
            ay: V3::y(),
            half: V3::new(0.05, 0.05, 0.05),
        };
        assert!((gap(&cyl, &b) - 0.07).abs() < 1e-6);
    }
}
