//! Inference from one demonstration (issue 4): the evaluation on a generated set of synthetic
//! demonstrations with known ground truth (PIK boundary F1 within ±0.3 s, segment accuracy),
//! the paper's cucumber policy, the other tasks' skills, the recorded-CSV reader at 10, 30 and
//! 60 Hz and on every error case, and recordings unlike our demonstrator (motion-capture
//! markers, other rates and noise, a second hand holding the cucumber).
//!
//! The recorded demonstration in `scenarios/demos/` is generated here ([`mocap_csv`]) from a
//! hand trajectory of its own (spline through via points, its own body and grip, marker offsets,
//! 1 mm noise); `recorded_demo_file_is_reproducible` checks the file against the generator
//! (`LFD_REGENERATE_DEMOS=1` rewrites it). Run with
//! `cargo test -p lfd-tests inference -- --nocapture` to see the numbers.

use std::path::PathBuf;

use lfd_core::scenario::demo::{DemoAction, DemoSpec};
use lfd_core::scenario::{Model, SourceFile, Sources};
use lfd_core::state::DemoState;
use lfd_core::types::{ContactFeature, Skill};
use lfd_sim::demo::{DemoPlan, GroundTruthContact, GroundTruthSegment};
use lfd_sim::infer::{infer, InferModel, Inference};
use rand_chacha::ChaCha8Rng;
use rand_core::{RngCore, SeedableRng};

/// The synthetic demonstrations of the evaluation set and of the classifier's examples: the
/// whole peeling demonstration (the default), the paper's one-stroke protocol, a pick-and-place
/// and a scoop.
pub(crate) const SYNTHETIC_TASKS: [&str; 4] = [
    "cucumber.toml",
    "paper_one_stroke.toml",
    "pick_place.toml",
    "scoop.toml",
];

fn repo() -> PathBuf {
    match option_env!("LFD_REPO") {
        Some(p) => PathBuf::from(p),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(".."),
    }
}

fn scenarios() -> PathBuf {
    repo().join("scenarios")
}

