//! Golden regression: for every scenario, the reduced state at every marker (each PIK, each
//! segment, the policy, each attempt's end, the end) and a digest of the log's events, as one
//! insta snapshot per scenario in `golden/`; and the committed golden logs of `golden/logs/`,
//! one per schema version, which this build must replay (its own version) or reject with a
//! message naming the version (any other). A change here is a behaviour change: re-bless with
//! `cargo insta review` (or `INSTA_UPDATE=always`) and say why in the commit (golden/README.md).
//!
//! The states are reached the way a user reaches them, through the log: the run is recorded
//! into MCAP bytes and each marker is replayed with `replay_until` from its nearest snapshot.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use lfd_core::event::{AttemptEvaluated, Event};
use lfd_core::{Marker, Model, State, SCHEMA_VERSION};
use lfd_log::reader::LogReader;
use lfd_log::{fold_all, replay_until, verify_snapshots};
use sha2::{Digest, Sha256};

/// Every scenario file of `scenarios/` (and its subfolders) has a golden snapshot here: adding
/// a scenario without one fails [`every_scenario_has_a_golden_test`].
const SCENARIOS: &[&str] = &[
    "cucumber.toml",
    "cucumber_recorded.toml",
    "paper_one_stroke.toml",
    "pick_place.toml",
    "scoop.toml",
    "servo.toml",
    "vegetables.toml",
];

fn hex(bytes: &[u8]) -> String {
    bytes.iter().fold(String::new(), |mut s, b| {
        let _ = write!(s, "{b:02x}");
        s
    })
}

fn bits(x: f64) -> String {
    format!("{:016x}", x.to_bits())
}

fn bits_list(xs: &[f64]) -> String {
    xs.iter().map(|&x| bits(x)).collect::<Vec<_>>().join(" ")
}

/// A scenario file is a TOML with a demonstration (the database beside them is not).
fn scenario_files(dir: &Path, prefix: &str, out: &mut Vec<String>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        if p.is_dir() {
            scenario_files(&p, &format!("{prefix}{name}/"), out);
        } else if name.ends_with(".toml") {
            let text = std::fs::read_to_string(&p).unwrap();
            if text.lines().any(|l| l.trim() == "[demo]") {
                out.push(format!("{prefix}{name}"));
            }
        }
    }
}

#[test]
fn every_scenario_has_a_golden_test() {
    let mut found = Vec::new();
    scenario_files(&crate_root().join("scenarios"), "", &mut found);
    let mut known: Vec<String> = SCENARIOS.iter().map(|s| s.to_string()).collect();
    known.extend(failure_scenarios());
    known.sort();
    found.sort();
    assert_eq!(
        found, known,
        "every scenario in scenarios/ needs a golden snapshot: add it to golden.rs"
    );
}

fn crate_root() -> PathBuf {
    lfd_tests::repo_root()
}

/// Scenarios under `scenarios/failures/` (each built to produce one failure reason) are
/// golden-tested by [`golden_failure_scenarios`].
fn failure_scenarios() -> Vec<String> {
    let dir = crate_root().join("scenarios/failures");
    let mut out = Vec::new();
    if dir.is_dir() {
        scenario_files(&dir, "failures/", &mut out);
    }
    out
}

