//! Contact of the tool point with the produce and the board: the Hunt–Crossley normal force,
//! Coulomb friction, the cutting resistance while the blade is engaged, and the 1 kHz stability
//! bound. It owns the contact laws; it must not decide engagement thresholds (that is [`super::peel`]),
//! touch the skin or integrate anything.
//!
//! **Normal force (produce).** `F = k·δ^1.5·(1 + 1.5·c·δ̇)`, clamped to `F ≥ 0` (Hunt & Crossley
//! 1975), δ the penetration of the tool point into the capsule, δ̇ its rate (> 0 approaching).
//! `k = (4/3)·E*·√R_e` (Hertz) with `E* = E/(1 − ν²)` (the steel blade is rigid). The blade edge
//! contact is taken as **crossed cylinders**: the blade's rounded edge (bearing radius
//! r_edge = [`super::BLADE_EDGE_RADIUS_M`]) lies across the produce's axis (radius R), and a
//! crossed-cylinder contact behaves like a sphere on a flat of equivalent radius `R_e = √(r_edge·R)`
//! (Johnson, *Contact Mechanics*, 1985, §4.2). The ellipticity correction of the unequal radii is
//! neglected (it changes k by a factor of order one that does not depend on the force).
//!
//! **Tangential force.** Opposing the tool point's tangential velocity v_t:
//! `F_t = min(R, m_eff·|v_t|/dt)` with `R = μ_b·F_n` (blade on skin), plus `G_c·w` while the blade
//! is engaged (the cutting resistance `F_t ≈ G_c·w + μ·F_n`). The cap `m_eff·|v_t|/dt` is the
//! force that would stop a body of [`M_EFF_KG`] within one tick: Coulomb friction cannot reverse
//! the sliding direction within a step, and near sticking the law becomes viscous with
//! b = m_eff/dt = 300 N·s/m (creep of at most μF_n/b, e.g. 1.7 mm/s at 1 N). The true effective
//! mass at the tool is larger (the hand alone is 1.2 kg), so the cap is conservative.
//!
//! **Board.** A linear spring–damper on the tool point below the board's top
//! ([`BOARD_STIFFNESS_N_PER_M`], [`BOARD_DAMPING_N_S_PER_M`]) with the board's Coulomb friction.
//! Wood's Hertz stiffness would violate the 1 kHz bound at a few newtons, so the board uses a
//! **documented cap** (a quarter of the bound), not sub-stepping: the board only stops a tool that
//! misses the vegetable; 0.003 mm/N of extra give does not change anything measured.
//!
//! **Stability at 1 kHz.** Symplectic Euler on a contact of local stiffness k_l and damping b is
//! stable for `k_l·dt² + 2·b·dt < 4·m_eff`. For Hunt–Crossley at force F: `k_l = ∂F/∂δ =
//! 1.5·k^(2/3)·F^(1/3)`, `b = ∂F/∂δ̇ = 1.5·c·F`. [`stability_ratio`] returns the left side over the
//! right; the tests check it stays below 1 for every produce up to [`MAX_CONTACT_FORCE_N`]. The raw
//! Hertz stiffness passes by orders of magnitude for every produce, so no sub-stepping is needed.

use nalgebra::Vector3;

use super::geometry::SurfaceQuery;
use super::{Board, ContactParams, DT_S};

/// Effective mass at the tool used by the stability bound and the friction cap (kg): DESIGN §7's
/// conservative value for the Baxter arm sideways at the gripper.
pub const M_EFF_KG: f64 = 0.3;
/// Board stiffness (N/m): a quarter of the 1 kHz bound `4·m_eff/dt²` = 1.2·10⁶ N/m.
pub const BOARD_STIFFNESS_N_PER_M: f64 = 3.0e5;
/// Board damping (N·s/m): `2·b·dt` = 0.1 of `4·m_eff`; about 0.1 of critical for the hand's mass.
pub const BOARD_DAMPING_N_S_PER_M: f64 = 60.0;
/// The largest contact force the stability tests cover (N): twice what the arm's 50 N·m joints
/// can push at the tool at half a metre.
pub const MAX_CONTACT_FORCE_N: f64 = 200.0;

