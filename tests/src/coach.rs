//! Coaching (issue 28) end to end at the library level: a scripted coach's advice changes the
//! next attempt's force; a coached log folds, verifies (re-simulated from its own advice, no
//! coach asked) and resumes from a cut to the uninterrupted bytes; a re-simulation that would
//! need advice the log lacks is refused; the reducer refuses advice out of place; a partial
//! demonstration replaces the stroke's trajectory; the simulated coach is truthful at error 0
//! and never at error 1.

use lfd_core::event::ActionChoice;
use lfd_core::event::{Advice, AdviceGiven, CoachSource, CoachVerdict, Strength};
use lfd_core::state::State;
use lfd_core::{Envelope, Event};
use lfd_log::LogReader;
use lfd_sim::coach::{Coach, Logged, Simulated};
use lfd_sim::Sim;
use lfd_tools::coach::script::Script;
use lfd_tools::run::{simulate_to_bytes_coached, Coaching};

/// The paper's protocol: attempt 1 at 0.5 N peels nothing, the paper rule's attempt 2 at 0.8 N.
fn sim() -> Sim {
    lfd_tests::sim("paper_one_stroke.toml", 1)
}

fn script(name: &str, sim: &Sim) -> (Script, std::collections::BTreeMap<String, String>) {
    let path = lfd_tests::repo_root().join("scenarios/coach").join(name);
    Script::load(&path, sim).unwrap_or_else(|e| panic!("{name}: {e:#}"))
}

/// Every event of a run of `sim` with `coach`, and its final State.
fn run_with(sim: &Sim, coach: Option<&mut dyn Coach>) -> (Vec<Envelope>, State) {
    let mut state = State::initial(&sim.model);
    let mut events = Vec::new();
    lfd_sim::run_coached::<std::convert::Infallible, _>(sim, &mut state, coach, |env, _| {
        events.push(env.clone());
        Ok(())
    })
    .unwrap();
    (events, state)
}

fn started(events: &[Envelope]) -> Vec<(f64, ActionChoice)> {
    events
        .iter()
        .filter_map(|e| match &e.event {
            Event::AttemptStarted(a) => Some((a.target_force_n, a.choice)),
            _ => None,
        })
        .collect()
}

#[test]
fn a_scripted_too_light_a_lot_doubles_the_next_step() {
    let sim = sim();
    let (plain, _) = run_with(&sim, None);
    let (mut coach, _) = script("too_light.toml", &sim);
    let (coached, state) = run_with(&sim, Some(&mut coach));
    let (p, c) = (started(&plain), started(&coached));
    assert!(
        (p[1].0 - 0.8).abs() < 1e-9 && p[1].1 == ActionChoice::ExploreNew,
        "{p:?}"
    );
    assert!(
        (c[1].0 - 1.1).abs() < 1e-9 && c[1].1 == ActionChoice::Coached,
        "{c:?}"
    );
    // One advice per attempt, each before its evaluation.
    assert_eq!(state.coach.advice.len(), state.learner.attempts.len());
    let mut waiting = None;
    for e in &coached {
        match &e.event {
            Event::AdviceGiven(a) => waiting = Some(a.attempt),
            Event::AttemptEvaluated(a) => assert_eq!(waiting.take(), Some(a.attempt)),
            _ => {}
        }
    }
    // Without a coach nothing is asked: the uncoached run has no advice.
    assert!(!plain
        .iter()
        .any(|e| matches!(e.event, Event::AdviceGiven(_))));
}