/// The readable state at one marker.
fn describe(model: &Model, label: &str, s: &State, out: &mut String) {
    let bytes = s.to_bytes();
    let _ = writeln!(
        out,
        "## {label}: seq {:?}, t {} ns, phase {:?}",
        s.last_seq, s.sim_time_ns, s.phase
    );
    let _ = writeln!(
        out,
        "state: {} bytes, sha256 {}",
        bytes.len(),
        hex(&Sha256::digest(&bytes))
    );
    let _ = writeln!(
        out,
        "rng words: demo {} sensor {} explore {}",
        s.rng.demo, s.rng.sensor, s.rng.explore
    );
    describe_inference(model, s, out);
    for a in &s.coach.advice {
        let _ = writeln!(
            out,
            "coach: attempt {} ({}): {}",
            a.attempt,
            a.source.describe(),
            a.advice.describe()
        );
    }
    let r = &s.robot;
    let _ = writeln!(
        out,
        "robot: ticks {}, in_contact {}, blade_engaged {}, grasped {:?}, normal_force_n {}",
        r.ticks,
        r.in_contact,
        r.blade_engaged,
        r.grasped,
        bits(r.normal_force_n)
    );
    let _ = writeln!(out, "  q bits: {}", bits_list(&r.q));
    let _ = writeln!(out, "  qd bits: {}", bits_list(&r.qd));
    for (id, o) in s.objects.iter().enumerate() {
        let _ = write!(
            out,
            "object {id} {} ({}): present {}, in_hand {}, seen {:?} peeled {}",
            model.object(id as u16).name,
            o.class,
            o.present,
            o.attached_to_hand,
            o.seen_state,
            bits(o.seen_peeled_fraction)
        );
        if o.contents.is_some() || o.seen_fill_m3.is_some() || o.demo_fill_m3.is_some() {
            let _ = write!(
                out,
                ", holds {} m3 {} spilled {} seen fill {} demo {} -> {}",
                o.contents.as_ref().map_or("-", |k| k.material.as_str()),
                o.contents
                    .as_ref()
                    .map_or("-".to_string(), |k| bits(k.volume_m3)),
                bits(o.spilled_m3),
                o.seen_fill_m3.map_or("-".to_string(), bits),
                o.demo_fill_start_m3.map_or("-".to_string(), bits),
                o.demo_fill_m3.map_or("-".to_string(), bits),
            );
        }
        if let Some(i) = &o.individual {
            let _ = write!(
                out,
                ", cells peeled {} damaged {}, engage/release/damage N {} {} {}",
                i.peeled_cells,
                i.damaged_cells,
                bits(i.engage_force_n),
                bits(i.release_force_n),
                bits(i.damage_force_n)
            );
        }
        out.push('\n');
    }
    let e = &s.exec;
    let _ = writeln!(
        out,
        "exec: attempts {}, skills {}, vegetable {}, succeeded {}, camera frames {}",
        e.attempts_started, e.skills_started, e.slot, e.vegetables_succeeded, e.camera_frames
    );
    describe_learner(s, out);
    if let Some(f) = &s.finished {
        let _ = writeln!(out, "finished: {f:?}");
    }
}

fn describe_inference(model: &Model, s: &State, out: &mut String) {
    let inf = &s.inference;
    let _ = writeln!(out, "demo frames: {}", s.demo.frames.len());
    for p in &inf.piks {
        let _ = writeln!(
            out,
            "PIK {}: frame {} {:?} objects {:?} -> {}",
            p.index, p.frame, p.feature, p.objects, p.new_value
        );
    }
    for g in &inf.segments {
        let _ = writeln!(
            out,
            "segment {}: frames {}..={} object {:?} -> {:?}",
            g.index, g.frame_start, g.frame_end, g.object, g.skill
        );
    }
    if let Some(p) = &inf.policy {
        let steps: Vec<String> = p
            .steps
            .iter()
            .map(|st| {
                let obj = st.object.map(|o| model.object(o).name.clone());
                format!(
                    "{:?}({}) -> {}{}",
                    st.skill,
                    obj.unwrap_or_default(),
                    st.goal_state,
                    if st.transition { " [inserted]" } else { "" }
                )
            })
            .collect();
        let _ = writeln!(out, "policy: {}", steps.join(", "));
    }
}

fn describe_attempt(a: &AttemptEvaluated) -> String {
    format!(
        "attempt {}: vegetable {} (#{}), cluster {}, action {} at {} N, goal {} (true {}), reason {:?}, reward {}",
        a.attempt,
        a.vegetable,
        a.slot,
        a.cluster,
        a.action,
        a.target_force_n,
        a.goal_reached,
        a.goal_reached_true,
        a.reason.map(|r| r.name()),
        a.reward
    )
}

fn describe_learner(s: &State, out: &mut String) {
    let l = &s.learner;
    if let Some(c) = &l.clusters {
        let _ = writeln!(out, "clusters: {:?}", c.centroids_log10_pa);
    }
    for (k, t) in l.tables.iter().enumerate() {
        let forces: Vec<String> = t
            .actions
            .iter()
            .map(|a| format!("{}: {} N", a.action, a.target_force_n))
            .collect();
        let _ = writeln!(out, "table {k}: actions [{}]", forces.join(", "));
        for (si, row) in t.q.iter().enumerate() {
            let _ = writeln!(out, "  Q[s{si}] bits: {}", bits_list(row));
        }
    }
    let _ = writeln!(
        out,
        "q updates: {}, attempts evaluated: {}",
        l.q_updates,
        l.attempts.len()
    );
    // Only the newest: the earlier ones are in the earlier markers' states.
    if let Some(a) = l.attempts.last() {
        let _ = writeln!(out, "  last {}", describe_attempt(a));
    }
}

