//! Criterion benchmark of one full world tick (DESIGN §10, issue 3): dynamics, hand, contact,
//! peel and sensors, controller excluded, on the Baxter arm holding the peeler with the blade
//! engaged and moving along a cucumber (`scenarios/objects.toml`). One case without a camera
//! frame (32 of 33 ticks) and one with it. This file only measures; the tests assert behaviour.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use lfd_core::types::{Joints, TICK_NS};
use lfd_sim::world::sensors::camera_due;
use lfd_sim::world::testkit::{fold, scene, Placement, Scene};
use lfd_sim::world::{hold_torque, tick, tool_in_world, tool_jacobian};

const HOME: Joints = [0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0];

fn read(rel: &str) -> String {
    let path = format!("{}/../../{rel}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// Gravity compensation, 2 N down and 4 N along the cucumber's axis at the blade, a spring–damper
/// holding the blade on the top line, joint damping.
fn press(sc: &Scene, y0: f64) -> Joints {
    use lfd_sim::dynamics::{SVector, Vector6};
    let (held, q, qd) = (sc.state.robot.grasped, sc.state.robot.q, sc.state.robot.qd);
    let g = hold_torque(&sc.world, held, &q);
    let j = tool_jacobian(&sc.world, held, &q);
    let v = j * SVector::<f64, 7>::from_column_slice(&qd);
    let y = tool_in_world(&sc.world, held, &q).translation.vector.y;
    let f = Vector6::new(
        4.0 - 30.0 * v[0],
        300.0 * (y0 - y) - 30.0 * v[1],
        -2.0 - 30.0 * v[2],
        -0.5 * v[3],
        -0.5 * v[4],
        -0.5 * v[5],
    );
    let jt = j.transpose() * f;
    core::array::from_fn(|i| g[i] + jt[i] - 0.5 * qd[i])
}

fn bench(c: &mut Criterion) {
    let db = read("scenarios/objects.toml");
    let urdf = read("scenarios/robots/baxter_right_arm.urdf");
    let at = Placement {
        gap_m: 0.0,
        axial_m: -0.05,
        angle_rad: core::f64::consts::FRAC_PI_2,
    };
    let mut sc = scene(&db, &urdf, "cucumber", HOME, at, 1).unwrap_or_else(|e| panic!("{e}"));
    let y0 = tool_in_world(&sc.world, sc.state.robot.grasped, &HOME)
        .translation
        .vector
        .y;
    // Run into a steady stroke: pressing, engaged, sliding.
    let mut with_camera = None;
    for _ in 0..600 {
        let tau = press(&sc, y0);
        if camera_due(&sc.state) {
            with_camera = Some((sc.state.clone(), tau));
        }
        let f = tick(&sc.world, &sc.model, &sc.state, &tau, true);
        fold(&sc.model, &mut sc.state, f.events(), TICK_NS).unwrap();
    }
    while camera_due(&sc.state) {
        let tau = press(&sc, y0);
        let f = tick(&sc.world, &sc.model, &sc.state, &tau, true);
        fold(&sc.model, &mut sc.state, f.events(), TICK_NS).unwrap();
    }
    assert!(
        sc.state.robot.blade_engaged,
        "the bench state must have the blade engaged"
    );
    let tau = press(&sc, y0);
    c.bench_function("world tick (engaged stroke, no camera frame)", |b| {
        b.iter(|| {
            black_box(tick(
                &sc.world,
                &sc.model,
                black_box(&sc.state),
                black_box(&tau),
                true,
            ))
        })
    });
    // The arm's step alone on the same state, for the world's share of the tick.
    let arm = sc.world.arm(sc.state.robot.grasped);
    let arm_state = lfd_sim::dynamics::ArmState {
        q: sc.state.robot.q,
        qd: sc.state.robot.qd,
    };
    let wrench = lfd_sim::dynamics::ExternalWrench::at_point(
        sc.state.robot.contact_force_n.into(),
        sc.state.robot.tool_in_world_m.into(),
    );
    c.bench_function("arm step alone (same state)", |b| {
        b.iter(|| {
            black_box(lfd_sim::dynamics::step(
                arm,
                black_box(&arm_state),
                black_box(&tau),
                Some(&wrench),
                1e-3,
            ))
        })
    });
    let (cam_state, cam_tau) = with_camera.expect("a camera frame was due");
    c.bench_function("world tick (with a camera frame)", |b| {
        b.iter(|| {
            black_box(tick(
                &sc.world,
                &sc.model,
                black_box(&cam_state),
                black_box(&cam_tau),
                true,
            ))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