#[test]
fn a_coached_log_folds_verifies_without_its_coach_and_resumes() {
    let sim = sim();
    let (mut coach, files) = script("too_light.toml", &sim);
    let meta = lfd_tools::coach::meta_of(
        &lfd_tools::coach::CoachSpec::Script("scenarios/coach/too_light.toml".into()),
        &files,
    );
    let coaching = Coaching {
        coach: Some(&mut coach),
        meta: meta.clone(),
    };
    let (full, live) = simulate_to_bytes_coached(&sim, "coached.mcap", coaching).unwrap();
    let reader = LogReader::from_bytes(full.clone()).unwrap();
    assert_eq!(reader.run_meta().coach, meta);
    // The fold of the log is the live State.
    let folded = lfd_log::fold_all(&reader, &sim.model, |_, _| {}).unwrap();
    assert_eq!(folded.to_bytes(), live.to_bytes());
    // Re-simulated from the log's own advice: the same bytes, no coach asked.
    let advice: Vec<AdviceGiven> = reader
        .events_from(0)
        .unwrap()
        .filter_map(|e| match e.unwrap().event {
            Event::AdviceGiven(a) => Some(a),
            _ => None,
        })
        .collect();
    assert_eq!(advice.len(), 2);
    let mut logged = Logged::new(advice.clone(), None);
    let again = Coaching {
        coach: Some(&mut logged),
        meta: meta.clone(),
    };
    let (bytes, _) = simulate_to_bytes_coached(&sim, "coached.mcap", again).unwrap();
    assert!(
        bytes == full,
        "the re-simulation from the logged advice differs"
    );
    // A log that lacks the advice its run asked for cannot be re-simulated.
    let mut short = Logged::new(advice[..1].to_vec(), None);
    let lacking = Coaching {
        coach: Some(&mut short),
        meta,
    };
    let err = simulate_to_bytes_coached(&sim, "coached.mcap", lacking).unwrap_err();
    assert!(
        format!("{err:#}").contains("no advice on attempt 2"),
        "{err:#}"
    );
    // Cut inside the run (after the first advice), resumed with the log's own coach.
    let at = full.len() * 3 / 5;
    let dir = std::env::temp_dir().join(format!("lfd-coach-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("cut.mcap");
    std::fs::write(&path, &full[..at]).unwrap();
    lfd_tools::run::resume_file(&path, None, None, |_, _| lfd_tools::run::Halt::No).unwrap();
    assert!(
        std::fs::read(&path).unwrap() == full,
        "the resumed coached log differs"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn advice_out_of_place_is_refused() {
    let sim = sim();
    let (events, _) = run_with(&sim, None);
    let advice = |attempt| {
        Event::AdviceGiven(AdviceGiven {
            attempt,
            source: CoachSource::Person,
            advice: Advice::Verdict {
                verdict: CoachVerdict::Good,
                strength: Strength::Unsaid,
            },
        })
    };
    // Fold up to the first skill's start of attempt 1: a skill runs, no retract has ended.
    let mut state = State::initial(&sim.model);
    for e in &events {
        lfd_core::reduce(&sim.model, &mut state, e).unwrap();
        if matches!(e.event, Event::SkillStarted(_)) {
            break;
        }
    }
    let t = state.sim_time_ns;
    let before = state.to_bytes();
    let err = lfd_core::reduce_next(&sim.model, &mut state, t, advice(1)).unwrap_err();
    assert!(err.message.contains("skill is still running"), "{err}");
    assert_eq!(
        state.to_bytes(),
        before,
        "a refused event changed the State"
    );
    // Advice on an attempt that is not running.
    let mut state = State::initial(&sim.model);
    let mut evaluated = 0;
    for e in &events {
        if let Event::AttemptEvaluated(_) = e.event {
            evaluated += 1;
            if evaluated == 1 {
                let err = lfd_core::reduce_next(&sim.model, &mut state, e.sim_time_ns, advice(2))
                    .unwrap_err();
                assert!(err.message.contains("attempt 1 runs"), "{err}");
                let ok = lfd_core::reduce_next(&sim.model, &mut state, e.sim_time_ns, advice(1));
                assert!(ok.is_ok(), "{ok:?}");
                let twice = lfd_core::reduce_next(&sim.model, &mut state, e.sim_time_ns, advice(1))
                    .unwrap_err();
                assert!(twice.message.contains("advised already"), "{twice}");
                return;
            }
        }
        lfd_core::reduce(&sim.model, &mut state, e).unwrap();
    }
    panic!("the run evaluated no attempt");
}

#[test]
fn a_partial_demonstration_replaces_the_stroke() {
    let sim = sim();
    let (mut coach, _) = script("partial.toml", &sim);
    let (_, plain) = run_with(&sim, None);
    let (events, state) = run_with(&sim, Some(&mut coach));
    let given = events
        .iter()
        .find_map(|e| match &e.event {
            Event::AdviceGiven(a) => Some(a.clone()),
            _ => None,
        })
        .unwrap();
    let Advice::PartialDemonstration {
        relative_trajectory_m,
        frames,
        ..
    } = given.advice
    else {
        panic!("{given:?}");
    };
    assert_eq!(frames, 283);
    let policy = state.inference.policy.as_ref().unwrap();
    let mut replaced = 0;
    for step in policy
        .steps
        .iter()
        .filter(|s| s.skill == lfd_core::types::Skill::MoveWithContact)
    {
        let i = step.segment.unwrap() as usize - 1;
        assert_eq!(
            state.inference.segments[i].relative_trajectory_m,
            relative_trajectory_m
        );
        assert_ne!(
            plain.inference.segments[i].relative_trajectory_m,
            relative_trajectory_m
        );
        replaced += 1;
    }
    assert!(replaced >= 1);
    // The recording is 60 Hz; the stroke is resampled to the demonstration's 30 Hz.
    let stroke_frames = 220 - 103 + 1;
    assert!(
        relative_trajectory_m.len().abs_diff(stroke_frames / 2) <= 1,
        "{} samples",
        relative_trajectory_m.len()
    );
}

#[test]
fn the_simulated_coach_is_truthful_at_error_0_and_never_at_error_1() {
    let sim = lfd_tests::sim("vegetables.toml", 2);
    let verdicts = |error: f64| {
        let mut coach = Simulated { error };
        let (events, _) = run_with(&sim, Some(&mut coach));
        let mut out = Vec::new();
        for e in &events {
            if let Event::AdviceGiven(a) = &e.event {
                let Advice::Verdict { verdict, .. } = a.advice else {
                    panic!("{a:?}");
                };
                out.push(verdict);
            }
        }
        (out, events)
    };
    let (truthful, events) = verdicts(0.0);
    assert!(truthful.len() >= 5, "{} verdicts", truthful.len());
    // At error 0 the verdicts follow the world's truth of each attempt.
    let evals: Vec<_> = events
        .iter()
        .filter_map(|e| match &e.event {
            Event::AttemptEvaluated(a) => Some(a.clone()),
            _ => None,
        })
        .collect();
    for (v, a) in truthful.iter().zip(&evals) {
        if a.damaged_true {
            assert_eq!(*v, CoachVerdict::TooHard, "attempt {}", a.attempt);
        } else if a.goal_reached_true {
            assert_eq!(*v, CoachVerdict::Good, "attempt {}", a.attempt);
        } else {
            assert!(
                matches!(v, CoachVerdict::TooLight | CoachVerdict::NotPeeled),
                "attempt {}: {v:?}",
                a.attempt
            );
        }
    }
    // At error 1 every verdict is another than the truthful one of its attempt: the runs part
    // at the first advice, so compare the first.
    let (wrong, _) = verdicts(1.0);
    assert_ne!(wrong[0], truthful[0]);
}