/// Records `scenario` (a path under `scenarios/`), replays each marker from the log and
/// returns the golden text.
fn golden_text(scenario: &str) -> String {
    golden_text_coached(scenario, None)
}

/// [`golden_text`] of a run coached by the script `coach` (a file of `scenarios/coach/`).
fn golden_text_coached(scenario: &str, coach: Option<&str>) -> String {
    // Loaded by an absolute path: the digest and the log name the sources relative to the
    // scenario (`Sources::named`), so where the repository is checked out does not matter.
    let sources = lfd_tests::sources(scenario);
    let model = Model::compile(&sources, None).unwrap_or_else(|e| panic!("{scenario}: {e}"));
    let sim = lfd_sim::Sim::compile(model).unwrap_or_else(|e| panic!("{scenario}: {e}"));
    let mut script = coach.map(|c| {
        let path = lfd_tests::repo_root().join("scenarios/coach").join(c);
        let spec = lfd_tools::coach::CoachSpec::Script(path);
        lfd_tools::coach::build(&spec, &sim).unwrap_or_else(|e| panic!("{c}: {e:#}"))
    });
    let coaching = match script.as_mut() {
        Some(b) => lfd_tools::run::Coaching {
            coach: Some(&mut *b.coach),
            meta: b.meta.clone(),
        },
        None => lfd_tools::run::Coaching::default(),
    };
    let (bytes, live_end) =
        lfd_tools::run::simulate_to_bytes_coached(&sim, scenario, coaching).unwrap();
    let reader = LogReader::from_bytes_named(scenario, bytes).unwrap();
    let model = &sim.model;
    let mut out = String::new();
    let _ = writeln!(out, "# {scenario}, seed {}", model.seed);
    let mut digest = Sha256::new();
    let mut policy_seq = None;
    let mut events = 0u64;
    for env in reader.events_from(0).unwrap() {
        let env = env.unwrap();
        digest.update(lfd_core::codec::encode(&env));
        events += 1;
        if matches!(env.event, Event::PolicyInferred(_)) {
            policy_seq = Some(env.seq);
        }
    }
    let _ = writeln!(
        out,
        "events: {events}, sha256 of their bincode {}",
        hex(&digest.finalize())
    );
    let mut markers: Vec<(String, Marker)> = reader
        .toc()
        .markers
        .iter()
        .filter(|m| !matches!(m.marker, Marker::Skill(_)))
        .map(|m| (marker_label(m.marker), m.marker))
        .collect();
    if let Some(seq) = policy_seq {
        markers.push(("policy".into(), Marker::Seq(seq)));
    }
    markers.sort_by_key(|(_, m)| reader_seq(&reader, *m, policy_seq));
    markers.push(("end".into(), Marker::End));
    for (label, m) in markers {
        let r = replay_until(&reader, model, m).unwrap_or_else(|e| panic!("{scenario}: {e}"));
        describe(model, &label, &r.state, &mut out);
    }
    let end = replay_until(&reader, model, Marker::End).unwrap().state;
    assert_eq!(
        end.to_bytes(),
        live_end.to_bytes(),
        "{scenario}: replayed end != live end"
    );
    out
}

fn marker_label(m: Marker) -> String {
    match m {
        Marker::Pik(n) => format!("PIK {n}"),
        Marker::Segment(n) => format!("segment {n}"),
        Marker::Attempt(n) => format!("attempt {n}"),
        other => format!("{other:?}"),
    }
}

fn reader_seq(reader: &LogReader, m: Marker, policy_seq: Option<u64>) -> u64 {
    match m {
        Marker::Seq(s) => s,
        _ => reader
            .toc()
            .find(m)
            .map(|t| t.seq)
            .or(policy_seq)
            .unwrap_or(u64::MAX),
    }
}

fn assert_golden(scenario: &str) {
    let name = scenario.trim_end_matches(".toml").replace('/', "__");
    assert_golden_named(scenario, &name);
}