/// Hertz/Hunt–Crossley parameters of produce with modulus `e`, Poisson ratio `nu`, radius `r`
/// against a blade edge of bearing radius `edge_r`.
pub fn contact_params(
    e: f64,
    nu: f64,
    r: f64,
    damping_s_per_m: f64,
    blade_mu: f64,
    surface_mu: f64,
    edge_r: f64,
) -> ContactParams {
    let e_star = e / (1.0 - nu * nu);
    let r_eff = (edge_r * r).sqrt();
    ContactParams {
        effective_modulus_pa: e_star,
        effective_radius_m: r_eff,
        stiffness_n_per_m1_5: 4.0 / 3.0 * e_star * r_eff.sqrt(),
        damping_s_per_m,
        blade_friction: blade_mu,
        surface_friction: surface_mu,
    }
}

/// The Hunt–Crossley normal force for penetration `delta_m` and rate `delta_rate_m_per_s`.
#[inline]
pub fn hunt_crossley(p: &ContactParams, delta_m: f64, delta_rate_m_per_s: f64) -> f64 {
    if delta_m <= 0.0 {
        return 0.0;
    }
    let elastic = p.stiffness_n_per_m1_5 * delta_m * delta_m.sqrt();
    (elastic * (1.0 + 1.5 * p.damping_s_per_m * delta_rate_m_per_s)).max(0.0)
}

/// The static penetration at normal force `force_n` (the Hertz law inverted).
pub fn static_penetration_m(p: &ContactParams, force_n: f64) -> f64 {
    libm::cbrt((force_n / p.stiffness_n_per_m1_5) * (force_n / p.stiffness_n_per_m1_5))
}

/// `(k_l·dt² + 2·b·dt) / (4·m_eff)` of Hunt–Crossley contact at force `force_n`: stable below 1.
pub fn stability_ratio(p: &ContactParams, force_n: f64) -> f64 {
    let k = p.stiffness_n_per_m1_5;
    let k_local = 1.5 * libm::cbrt(k * k) * libm::cbrt(force_n);
    let b = 1.5 * p.damping_s_per_m * force_n;
    (k_local * DT_S * DT_S + 2.0 * b * DT_S) / (4.0 * M_EFF_KG)
}

/// The same ratio for the board's linear law.
pub fn board_stability_ratio() -> f64 {
    (BOARD_STIFFNESS_N_PER_M * DT_S * DT_S + 2.0 * BOARD_DAMPING_N_S_PER_M * DT_S)
        / (4.0 * M_EFF_KG)
}

/// A tangential force opposing `v_t` of magnitude `min(resistance, budget)`; returns the force
/// and the budget left (`budget` is `m_eff·|v_t|/dt` initially).
#[inline]
fn oppose(v_t: &Vector3<f64>, resistance_n: f64, budget_n: f64) -> (Vector3<f64>, f64) {
    let speed = v_t.norm();
    if speed <= 0.0 || resistance_n <= 0.0 || budget_n <= 0.0 {
        return (Vector3::zeros(), budget_n);
    }
    let f = resistance_n.min(budget_n);
    (-v_t * (f / speed), budget_n - f)
}

/// The contact of the tool point with the produce and the board in one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactOutcome {
    /// Total contact force on the tool (world, N): produce normal + friction + cutting + board.
    pub force_n: Vector3<f64>,
    /// The produce's Hunt–Crossley normal force (N; 0 without produce contact).
    pub normal_force_n: f64,
    /// The produce contact, if any.
    pub produce: Option<SurfaceQuery>,
    /// The board's normal force (N).
    pub board_force_n: f64,
}

