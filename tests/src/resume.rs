//! Resume at the library level (no child process): a log cut at chunk boundaries and inside
//! chunks, continued by `lfd_tools::run::resume_file` from its own sources and seed, ends in
//! the bytes of the uninterrupted run; every kind of continuation point is exercised (seq 0,
//! an `AttemptStarted` snapshot's own State, the batch of a per-second snapshot); a complete
//! log is left untouched; a log cut before its sources, a closed log whose run did not
//! finish, another engine's model, and a tampered event after the snapshot are refused with
//! the log unchanged and no temporary file left.

use std::path::{Path, PathBuf};

use lfd_core::{reduce, Event, Model, Proposed, State};
use lfd_log::resume::{inspect, Inspection, ResumeError, Start, TEMP_SUFFIX};
use lfd_log::{LogReader, Recorder, RunMeta};
use lfd_sim::Sim;
use lfd_tools::run::{resume_file, simulate_to_bytes, Halt, ResumeOutcome};

/// The paper's one-stroke scenario (30 s of sim time: the demonstration, the inference and two
/// learning attempts, so its log has an attempt snapshot after each of them; the default run's
/// whole demonstration succeeds in one attempt).
fn default_sim() -> Sim {
    lfd_tests::sim("paper_one_stroke.toml", 1)
}

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("lfd-resume-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir().join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn temp_of(p: &Path) -> PathBuf {
    let mut n = p.file_name().unwrap().to_os_string();
    n.push(TEMP_SUFFIX);
    p.with_file_name(n)
}

/// Resumes the log `bytes[..cut]` and returns how it started; the result must equal `full`.
fn resume_cut(full: &[u8], cut: usize, tag: &str) -> Start {
    let path = write(&format!("cut-{tag}-{cut}.mcap"), &full[..cut]);
    let start = match inspect(&path).unwrap_or_else(|e| panic!("cut at {cut}: {e}")) {
        Inspection::Truncated(plan) => plan.start(),
        Inspection::Complete { .. } => panic!("cut at {cut} of {}: complete?", full.len()),
    };
    match resume_file(&path, None, None, |_, _| Halt::No) {
        Ok(ResumeOutcome::Resumed { resumed, .. }) => assert_eq!(resumed.start, start),
        Ok(other) => panic!("cut at {cut}: {other:?}"),
        Err(e) => panic!("cut at {cut} ({start}): {e:#}"),
    }
    let got = std::fs::read(&path).unwrap();
    assert!(
        got == full,
        "cut at {cut} ({start}): the resumed log differs from the uninterrupted run's ({} vs {} bytes{})",
        got.len(),
        full.len(),
        match (LogReader::from_bytes(got.clone()), LogReader::from_bytes(full.to_vec())) {
            (Ok(a), Ok(b)) => format!(
                "; {}",
                lfd_tools::run::first_divergence(&a, &b).unwrap_or_else(|e| e.to_string())
            ),
            _ => String::new(),
        }
    );
    assert!(!temp_of(&path).exists(), "the temporary file is left");
    std::fs::remove_file(&path).unwrap();
    start
}

/// splitmix64: the test's own seeded offsets (no engine randomness involved).
fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[test]
fn resumed_logs_equal_the_uninterrupted_run_from_every_kind_of_start() {
    let sim = default_sim();
    let (full, _) = simulate_to_bytes(&sim, "default.mcap").expect("run");
    let reader = LogReader::from_bytes(full.clone()).unwrap();
    let chunks = reader.chunks();
    assert!(chunks.len() > 10, "{} chunks", chunks.len());
    let first_chunk = chunks[0].offset as usize;

    // Classify every chunk-boundary cut by its continuation point (cheap: no simulation).
    let mut by_kind: [Vec<usize>; 3] = Default::default();
    for c in &chunks[..chunks.len() - 1] {
        let cut = (c.offset + c.length) as usize;
        let path = write("classify.mcap", &full[..cut]);
        let Inspection::Truncated(plan) = inspect(&path).unwrap() else {
            panic!("cut at {cut}: complete?");
        };
        let k = match plan.start() {
            Start::Initial => 0,
            Start::Snapshot { .. } => 1,
            Start::BeforeSnapshot { .. } => 2,
        };
        by_kind[k].push(cut);
    }
    let n = |k: usize| by_kind[k].len();
    assert!(
        n(0) >= 1 && n(1) >= 2 && n(2) >= 10,
        "continuation points at chunk ends: {} initial, {} attempt snapshots, {} per-second",
        n(0),
        n(1),
        n(2)
    );

    // Seq 0: only the header and sources; then the first chunk without a snapshot.
    let mut cuts = vec![first_chunk, first_chunk + 17, by_kind[0][0]];
    // An attempt snapshot (the first and the last), per-second snapshots early and late.
    cuts.extend([
        by_kind[1][0],
        by_kind[1][0] + 100,
        *by_kind[1].last().unwrap(),
    ]);
    cuts.extend([by_kind[2][0], by_kind[2][by_kind[2].len() / 2]]);
    // Seeded cuts inside chunks, anywhere past the first one.
    let mut rng = 0x5eed_0007_u64;
    for _ in 0..3 {
        let span = full.len() - first_chunk - 1;
        cuts.push(first_chunk + 1 + (splitmix(&mut rng) % span as u64) as usize);
    }
    let mut seen = [0u32; 3];
    for (i, cut) in cuts.into_iter().enumerate() {
        match resume_cut(&full, cut, &format!("k{i}")) {
            Start::Initial => seen[0] += 1,
            Start::Snapshot { .. } => seen[1] += 1,
            Start::BeforeSnapshot { .. } => seen[2] += 1,
        }
    }
    assert!(seen.iter().all(|&k| k >= 2), "starts exercised: {seen:?}");
}

