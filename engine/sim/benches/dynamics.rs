//! Criterion benchmarks of the arm dynamics hot paths (DESIGN §10): RNEA, ABA, CRBA, FK plus the
//! Jacobian, and one integrator step, each per call on the Baxter model with the hand payload
//! (and ABA once more through the general any-axis formulas, for the z-axis fast path's gain).
//! This file only measures; it must not assert behaviour (the tests do).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use lfd_sim::dynamics::{
    step, ArmModel, ArmState, ExternalWrench, Vector3, BAXTER_S1_OFFLOAD_STIFFNESS,
};

const BAXTER: &str = include_str!("../../../scenarios/robots/baxter_right_arm.urdf");

fn model() -> ArmModel {
    ArmModel::from_urdf(BAXTER, "right_hand")
        .and_then(|m| m.with_gravity_offload("right_s1", BAXTER_S1_OFFLOAD_STIFFNESS))
        .map(|m| {
            m.with_payload(
                1.2,
                [0.0, 0.0, 0.06],
                [
                    [0.00336, 0.0, 0.0],
                    [0.0, 0.00336, 0.0],
                    [0.0, 0.0, 0.00384],
                ],
            )
        })
        .unwrap_or_else(|e| panic!("{e}"))
}

fn bench(c: &mut Criterion) {
    let m = model();
    let q = [0.1, -0.5, 0.3, 1.2, -0.4, 0.8, 0.2];
    let qd = [0.2, -0.1, 0.3, 0.05, -0.2, 0.4, -0.3];
    let qdd = [1.0, -0.5, 0.25, 0.75, -1.5, 2.0, -0.8];
    let tau = m.rnea(&q, &qd, &qdd);
    let wrench =
        ExternalWrench::at_point(Vector3::new(0.0, 0.0, -5.0), Vector3::new(0.8, -0.6, 0.1));
    let state = ArmState { q, qd };

    c.bench_function("rnea", |b| {
        b.iter(|| m.rnea(black_box(&q), black_box(&qd), black_box(&qdd)))
    });
    c.bench_function("gravity", |b| b.iter(|| m.gravity(black_box(&q))));
    c.bench_function("aba", |b| {
        b.iter(|| m.aba(black_box(&q), black_box(&qd), black_box(&tau)))
    });
    c.bench_function("aba_with_wrench", |b| {
        b.iter(|| {
            m.aba_with_wrench(
                black_box(&q),
                black_box(&qd),
                black_box(&tau),
                black_box(&wrench),
            )
        })
    });
    // The joint sines and cosines are memoised per thread on the exact bits of q (two
    // configurations; `dynamics/trig.rs`), so the calls above with one q reuse them, as ABA
    // does inside `simulate` (the controller evaluated the same q just before). Cycling three
    // configurations misses the memo on every call: the cost with the sines computed.
    let q3 = [
        q,
        [0.2, -0.4, 0.1, 1.0, -0.2, 0.6, 0.4],
        [-0.1, -0.6, 0.5, 1.4, -0.6, 1.0, 0.0],
    ];
    let mut k = 0;
    c.bench_function("aba (sincos computed)", |b| {
        b.iter(|| {
            k = (k + 1) % 3;
            m.aba(black_box(&q3[k]), black_box(&qd), black_box(&tau))
        })
    });
    c.bench_function("rnea (sincos computed)", |b| {
        b.iter(|| {
            k = (k + 1) % 3;
            m.rnea(black_box(&q3[k]), black_box(&qd), black_box(&qdd))
        })
    });
    // The same model through the general (any-axis) formulas: what the z-axis fast paths save.
    let general = m.with_general_axis_formulas();
    c.bench_function("aba (general axis formulas)", |b| {
        b.iter(|| general.aba(black_box(&q), black_box(&qd), black_box(&tau)))
    });
    c.bench_function("crba", |b| b.iter(|| m.mass_matrix(black_box(&q))));
    c.bench_function("fk_tip+jacobian", |b| {
        b.iter(|| {
            let t = m.fk_tip(black_box(&q));
            let j = m.jacobian(black_box(&q), &Vector3::zeros());
            (t, j)
        })
    });
    c.bench_function("step", |b| {
        b.iter(|| step(&m, black_box(&state), black_box(&tau), Some(&wrench), 1e-3))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(2));
    targets = bench
}
criterion_main!(benches);