/// The produce part of the contact force: the normal force along the outward normal and the
/// tangential force (friction `mu`, plus `cutting_n` while engaged); returns (force, budget left).
pub fn produce_force(
    q: &SurfaceQuery,
    v_tip: &Vector3<f64>,
    normal_force_n: f64,
    mu: f64,
    cutting_n: f64,
    budget_n: f64,
) -> (Vector3<f64>, f64) {
    let v_n = v_tip.dot(&q.normal);
    let v_t = v_tip - q.normal * v_n;
    let (f_t, left) = oppose(&v_t, mu * normal_force_n + cutting_n, budget_n);
    (q.normal * normal_force_n + f_t, left)
}

/// The normal force of produce contact `q` at tool velocity `v_tip`.
pub fn produce_normal_force(p: &ContactParams, q: &SurfaceQuery, v_tip: &Vector3<f64>) -> f64 {
    let delta = -q.distance_m;
    let delta_rate = -v_tip.dot(&q.normal);
    hunt_crossley(p, delta, delta_rate)
}

/// The board's force on the tool point at `tip` moving at `v_tip` (world); returns (force, normal).
pub fn board_force(
    board: &Board,
    tip: &Vector3<f64>,
    v_tip: &Vector3<f64>,
    budget_n: f64,
) -> (Vector3<f64>, f64) {
    let inside = tip.x >= board.min_xy_m[0]
        && tip.x <= board.max_xy_m[0]
        && tip.y >= board.min_xy_m[1]
        && tip.y <= board.max_xy_m[1];
    let delta = board.top_z_m - tip.z;
    if !inside || delta <= 0.0 {
        return (Vector3::zeros(), 0.0);
    }
    let f_n = (BOARD_STIFFNESS_N_PER_M * delta - BOARD_DAMPING_N_S_PER_M * v_tip.z).max(0.0);
    let v_t = Vector3::new(v_tip.x, v_tip.y, 0.0);
    let (f_t, _) = oppose(&v_t, board.friction * f_n, budget_n);
    (Vector3::new(0.0, 0.0, f_n) + f_t, f_n)
}

/// The friction budget of a tangential speed: the force that stops [`M_EFF_KG`] in one tick.
#[inline]
pub fn friction_budget(v_t_norm: f64) -> f64 {
    M_EFF_KG * v_t_norm / DT_S
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cucumber() -> ContactParams {
        contact_params(2.5e6, 0.37, 0.02, 0.3, 0.5, 0.6, 1.0e-3)
    }

    #[test]
    fn hertz_stiffness_formula() {
        let p = cucumber();
        let e_star = 2.5e6 / (1.0 - 0.37 * 0.37);
        let k = 4.0 / 3.0 * e_star * libm::pow(1.0e-3 * 0.02, 0.25);
        assert!((p.stiffness_n_per_m1_5 / k - 1.0).abs() < 1e-12);
        // static: F(δ(F)) = F
        for f in [0.1, 0.5, 1.0, 5.0, 20.0] {
            let d = static_penetration_m(&p, f);
            assert!((hunt_crossley(&p, d, 0.0) / f - 1.0).abs() < 1e-12, "{f}");
        }
    }

    #[test]
    fn never_pulls() {
        let p = cucumber();
        assert_eq!(hunt_crossley(&p, 1e-3, -1e3), 0.0);
        assert_eq!(hunt_crossley(&p, -1e-3, 0.0), 0.0);
        assert!(hunt_crossley(&p, 1e-3, 0.1) > hunt_crossley(&p, 1e-3, 0.0));
    }

    #[test]
    fn friction_never_reverses_sliding() {
        let v = Vector3::new(0.001, 0.0, 0.0);
        let (f, _) = oppose(&v, 10.0, friction_budget(v.norm()));
        // the impulse over a tick cannot stop more than m_eff's momentum
        assert!(f.norm() * DT_S <= M_EFF_KG * v.norm() * (1.0 + 1e-12));
        assert!(f.x < 0.0);
    }

    #[test]
    fn board_bound_holds() {
        assert!(board_stability_ratio() < 0.5, "{}", board_stability_ratio());
    }
}