#[test]
fn a_complete_log_is_left_untouched_and_a_cut_head_is_refused() {
    let sim = default_sim();
    let (full, _) = simulate_to_bytes(&sim, "default.mcap").expect("run");
    let path = write("complete.mcap", &full);
    let before = std::fs::metadata(&path).unwrap().modified().unwrap();
    match resume_file(&path, None, None, |_, _| Halt::No).unwrap() {
        ResumeOutcome::Complete {
            events,
            moved_from: None,
        } => {
            assert_eq!(
                events,
                LogReader::from_bytes(full.clone()).unwrap().toc().events
            )
        }
        other => panic!("{other:?}"),
    }
    assert!(std::fs::read(&path).unwrap() == full);
    assert_eq!(
        std::fs::metadata(&path).unwrap().modified().unwrap(),
        before
    );

    // A `simulate -o` killed after its log was complete but before the rename: the resume of
    // the output moves the complete partial log into place.
    let out = write("renamed.mcap", b"the previous log");
    let partial = lfd_tools::run::partial_of(&out);
    std::fs::write(&partial, &full).unwrap();
    match resume_file(&out, None, None, |_, _| Halt::No).unwrap() {
        ResumeOutcome::Complete {
            moved_from: Some(from),
            ..
        } => assert_eq!(from, partial),
        other => panic!("{other:?}"),
    }
    assert!(std::fs::read(&out).unwrap() == full);
    assert!(!partial.exists());

    // Cut inside the header, `lfd.run` or an attachment: nothing to resume from.
    let first_chunk = LogReader::from_bytes(full.clone()).unwrap().chunks()[0].offset as usize;
    for cut in [0, 5, 8, 40, first_chunk / 2, first_chunk - 1] {
        let p = write("head.mcap", &full[..cut]);
        let e = resume_file(&p, None, None, |_, _| Halt::No).expect_err("a cut head");
        let s = format!("{e:#}");
        assert!(
            s.contains("nothing to resume") || s.contains("MCAP"),
            "cut at {cut}: {s}"
        );
        assert_eq!(
            std::fs::read(&p).unwrap(),
            &full[..cut],
            "cut at {cut}: changed"
        );
        assert!(!temp_of(&p).exists());
    }
}