fn read(path: &std::path::Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The sources of `scenarios/<name>` (paths as the scenario names them).
fn sources(name: &str) -> Sources {
    let dir = scenarios();
    let path = dir.join(name);
    let text = read(&path);
    let refs = lfd_core::scenario::references(name, &text).unwrap_or_else(|e| panic!("{e}"));
    let load = |rel: &str| SourceFile {
        path: rel.to_string(),
        text: read(&dir.join(rel)),
    };
    Sources {
        scenario: SourceFile {
            path: name.to_string(),
            text,
        },
        database: load(&refs.database),
        robot: load(&refs.robot),
        skills: load(&refs.skills),
        demo_csv: refs.demo_csv.as_deref().map(load),
    }
}

pub(crate) fn model(name: &str) -> Model {
    Model::compile(&sources(name), None).unwrap_or_else(|e| panic!("{e}"))
}

/// Every frame of a plan, as the reducer would fold them.
fn perceive(plan: &DemoPlan, seed: u64) -> DemoState {
    plan.perceive_all(seed)
}

pub(crate) fn run(m: &Model, seed: u64) -> (DemoPlan, Inference) {
    let plan = DemoPlan::compile(m).unwrap_or_else(|e| panic!("{e}"));
    let im = InferModel::compile(m).unwrap_or_else(|e| panic!("{e}"));
    let demo = perceive(&plan, seed);
    let inf = infer(m, &im, &demo).unwrap_or_else(|e| panic!("{e}"));
    (plan, inf)
}

fn skills(inf: &Inference) -> Vec<Skill> {
    inf.segments.iter().map(|s| s.skill).collect()
}

fn policy_skills(inf: &Inference) -> Vec<(Skill, bool)> {
    inf.policy
        .steps
        .iter()
        .map(|s| (s.skill, s.transition))
        .collect()
}

// ---------------------------------------------------------------------------------------------
// The generated evaluation set
// ---------------------------------------------------------------------------------------------

/// Uniform in [lo, hi) from a ChaCha stream (the test's own variation, not the engine's).
fn uni(r: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * ((r.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
}

/// Variant `v` of a task: another seed, noise level, tempo, scene placement and stroke.
pub(crate) fn variant(base: &Model, v: u64) -> Model {
    let mut m = base.clone();
    let mut r = ChaCha8Rng::seed_from_u64(0x1fd0_0000 + v);
    m.seed = 1000 + v;
    let (dx, dy) = (uni(&mut r, -0.03, 0.03), uni(&mut r, -0.03, 0.03));
    for (o, so) in m.objects.iter_mut().zip(m.spec.objects.iter_mut()) {
        o.position_m[0] += dx;
        o.position_m[1] += dy;
        so.position_m = o.position_m;
    }
    let tempo = uni(&mut r, 0.8, 1.3);
    let levels = [
        ([0.005, 0.008], 0.0, 0.002),
        ([0.008, 0.012], 0.02, 0.003),
        ([0.012, 0.015], 0.05, 0.005),
    ];
    let (jitter, dropout, obj_noise) = levels[(v % 3) as usize];
    if let DemoSpec::Synthetic(s) = &mut m.spec.demo {
        s.noise.hand_jitter_m = jitter;
        s.noise.dropout_probability = dropout;
        s.noise.object_noise_m = obj_noise;
        s.start_hand_m[0] += dx + uni(&mut r, -0.03, 0.03);
        s.start_hand_m[1] += dy + uni(&mut r, -0.03, 0.03);
        let stroke = uni(&mut r, 0.12, 0.15);
        for step in &mut s.steps {
            step.duration_s *= tempo * uni(&mut r, 0.9, 1.1);
            if let (None, Some(t)) = (&step.object, &mut step.to_m) {
                t[0] += dx;
                t[1] += dy;
            }
            if step.action == DemoAction::Stroke {
                if let Some(t) = &mut step.to_m {
                    t[0] = -0.08 + stroke;
                }
            }
        }
    }
    m
}

/// Matches detected keypoint times to ground-truth contact times within `tol_ns`, one to one,
/// nearest first: (true positives, detections, truths, |error| of each match in ns).
fn match_times(detected: &[u64], truth: &[u64], tol_ns: u64) -> (usize, usize, usize, Vec<u64>) {
    let mut pairs: Vec<(u64, usize, usize)> = Vec::new();
    for (i, d) in detected.iter().enumerate() {
        for (j, t) in truth.iter().enumerate() {
            let e = d.abs_diff(*t);
            if e <= tol_ns {
                pairs.push((e, i, j));
            }
        }
    }
    pairs.sort_unstable();
    let (mut used_d, mut used_t) = (vec![false; detected.len()], vec![false; truth.len()]);
    let mut errors = Vec::new();
    for (e, i, j) in pairs {
        if !used_d[i] && !used_t[j] {
            used_d[i] = true;
            used_t[j] = true;
            errors.push(e);
        }
    }
    (errors.len(), detected.len(), truth.len(), errors)
}

/// Ground-truth keypoint times: one per distinct frame of the contact flips.
fn truth_times(gt: &[GroundTruthContact]) -> Vec<u64> {
    let mut frames: Vec<(u32, u64)> = gt.iter().map(|g| (g.frame, g.t_ns)).collect();
    frames.sort_unstable();
    frames.dedup_by_key(|f| f.0);
    frames.into_iter().map(|f| f.1).collect()
}

fn overlap(a: (u32, u32), b: (u32, u32)) -> u32 {
    (a.1.min(b.1) + 1).saturating_sub(a.0.max(b.0))
}

/// Ground-truth segments whose label equals the class of the detected segment overlapping them
/// most (stricter than [`segment_hits`]: a missed keypoint merges two true segments into one
/// detected segment, which can be right for only one of them).
fn truth_segment_hits(inf: &Inference, gt: &[GroundTruthSegment]) -> (usize, usize) {
    let hits = gt
        .iter()
        .filter(|g| {
            let best = inf.segments.iter().max_by_key(|s| {
                overlap((g.frame_start, g.frame_end), (s.frame_start, s.frame_end))
            });
            best.is_some_and(|s| Some(s.skill) == g.skill)
        })
        .count();
    (hits, gt.len())
}

/// Detected segments whose class equals the label of the ground-truth segment they overlap most.
fn segment_hits(inf: &Inference, gt: &[GroundTruthSegment]) -> (usize, usize, Vec<String>) {
    let mut hits = 0;
    let mut misses = Vec::new();
    for s in &inf.segments {
        let best = gt
            .iter()
            .max_by_key(|g| overlap((g.frame_start, g.frame_end), (s.frame_start, s.frame_end)))
            .and_then(|g| g.skill);
        if best == Some(s.skill) {
            hits += 1;
        } else {
            misses.push(format!(
                "segment {} [{}..{}] {} vs truth {:?}",
                s.index,
                s.frame_start,
                s.frame_end,
                s.skill,
                best.map(|b| b.name())
            ));
        }
    }
    (hits, inf.segments.len(), misses)
}

#[derive(Default)]
struct Score {
    demos: usize,
    tp: usize,
    detected: usize,
    truth: usize,
    hits: usize,
    segments: usize,
    truth_hits: usize,
    truth_segments: usize,
    errors_ns: Vec<u64>,
}

impl Score {
    fn add(&mut self, o: &Score) {
        self.demos += o.demos;
        self.tp += o.tp;
        self.detected += o.detected;
        self.truth += o.truth;
        self.hits += o.hits;
        self.segments += o.segments;
        self.truth_hits += o.truth_hits;
        self.truth_segments += o.truth_segments;
        self.errors_ns.extend(&o.errors_ns);
    }
    fn line(&self, name: &str) -> String {
        let mut e = self.errors_ns.clone();
        e.sort_unstable();
        let mean = e.iter().sum::<u64>() as f64 / e.len().max(1) as f64 * 1e-9;
        let p95 = e
            .get((e.len() * 95 / 100).min(e.len().saturating_sub(1)))
            .copied()
            .unwrap_or(0) as f64
            * 1e-9;
        format!(
            "  {name:18} demos {:3}  PIK F1 {:.3} (tp {} / detected {} / true {}), |Δt| mean {:.3} s p95 {:.3} s  segment accuracy {:.3} ({}/{}), true segments right {:.3} ({}/{})",
            self.demos,
            self.f1(),
            self.tp,
            self.detected,
            self.truth,
            mean,
            p95,
            self.accuracy(),
            self.hits,
            self.segments,
            self.truth_hits as f64 / self.truth_segments.max(1) as f64,
            self.truth_hits,
            self.truth_segments
        )
    }
    fn f1(&self) -> f64 {
        let p = self.tp as f64 / self.detected.max(1) as f64;
        let r = self.tp as f64 / self.truth.max(1) as f64;
        if p + r == 0.0 {
            0.0
        } else {
            2.0 * p * r / (p + r)
        }
    }
    fn accuracy(&self) -> f64 {
        self.hits as f64 / self.segments.max(1) as f64
    }
}

/// The first variant of the evaluation set: the classifier's training examples are variants
/// 0..skill_examples::PER_TASK, so the two share no demonstration (no seed).
const FIRST_EVALUATED: u64 = crate::skill_examples::PER_TASK;

/// Scores `per_task` variants of every task (from [`FIRST_EVALUATED`] on), with `noise`
/// overriding the variants' levels.
fn evaluate(
    per_task: u64,
    noise: Option<([f64; 2], f64, f64)>,
    verbose: bool,
) -> (Vec<(String, Score)>, Score) {
    const TOL_NS: u64 = 300_000_000;
    let mut total = Score::default();
    let mut rows = Vec::new();
    for task in SYNTHETIC_TASKS {
        let base = model(task);
        let mut s = Score::default();
        for v in FIRST_EVALUATED..FIRST_EVALUATED + per_task {
            let mut m = variant(&base, v);
            if let (Some((jitter, dropout, obj)), DemoSpec::Synthetic(d)) =
                (noise, &mut m.spec.demo)
            {
                d.noise.hand_jitter_m = jitter;
                d.noise.dropout_probability = dropout;
                d.noise.object_noise_m = obj;
            }
            let (plan, inf) = run(&m, m.seed);
            let det: Vec<u64> = inf.piks.iter().map(|p| p.frame_time_ns).collect();
            let truth = truth_times(&plan.ground_truth());
            let (tp, d, t, errors) = match_times(&det, &truth, TOL_NS);
            let (hits, n, misses) = segment_hits(&inf, &plan.ground_truth_segments());
            if verbose && (tp != d || tp != t || !misses.is_empty()) {
                let secs = |v: &[u64]| v.iter().map(|x| *x as f64 * 1e-9).collect::<Vec<_>>();
                println!("    {task} variant {v}: PIK {tp}/{d} detected, {t} true; detected {:?} s, true {:?} s; {misses:?}", secs(&det), secs(&truth));
            }
            let (truth_hits, truth_segments) =
                truth_segment_hits(&inf, &plan.ground_truth_segments());
            s.add(&Score {
                demos: 1,
                tp,
                detected: d,
                truth: t,
                hits,
                segments: n,
                truth_hits,
                truth_segments,
                errors_ns: errors,
            });
        }
        total.add(&s);
        rows.push((task.to_string(), s));
    }
    (rows, total)
}

#[test]
fn evaluation_set_pik_f1_and_segment_accuracy() {
    const PER_TASK: u64 = 20;
    println!("inference evaluation: {PER_TASK} synthetic demonstrations per task (seeds {}.., none of them a training demonstration of the classifier), noise levels cycling hand jitter 5–8 / 8–12 / 12–15 mm, dropout 0 / 2 / 5 %, object noise 2 / 3 / 5 mm; tempo 0.8–1.3; scene shifted ±3 cm; PIK matched within ±0.3 s", 1000 + FIRST_EVALUATED);
    let (rows, total) = evaluate(PER_TASK, None, true);
    // No evaluated demonstration is a training row of the classifier.
    let examples = std::fs::read_to_string(repo().join("scenarios/skills/skills.csv")).unwrap();
    let trained: Vec<&str> = examples
        .lines()
        .filter_map(|l| l.split(',').next())
        .collect();
    for task in SYNTHETIC_TASKS {
        let name = task.trim_end_matches(".toml");
        for v in FIRST_EVALUATED..FIRST_EVALUATED + PER_TASK {
            let id = format!("{name}/{v}");
            assert!(
                !trained.contains(&id.as_str()),
                "{id} is both trained on and evaluated"
            );
        }
        assert!(
            trained.iter().any(|t| t.starts_with(&format!("{name}/"))),
            "skills.csv has no training row of {name}: the disjointness check would be empty"
        );
    }
    for (task, s) in &rows {
        println!("{}", s.line(task));
    }
    println!("{}", total.line("all"));
    assert!(total.demos >= 50);
    assert!(total.f1() >= 0.95, "PIK F1 {:.3} < 0.95", total.f1());
    // README.md states this run's figures (the line `all` above).
    let readme = std::fs::read_to_string(repo().join("README.md")).unwrap();
    let claim = format!(
        "PIK boundary F1 (±0.3 s) {:.3} ({}/{}), segment classification accuracy {:.3} ({}/{})",
        total.f1(),
        total.tp,
        total.truth,
        total.accuracy(),
        total.hits,
        total.segments
    );
    assert!(readme.contains(&claim), "README.md must say: {claim}");
    assert!(
        total.accuracy() >= 0.95,
        "segment accuracy {:.3} < 0.95",
        total.accuracy()
    );
    // Beyond the Kinect's range (DESIGN §7: 5–15 mm): reported, not required.
    for (jitter, dropout, obj) in [([0.02, 0.02], 0.05, 0.005), ([0.03, 0.03], 0.10, 0.008)] {
        let (_, s) = evaluate(10, Some((jitter, dropout, obj)), false);
        println!(
            "{}",
            s.line(&format!(
                "stress {:.0} mm {:.0}%",
                jitter[0] * 1e3,
                dropout * 1e2
            ))
        );
    }
}

// ---------------------------------------------------------------------------------------------
// The scenarios' policies
// ---------------------------------------------------------------------------------------------

#[test]
fn the_one_stroke_policy_is_the_papers() {
    let m = model("paper_one_stroke.toml");
    let (_, inf) = run(&m, m.seed);
    println!(
        "cucumber: PIKs {:?}",
        inf.piks
            .iter()
            .map(|p| (p.frame, p.feature, p.new_value))
            .collect::<Vec<_>>()
    );
    println!(
        "cucumber: policy {:?}",
        inf.policy
            .steps
            .iter()
            .map(|s| (s.skill.name(), s.goal_state.as_str(), s.transition))
            .collect::<Vec<_>>()
    );
    let cucumber = m.object_by_name("cucumber").unwrap().id;
    assert_eq!(inf.piks.len(), 2, "touch and lift-off");
    assert_eq!(
        skills(&inf),
        vec![Skill::Approach, Skill::MoveWithContact, Skill::Retract]
    );
    assert_eq!(
        policy_skills(&inf),
        vec![
            (Skill::Approach, false),
            (Skill::MoveToContact, true),
            (Skill::MoveWithContact, false),
            (Skill::Retract, false)
        ]
    );
    let steps = &inf.policy.steps;
    assert!(
        steps.iter().all(|s| s.object == Some(cucumber)),
        "every step acts on the cucumber (approach: its edge)"
    );
    assert_eq!(steps[0].goal_state, "unpeeled");
    assert_eq!(steps[1].goal_state, "unpeeled");
    assert_eq!(
        steps[2].goal_state, "peeled",
        "goal `peeled` after move with contact (paper §IV-B)"
    );
    assert!(!inf.policy.goal_from_task_context);
    // The approach ends at the cucumber's near edge: the last relative sample of segment 1.
    let last = *inf.segments[0].relative_trajectory_m.last().unwrap();
    assert!(
        last[0] < -0.05,
        "approach ends at the edge, x = {:.3} m from the centre",
        last[0]
    );
}

#[test]
fn pick_place_infers_its_skills() {
    let m = model("pick_place.toml");
    let (_, inf) = run(&m, m.seed);
    println!(
        "pick_place: policy {:?}",
        inf.policy
            .steps
            .iter()
            .map(|s| (s.skill.name(), s.goal_state.as_str(), s.transition))
            .collect::<Vec<_>>()
    );
    assert_eq!(
        skills(&inf),
        vec![
            Skill::Approach,
            Skill::Grasp,
            Skill::Transport,
            Skill::Release,
            Skill::Retract
        ]
    );
    assert!(inf.policy.steps.iter().all(|s| !s.transition));
    let bowl = m.object_by_name("bowl").unwrap().id;
    let release = &inf.policy.steps[3];
    assert_eq!(
        (release.goal_state.as_str(), inf.details.goal_objects[3]),
        ("filled", Some(bowl))
    );
}

#[test]
fn scoop_infers_scoop_and_unscoop() {
    let m = model("scoop.toml");
    let (_, inf) = run(&m, m.seed);
    println!(
        "scoop: policy {:?}",
        inf.policy
            .steps
            .iter()
            .map(|s| (s.skill.name(), s.goal_state.as_str(), s.transition))
            .collect::<Vec<_>>()
    );
    assert_eq!(
        skills(&inf),
        vec![
            Skill::Approach,
            Skill::Scoop,
            Skill::Transport,
            Skill::Unscoop,
            Skill::Retract
        ]
    );
    let cup = m.object_by_name("cup").unwrap().id;
    assert_eq!(inf.segments[3].object, Some(cup));
    assert_eq!(inf.policy.steps[3].goal_state, "filled");
}

#[test]
fn demo_frames_are_pure_and_deterministic() {
    let m = model("cucumber.toml");
    let plan = DemoPlan::compile(&m).unwrap();
    let a = plan.frame(17, 5, 1234);
    let b = plan.frame(17, 5, 1234);
    assert_eq!(a, b);
    assert_ne!(plan.frame(17, 6, 1234), a, "another seed draws other noise");
    let joints: Vec<u8> = plan.frame(3, 5, 0).joints.iter().map(|j| j.joint).collect();
    assert!(joints.is_empty() || joints == (0..25).collect::<Vec<u8>>());
    let s1 = perceive(&plan, 9);
    let s2 = perceive(&plan, 9);
    assert_eq!(s1, s2);
}

// ---------------------------------------------------------------------------------------------
// Recorded demonstrations
// ---------------------------------------------------------------------------------------------

/// Options of a generated motion-capture recording.
#[derive(Debug, Clone, Copy)]
struct Mocap {
    rate_hz: f64,
    noise_m: f64,
    seed: u64,
    /// A left hand holding the cucumber's far end (HandLeft columns; the cucumber sways).
    second_hand: bool,
    /// Write state columns.
    states: bool,
}

fn catmull_rom(p: &[[f64; 3]], u: f64) -> [f64; 3] {
    // Uniform Catmull–Rom through the points, u in [0, 1] over the whole curve.
    let n = p.len() - 1;
    let x = (u.clamp(0.0, 1.0) * n as f64).min(n as f64 - 1e-9);
    let i = x.floor() as usize;
    let t = x - i as f64;
    let g = |k: isize| p[(k.clamp(0, n as isize)) as usize];
    let (p0, p1, p2, p3) = (
        g(i as isize - 1),
        g(i as isize),
        g(i as isize + 1),
        g(i as isize + 2),
    );
    let mut out = [0.0; 3];
    for a in 0..3 {
        out[a] = 0.5
            * (2.0 * p1[a]
                + (-p0[a] + p2[a]) * t
                + (2.0 * p0[a] - 5.0 * p1[a] + 4.0 * p2[a] - p3[a]) * t * t
                + (-p0[a] + 3.0 * p1[a] - 3.0 * p2[a] + p3[a]) * t * t * t);
    }
    out
}

fn smoothstep(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// An approximately standard normal draw without transcendentals (Irwin–Hall: the sum of 12
/// uniforms less 6), so the generated file is the same on every machine.
fn gauss(r: &mut ChaCha8Rng) -> f64 {
    (0..12).map(|_| uni(r, 0.0, 1.0)).sum::<f64>() - 6.0
}

/// A smooth bump on [0, 1]: 0 at both ends, 1 in the middle.
fn bump(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    16.0 * u * u * (1.0 - u) * (1.0 - u)
}

/// A triangle wave of period `p` in [−1, 1].
fn triangle(t: f64, p: f64) -> f64 {
    let x = (t / p).rem_euclid(1.0);
    if x < 0.5 {
        4.0 * x - 1.0
    } else {
        3.0 - 4.0 * x
    }
}

/// The default demonstration is a whole one: the peeler picked up from the board, three strokes,
/// the peeler put down. Its keypoints are the touch of the handle, the lift-off from the board,
/// each stroke's touch and lift-off, the put-down and the release; its policy picks the peeler
/// up, strokes three times with the transitions between, and puts it down.
#[test]
fn the_whole_demonstration_picks_up_strokes_three_times_and_puts_down() {
    let m = model("cucumber.toml");
    let (_, inf) = run(&m, m.seed);
    let peeler = m.object_by_name("peeler").unwrap().id;
    let cucumber = m.object_by_name("cucumber").unwrap().id;
    let names: Vec<String> = inf
        .policy
        .steps
        .iter()
        .map(|s| format!("{}{}", s.skill.name(), if s.transition { "*" } else { "" }))
        .collect();
    println!(
        "whole demonstration: {} PIKs, policy {names:?}",
        inf.piks.len()
    );
    assert!(inf.piks.len() >= 8, "{} keypoints", inf.piks.len());
    let on_cucumber = |v: bool| {
        inf.piks
            .iter()
            .filter(|p| {
                p.feature == ContactFeature::Phi
                    && p.new_value == v
                    && p.objects.contains(&peeler)
                    && p.objects.contains(&cucumber)
            })
            .count()
    };
    assert_eq!(
        (on_cucumber(true), on_cucumber(false)),
        (3, 3),
        "three strokes"
    );
    let strokes: Vec<_> = inf
        .policy
        .steps
        .iter()
        .filter(|s| s.skill == Skill::MoveWithContact)
        .collect();
    assert_eq!(strokes.len(), 3, "{names:?}");
    assert!(
        strokes.iter().all(|s| s.object == Some(cucumber)),
        "{names:?}"
    );
    let first = &inf.policy.steps[0];
    assert_eq!((first.skill, first.object), (Skill::Approach, Some(peeler)));
    let skills: Vec<Skill> = inf.policy.steps.iter().map(|s| s.skill).collect();
    let at = |k: Skill| skills.iter().position(|s| *s == k);
    let (grasp, release) = (at(Skill::Grasp), at(Skill::Release));
    assert!(
        grasp.is_some_and(|g| g < skills
            .iter()
            .position(|s| *s == Skill::MoveWithContact)
            .unwrap()),
        "{names:?}"
    );
    assert!(
        release.is_some_and(|r| r > skills
            .iter()
            .rposition(|s| *s == Skill::MoveWithContact)
            .unwrap()),
        "{names:?}"
    );
    assert_eq!(skills.last(), Some(&Skill::Retract), "{names:?}");
}

/// A motion-capture style recording of peeling the cucumber of `cucumber.toml`, unlike our
/// demonstrator: the blade follows a Catmull–Rom spline through via points with smoothstep
/// timing (no minimum-jerk, no pause), the hand is pitched 45° and yawed its own way, the grip
/// sits 3 cm behind the tool's centre, markers sit off the Kinect joint centres (back of the hand,
/// wrist bone, index fingertip), the stroke wiggles sideways, and there is a 0.1 s marker
/// dropout of the hand tip. Returns the CSV text and the true touch and lift-off times.
fn mocap_csv(o: Mocap) -> (String, f64, f64) {
    let c = [0.70, -0.40, -0.128]; // the cucumber's centroid
    let top = c[2] + 0.022 - 0.001;
    let approach = [
        [0.46, -0.29, 0.10],
        [0.55, -0.36, 0.03],
        [0.60, -0.40, -0.06],
        [0.618, -0.40, top + 0.012],
        [0.62, -0.40, top],
    ];
    let (t_rest, t_app, t_stroke, t_lift) = (0.4, 1.7, 1.3, 0.9);
    let duration = t_rest + t_app + t_stroke + t_lift + 0.4;
    let stroke_len = 0.13;
    let mut r = ChaCha8Rng::seed_from_u64(o.seed);
    let blade_at = |t: f64| -> [f64; 3] {
        if t < t_rest {
            approach[0]
        } else if t < t_rest + t_app {
            catmull_rom(&approach, smoothstep((t - t_rest) / t_app))
        } else if t < t_rest + t_app + t_stroke {
            let u = smoothstep((t - t_rest - t_app) / t_stroke);
            [0.62 + stroke_len * u, -0.40 + 0.004 * bump(u), top]
        } else {
            let u = smoothstep((t - t_rest - t_app - t_stroke) / t_lift);
            let s = [0.62 + stroke_len, -0.40, top];
            [s[0] + 0.03 * u, s[1] + 0.02 * u, s[2] + 0.14 * u * u.sqrt()]
        }
    };
    // Pitched 45° down, yawed 20° to the right: cos/sin written out (no transcendentals).
    let (cp, sp, cy, sy) = (
        0.707_106_781_186_547_5,
        0.707_106_781_186_547_5,
        0.939_692_620_785_908_4,
        -0.342_020_143_325_668_7,
    );
    let d = [cp * cy, cp * sy, -sp];
    let tool_len = 0.17;
    let grip = 0.03; // the palm 3 cm behind the tool's centre
    let mut header = String::from("t_s,WristRight_x,WristRight_y,WristRight_z,HandRight_x,HandRight_y,HandRight_z,HandTipRight_x,HandTipRight_y,HandTipRight_z");
    if o.second_hand {
        header.push_str(",HandLeft_x,HandLeft_y,HandLeft_z");
    }
    header.push_str(",obj.cutting_board.x,obj.cutting_board.y,obj.cutting_board.z,obj.cucumber.x,obj.cucumber.y,obj.cucumber.z,obj.peeler.x,obj.peeler.y,obj.peeler.z");
    if o.states {
        header.push_str(",state.cucumber");
    }
    let mut text = format!(
        "# Generated by tests/src/inference.rs (mocap_csv): a motion-capture style recording of peeling the\n# cucumber of scenarios/cucumber.toml at {} Hz, markers converted to Kinect joint names (metres,\n# the arm's base frame). Regenerate with LFD_REGENERATE_DEMOS=1 cargo test -p lfd-tests inference.\n{header}\n",
        o.rate_hz
    );
    let n = (duration * o.rate_hz).floor() as usize;
    for k in 0..=n {
        let t = k as f64 / o.rate_hz;
        let b = blade_at(t);
        let tool_c = [
            b[0] - 0.5 * tool_len * d[0],
            b[1] - 0.5 * tool_len * d[1],
            b[2] - 0.5 * tool_len * d[2],
        ];
        let hand = [
            tool_c[0] - grip * d[0],
            tool_c[1] - grip * d[1],
            tool_c[2] - grip * d[2] + 0.02,
        ];
        let wrist = [
            hand[0] - 0.075 * d[0] + 0.01,
            hand[1] - 0.075 * d[1],
            hand[2] - 0.075 * d[2] + 0.01,
        ];
        let tip = [
            hand[0] + 0.085 * d[0],
            hand[1] + 0.085 * d[1],
            hand[2] + 0.085 * d[2] - 0.015,
        ];
        let in_stroke = t >= t_rest + t_app && t < t_rest + t_app + t_stroke;
        let push = if in_stroke { 0.002 } else { 0.0 };
        let sway = if o.second_hand {
            0.0015 * triangle(t, 2.0)
        } else {
            0.0
        };
        let cuc = [c[0] + push + sway, c[1] + sway * 0.5, c[2]];
        let mut fields: Vec<String> = vec![format!("{t:.5}")];
        let tip_lost = (2.55..2.65).contains(&t);
        for (j, p) in [wrist, hand, tip].iter().enumerate() {
            if j == 2 && tip_lost {
                fields.extend(["".to_string(), "".to_string(), "".to_string()]);
                continue;
            }
            for v in p {
                fields.push(format!("{:.5}", v + o.noise_m * gauss(&mut r)));
            }
        }
        if o.second_hand {
            let lh = [c[0] + 0.10 + sway, c[1] + 0.01, c[2] + 0.035];
            for v in lh {
                fields.push(format!("{:.5}", v + o.noise_m * gauss(&mut r)));
            }
        }
        for p in [[0.70, -0.40, -0.16], cuc, tool_c] {
            for v in p {
                fields.push(format!("{:.5}", v + o.noise_m * gauss(&mut r)));
            }
        }
        if o.states {
            let peeled = t >= t_rest + t_app + 0.9 * t_stroke;
            fields.push(if peeled {
                "peeled".into()
            } else {
                "unpeeled".into()
            });
        }
        text.push_str(&fields.join(","));
        text.push('\n');
    }
    // The truth, as the synthetic ground truth defines contact: the blade within 3 mm of the
    // cucumber's skin (its capsule at the recorded centre).
    let (half, radius) = (0.105 - 0.022, 0.022);
    let gap = |t: f64| {
        let b = blade_at(t);
        let x = (b[0] - c[0]).clamp(-half, half);
        let d = [b[0] - c[0] - x, b[1] - c[1], b[2] - c[2]];
        (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() - radius
    };
    let times: Vec<f64> = (0..=(duration * 1000.0) as usize)
        .map(|i| i as f64 * 1e-3)
        .collect();
    let touch = times
        .iter()
        .copied()
        .find(|t| gap(*t) <= 0.003)
        .unwrap_or(0.0);
    let lift = times
        .iter()
        .copied()
        .find(|t| *t > touch + 0.5 && gap(*t) > 0.003)
        .unwrap_or(duration);
    (text, touch, lift)
}

/// The cucumber scenario with a recorded demonstration of `csv` text.
fn recorded_model(csv_path: &str, csv: &str) -> Result<Model, String> {
    let mut src = sources("cucumber_recorded.toml");
    src.demo_csv = Some(SourceFile {
        path: csv_path.to_string(),
        text: csv.to_string(),
    });
    Model::compile(&src, None).map_err(|e| e.to_string())
}

fn infer_recorded(csv: &str) -> Result<Inference, String> {
    let m = recorded_model("demos/generated.csv", csv)?;
    let plan = DemoPlan::compile(&m).map_err(|e| e.to_string())?;
    let im = InferModel::compile(&m).map_err(|e| e.to_string())?;
    let demo = perceive(&plan, m.seed);
    infer(&m, &im, &demo).map_err(|e| e.to_string())
}

const MOCAP_FILE: &str = "demos/cucumber_mocap_60hz.csv";
const MOCAP_OPTIONS: Mocap = Mocap {
    rate_hz: 60.0,
    noise_m: 0.001,
    seed: 7,
    second_hand: false,
    states: false,
};

#[test]
fn recorded_demo_file_is_reproducible() {
    let (text, _, _) = mocap_csv(MOCAP_OPTIONS);
    let path = scenarios().join(MOCAP_FILE);
    if std::env::var_os("LFD_REGENERATE_DEMOS").is_some() {
        std::fs::write(&path, &text).unwrap();
    }
    assert_eq!(
        read(&path),
        text,
        "{} differs from its generator: LFD_REGENERATE_DEMOS=1 rewrites it",
        path.display()
    );
}

#[test]
fn recorded_scenario_infers_the_papers_policy_from_the_task_context() {
    let m = model("cucumber_recorded.toml");
    let plan = DemoPlan::compile(&m).unwrap();
    assert!(
        (plan.started().rate_hz - 60.0).abs() < 0.05,
        "time stamps are rounded to 10 µs"
    );
    let im = InferModel::compile(&m).unwrap();
    let inf = infer(&m, &im, &perceive(&plan, m.seed)).unwrap();
    let (_, touch, lift) = mocap_csv(MOCAP_OPTIONS);
    println!(
        "cucumber_recorded: PIKs at {:?} s (truth {touch:.2}, {lift:.2}); policy {:?}",
        inf.piks
            .iter()
            .map(|p| p.frame_time_ns as f64 * 1e-9)
            .collect::<Vec<_>>(),
        inf.policy
            .steps
            .iter()
            .map(|s| (s.skill.name(), s.goal_state.as_str()))
            .collect::<Vec<_>>()
    );
    assert_eq!(
        policy_skills(&inf),
        vec![
            (Skill::Approach, false),
            (Skill::MoveToContact, true),
            (Skill::MoveWithContact, false),
            (Skill::Retract, false)
        ]
    );
    assert!(inf.policy.goal_from_task_context);
    assert_eq!(inf.policy.steps[2].goal_state, "peeled");
    assert_eq!(inf.policy.steps[0].goal_state, "unpeeled");
    assert!(
        inf.segments.iter().all(|s| s.end_state.is_empty()),
        "no states in the recording"
    );
    let times: Vec<f64> = inf
        .piks
        .iter()
        .map(|p| p.frame_time_ns as f64 * 1e-9)
        .collect();
    assert!(
        (times[0] - touch).abs() <= 0.3 && (times[1] - lift).abs() <= 0.3,
        "{times:?} vs {touch}, {lift}"
    );
}

#[test]
fn recordings_at_10_30_60_hz_and_unlike_our_demonstrator() {
    let cases = [
        Mocap {
            rate_hz: 10.0,
            noise_m: 0.002,
            seed: 1,
            second_hand: false,
            states: false,
        },
        Mocap {
            rate_hz: 30.0,
            noise_m: 0.001,
            seed: 2,
            second_hand: false,
            states: true,
        },
        Mocap {
            rate_hz: 60.0,
            noise_m: 0.001,
            seed: 3,
            second_hand: true,
            states: false,
        },
        Mocap {
            rate_hz: 15.0,
            noise_m: 0.003,
            seed: 4,
            second_hand: true,
            states: true,
        },
        Mocap {
            rate_hz: 50.0,
            noise_m: 0.008,
            seed: 5,
            second_hand: true,
            states: false,
        },
        Mocap {
            rate_hz: 25.0,
            noise_m: 0.012,
            seed: 6,
            second_hand: false,
            states: false,
        },
    ];
    for o in cases {
        let (csv, touch, lift) = mocap_csv(o);
        let inf = infer_recorded(&csv).unwrap_or_else(|e| panic!("{o:?}: {e}"));
        let times: Vec<f64> = inf
            .piks
            .iter()
            .map(|p| p.frame_time_ns as f64 * 1e-9)
            .collect();
        println!(
            "recorded {o:?}: PIKs {times:?} {:?} (truth {touch:.2}, {lift:.2}); policy {:?}",
            inf.piks
                .iter()
                .map(|p| (p.feature, p.objects.clone(), p.new_value))
                .collect::<Vec<_>>(),
            inf.policy
                .steps
                .iter()
                .map(|s| (s.skill.name(), s.goal_state.as_str()))
                .collect::<Vec<_>>()
        );
        assert!((inf.details.rate_hz - o.rate_hz).abs() < 0.002 * o.rate_hz);
        assert_eq!(times.len(), 2, "{o:?}: touch and lift-off, got {times:?}");
        assert!(
            (times[0] - touch).abs() <= 0.3 && (times[1] - lift).abs() <= 0.3,
            "{o:?}: {times:?} vs {touch}, {lift}"
        );
        assert_eq!(
            policy_skills(&inf),
            vec![
                (Skill::Approach, false),
                (Skill::MoveToContact, true),
                (Skill::MoveWithContact, false),
                (Skill::Retract, false)
            ],
            "{o:?}"
        );
        assert_eq!(inf.policy.steps[2].goal_state, "peeled", "{o:?}");
        assert_eq!(inf.policy.goal_from_task_context, !o.states);
    }
}

/// The error of a recording, or a panic if it parses.
fn csv_error(csv: &str) -> String {
    match recorded_model("demos/bad.csv", csv) {
        Err(e) => panic!("the scenario itself failed: {e}"),
        Ok(m) => match DemoPlan::compile(&m) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("accepted a bad recording"),
        },
    }
}

#[test]
fn recorded_csv_errors_name_file_row_and_column() {
    let (good, _, _) = mocap_csv(Mocap {
        rate_hz: 30.0,
        noise_m: 0.0,
        seed: 1,
        second_hand: false,
        states: true,
    });
    let lines: Vec<&str> = good.lines().collect();
    let header_line = lines.iter().position(|l| l.starts_with("t_s")).unwrap() + 1;
    let with_line = |n: usize, f: &dyn Fn(&str) -> String| -> String {
        lines
            .iter()
            .enumerate()
            .map(|(i, l)| if i + 1 == n { f(l) } else { l.to_string() })
            .collect::<Vec<_>>()
            .join("\n")
            + "\n"
    };
    let set_field = |l: &str, col: usize, v: &str| -> String {
        let mut f: Vec<String> = l.split(',').map(str::to_string).collect();
        f[col] = v.to_string();
        f.join(",")
    };
    let header: Vec<&str> = lines[header_line - 1].split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();

    // A missing column.
    let e = csv_error(&with_line(header_line, &|l| {
        l.replace(",HandTipRight_z", ",HandTipRight_q")
    }));
    assert!(
        e.contains(&format!(
            "demos/bad.csv:{header_line}: column `HandTipRight_q`: unknown column"
        )),
        "{e}"
    );
    let no_tip: String = good
        .lines()
        .map(|l| {
            if l.starts_with('#') {
                return l.to_string();
            }
            let f: Vec<&str> = l.split(',').collect();
            f.iter()
                .enumerate()
                .filter(|(i, _)| !(7..10).contains(i))
                .map(|(_, v)| *v)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect::<Vec<_>>()
        .join("\n");
    let e = csv_error(&no_tip);
    assert!(
        e.contains(&format!(
            "demos/bad.csv:{header_line}: column `HandTipRight_x` is missing"
        )),
        "{e}"
    );
    let no_obj = with_line(header_line, &|l| l.replace("obj.peeler.z", "obj.peeler.w"));
    let e = csv_error(&no_obj);
    assert!(e.contains("column `obj.peeler.w`: unknown column"), "{e}");

    // A non-monotonic time (row 10 of the data goes back).
    let row = header_line + 10;
    let e = csv_error(&with_line(row, &|l| set_field(l, 0, "0.01")));
    assert!(
        e.contains(&format!(
            "demos/bad.csv:{row}: column `t_s`: time 0.01 s is not after"
        )),
        "{e}"
    );

    // A NaN.
    let row = header_line + 20;
    let e = csv_error(&with_line(row, &|l| {
        set_field(l, col("HandRight_y"), "NaN")
    }));
    assert!(
        e.contains(&format!(
            "demos/bad.csv:{row}: column `HandRight_y`: `NaN` is not a finite number"
        )),
        "{e}"
    );

    // A rate outside 10–60 Hz, both ways.
    for (rate, shown) in [(5.0, "5.00 Hz"), (100.0, "100.00 Hz")] {
        let (csv, _, _) = mocap_csv(Mocap {
            rate_hz: rate,
            noise_m: 0.0,
            seed: 1,
            second_hand: false,
            states: false,
        });
        let e = csv_error(&csv);
        assert!(
            e.contains(&format!(
                "demos/bad.csv:{}: column `t_s`: frame rate {shown}",
                header_line + 2
            )),
            "{e}"
        );
    }

    // An unknown object id.
    let e = csv_error(&with_line(header_line, &|l| {
        l.replace("obj.cucumber.x", "obj.zucchini.x")
    }));
    assert!(e.contains(&format!("demos/bad.csv:{header_line}: column `obj.zucchini.x`: no object `zucchini` in the scenario")), "{e}");
    let e = csv_error(&with_line(header_line, &|l| {
        l.replace("state.cucumber", "state.carrot")
    }));
    assert!(
        e.contains("column `state.carrot`: no object `carrot`"),
        "{e}"
    );

    // Other malformed rows.
    let row = header_line + 5;
    let e = csv_error(&with_line(row, &|l| {
        set_field(l, col("obj.cucumber.y"), "")
    }));
    assert!(
        e.contains(&format!(
            "demos/bad.csv:{row}: column `obj.cucumber.y`: empty while the other coordinates"
        )),
        "{e}"
    );
    let e = csv_error(&with_line(row, &|l| {
        set_field(l, col("state.cucumber"), "sliced")
    }));
    assert!(
        e.contains(&format!(
            "demos/bad.csv:{row}: column `state.cucumber`: `sliced` is not a state"
        )),
        "{e}"
    );
    let e = csv_error(&with_line(row, &|l| {
        set_field(l, col("HandRight_x"), "700.0")
    }));
    assert!(e.contains("millimetres"), "{e}");
    let e = csv_error(&with_line(row, &|l| format!("{l},1")));
    assert!(
        e.contains(&format!("demos/bad.csv:{row}: the row has")),
        "{e}"
    );
    let e = csv_error(&with_line(row, &|l| set_field(l, 0, "")));
    assert!(
        e.contains(&format!("demos/bad.csv:{row}: column `t_s`: empty")),
        "{e}"
    );

    // An untracked joint (empty fields) is not an error.
    infer_recorded(&with_line(row, &|l| {
        let mut f: Vec<String> = l.split(',').map(str::to_string).collect();
        for v in &mut f[4..7] {
            v.clear();
        }
        f.join(",")
    }))
    .unwrap();
}

#[test]
fn the_skill_classifier_is_learned_from_the_demonstrations_segments() {
    let m = model("cucumber.toml");
    let im = InferModel::compile(&m).unwrap();
    // Learned, not a rule table: the examples are labelled segments of demonstrations, the
    // tree is bounded and fits most of them (labels of real takes conflict at times).
    assert!(im.examples.len() >= 100);
    assert!(im.examples.iter().all(|e| !e.demo.is_empty()));
    assert!(im.tree.depth() <= lfd_sim::infer::tree::MAX_DEPTH);
    let fit = im
        .examples
        .iter()
        .filter(|e| im.tree.predict(&e.x) == e.skill)
        .count();
    assert!(
        fit * 10 >= im.examples.len() * 9,
        "{fit}/{}",
        im.examples.len()
    );
    println!(
        "skill classifier: {} labelled segments, {} nodes, depth {}, fits {fit}\n{}",
        im.examples.len(),
        im.tree.nodes.len(),
        im.tree.depth(),
        im.tree.render(&im.vocab)
    );
}