fn assert_golden_named(scenario: &str, name: &str) {
    let text = golden_text(scenario);
    insta::with_settings!({
        snapshot_path => "../../golden/snapshots",
        prepend_module_to_snapshot => false,
        omit_expression => true,
    }, {
        insta::assert_snapshot!(name, text);
    });
}

#[test]
fn golden_cucumber() {
    assert_golden("cucumber.toml");
}

#[test]
fn golden_cucumber_recorded() {
    assert_golden("cucumber_recorded.toml");
}

/// The paper's own protocol (§IV): the peeler in the hand from the start, one stroke.
#[test]
fn golden_paper_one_stroke() {
    assert_golden("paper_one_stroke.toml");
}

/// The paper's protocol coached by a script (issue 28): `too_light a_lot` on attempt 1 makes
/// attempt 2 press 1.1 N instead of 0.8 N; the advice is in the State at every later marker.
#[test]
fn golden_paper_one_stroke_coached() {
    let text = golden_text_coached("paper_one_stroke.toml", Some("too_light.toml"));
    insta::with_settings!({
        snapshot_path => "../../golden/snapshots",
        prepend_module_to_snapshot => false,
        omit_expression => true,
    }, {
        insta::assert_snapshot!("paper_one_stroke__coached_too_light", text);
    });
}

#[test]
fn golden_pick_place() {
    assert_golden("pick_place.toml");
}

#[test]
fn golden_scoop() {
    assert_golden("scoop.toml");
}

#[test]
fn golden_servo() {
    assert_golden("servo.toml");
}

#[test]
fn golden_vegetables() {
    assert_golden("vegetables.toml");
}

#[test]
fn golden_failure_scenarios() {
    for s in failure_scenarios() {
        assert_golden(&s);
    }
}

/// `golden/logs/v<N>-<name>.mcap`: the committed log of schema version N.
fn golden_logs() -> Vec<(u32, PathBuf)> {
    let dir = crate_root().join("golden/logs");
    let mut out: Vec<(u32, PathBuf)> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            let v = name
                .strip_prefix('v')
                .and_then(|r| r.split('-').next())
                .and_then(|n| n.parse().ok())
                .unwrap_or_else(|| panic!("{name}: golden logs are named v<N>-<name>.mcap"));
            (v, p)
        })
        .collect();
    out.sort();
    out
}

#[test]
fn a_golden_log_exists_for_this_schema_version() {
    assert!(
        golden_logs().iter().any(|(v, _)| *v == SCHEMA_VERSION),
        "no golden/logs/v{SCHEMA_VERSION}-*.mcap: commit one (golden/README.md)"
    );
}

#[test]
fn golden_logs_replay_or_name_their_version() {
    for (v, path) in golden_logs() {
        let opened = LogReader::open(&path);
        if lfd_core::event::READABLE_SCHEMA_VERSIONS.contains(&v) {
            let reader = opened.unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            reader.check_integrity().unwrap();
            assert!(
                reader.truncated().is_none(),
                "{}: truncated",
                path.display()
            );
            let model = Model::compile(&reader.sources(), Some(reader.run_meta().seed))
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            let checked = verify_snapshots(&reader, &model).unwrap();
            assert!(checked > 0, "{}: no snapshot checked", path.display());
            let end = fold_all(&reader, &model, |_, _| {}).unwrap();
            assert_eq!(Some(end.last_seq.unwrap() + 1), Some(reader.toc().events));
        } else {
            let err = match opened {
                Ok(_) => panic!(
                    "{}: a v{v} log opened under v{SCHEMA_VERSION}",
                    path.display()
                ),
                Err(e) => e.to_string(),
            };
            assert!(
                err.contains(&format!("version {v}")) && err.contains(&SCHEMA_VERSION.to_string()),
                "{}: the error must name both versions: {err}",
                path.display()
            );
        }
    }
}

/// One golden per real KIT take of `tests/data/kit/` (the recorded take, its inference; the
/// world cannot execute these tasks, so each scenario stops after the inference and says why).
#[test]
fn golden_kit_takes() {
    let dir = crate_root().join("tests/data/kit");
    let mut takes: Vec<String> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    takes.sort();
    assert!(takes.len() >= 6, "the six KIT dev takes: {takes:?}");
    for t in takes {
        let name = format!("kit__{}", t.trim_end_matches(".toml"));
        assert_golden_named(&format!("../tests/data/kit/{t}"), &name);
    }
}