#[test]
fn a_closed_unfinished_log_and_another_model_are_refused() {
    let sim = default_sim();
    let (full, _) = simulate_to_bytes(&sim, "default.mcap").expect("run");
    // A run that failed: its recorder is dropped without finish, and the MCAP writer's Drop
    // still writes a summary.
    let path = dir().join("failed.mcap");
    {
        let meta = RunMeta::of_model(&sim.model);
        let mut rec = Recorder::create(&path, &sim.model.sources, &meta).unwrap();
        let reader = LogReader::from_bytes(full.clone()).unwrap();
        rec.rewrite_from(&reader, &sim.model, Some(499)).unwrap();
    }
    let before = std::fs::read(&path).unwrap();
    match inspect(&path) {
        Err(ResumeError::ClosedUnfinished { last_seq: 499, .. }) => {}
        other => panic!("{other:?}"),
    }
    assert_eq!(std::fs::read(&path).unwrap(), before);

    // Another seed's model does not write this log's run.
    let cut = write("other.mcap", &full[..full.len() / 2]);
    let Inspection::Truncated(plan) = inspect(&cut).unwrap() else {
        panic!("complete?");
    };
    let other = Model::compile(plan.sources(), Some(2)).unwrap();
    match plan.begin(&other) {
        Err(ResumeError::RunMismatch { log, this, .. }) => {
            assert!(
                log.contains("seed 1") && this.contains("seed 2"),
                "{log} / {this}"
            )
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(std::fs::read(&cut).unwrap(), &full[..full.len() / 2]);
    assert!(!temp_of(&cut).exists());
}

#[test]
fn a_tampered_event_after_the_snapshot_is_found_and_the_log_kept() {
    let sim = default_sim();
    let (events, _) = lfd_tests::run_events(&sim);
    // Rewrite the run with one wrench sample changed by one ulp, 40 events after a
    // per-second snapshot deep into the learning phase, and cut the log in that chunk.
    let meta = RunMeta::of_model(&sim.model);
    let mut rec = Recorder::in_memory("t.mcap", &sim.model.sources, &meta).unwrap();
    let mut state = State::initial(&sim.model);
    let mut snapshot_seqs = Vec::new();
    for env in &events {
        reduce(&sim.model, &mut state, env).unwrap();
        if rec.record(env, &state).unwrap().snapshot {
            snapshot_seqs.push(env.seq);
        }
    }
    let target_snapshot = snapshot_seqs[snapshot_seqs.len() * 2 / 3];
    let victim = (target_snapshot + 40..)
        .find(|&s| matches!(events[s as usize].event, Event::WrenchSampled(_)))
        .unwrap();
    let mut tampered = events.clone();
    if let Event::WrenchSampled(w) = &mut tampered[victim as usize].event {
        w.torque_nm[0] = f64::from_bits(w.torque_nm[0].to_bits() ^ 1);
    }
    let mut rec = Recorder::in_memory("t.mcap", &sim.model.sources, &meta).unwrap();
    let mut state = State::initial(&sim.model);
    for env in &tampered {
        reduce(&sim.model, &mut state, env).unwrap();
        rec.record(env, &state).unwrap();
    }
    let bytes = rec.finish().unwrap().into_inner();
    // The first chunk end past the victim: the log then holds the victim, and its last
    // snapshot is still the target (the next one is a second of sim time later).
    let t_victim = tampered[victim as usize].sim_time_ns;
    let cut = LogReader::from_bytes(bytes.clone())
        .unwrap()
        .chunks()
        .into_iter()
        .filter(|c| c.end_time_ns >= t_victim)
        .map(|c| (c.offset + c.length) as usize)
        .find(|&cut| {
            LogReader::from_bytes(bytes[..cut].to_vec())
                .ok()
                .and_then(|r| r.truncated().map(|t| t.last_seq))
                .is_some_and(|last| last >= victim)
        })
        .expect("a cut past the victim");
    let cut_reader = LogReader::from_bytes(bytes[..cut].to_vec()).unwrap();
    assert_eq!(
        cut_reader.snapshots().last().map(|s| s.after_seq),
        Some(target_snapshot)
    );
    let path = write("tampered.mcap", &bytes[..cut]);
    match resume_file(&path, None, None, |_, _| Halt::No) {
        Err(e) => {
            let s = format!("{e:#}");
            assert!(
                s.contains(&format!("diverged from the killed run at seq {victim}")),
                "{s}"
            );
        }
        Ok(o) => panic!("the tampered event was not found: {o:?}"),
    }
    assert_eq!(
        std::fs::read(&path).unwrap(),
        &bytes[..cut],
        "the log changed"
    );
    assert!(!temp_of(&path).exists(), "the temporary file is left");
}

#[test]
fn batches_keep_the_rules_resuming_relies_on() {
    let sim = default_sim();
    let mut state = State::initial(&sim.model);
    // Every batch of a whole run passes (run checks each); a mixed-time batch and an
    // AttemptStarted before the end of its batch do not.
    let (mut first, mut attempt): (Option<Event>, Option<Event>) = (None, None);
    lfd_sim::run::<std::convert::Infallible, _>(&sim, &mut state, |env, _| {
        if env.seq == 0 {
            first = Some(env.event.clone());
        }
        if matches!(env.event, Event::AttemptStarted(_)) && attempt.is_none() {
            attempt = Some(env.event.clone());
        }
        Ok(())
    })
    .expect("run");
    let (first, attempt) = (first.expect("seq 0"), attempt.expect("an attempt"));
    let p = |t: u64, event: Event| Proposed {
        sim_time_ns: t,
        event,
    };
    use lfd_sim::pipeline::check_batch;
    assert!(check_batch(&[p(5, attempt.clone())]).is_ok());
    assert!(check_batch(&[p(5, first.clone()), p(5, attempt.clone())]).is_ok());
    let e = check_batch(&[p(5, first), p(6, attempt.clone())]).unwrap_err();
    assert!(e.contains("at 6 ns"), "{e}");
    let e = check_batch(&[p(5, attempt.clone()), p(5, attempt)]).unwrap_err();
    assert!(e.contains("not its last"), "{e}");
}
