//! Running a scenario into a log: compile the model and the simulator, drive `lfd_sim::run`
//! and hand every event to the [`lfd_log::Recorder`]. Also the in-memory variant used by
//! `replay --verify` (re-simulation must equal the log byte for byte) and by the tests, and
//! [`resume_file`] (`simulate --resume`): a killed run's log continued from its own sources
//! and seed (the log side — the continuation point, the checks, the safe replacement of the
//! file — is `lfd_log::resume`).

use std::io::{Cursor, Seek, Write};
use std::path::Path;

use lfd_log::resume::{Inspection, ResumeError, Resumed};

use anyhow::Context as _;
use lfd_core::{Envelope, Model, Sources, State};
use lfd_log::{LogError, Recorder, RunMeta};
use lfd_sim::{RunError, Sim};

/// Compiles a model and its simulator from sources.
pub fn compile(sources: &Sources, seed: Option<u64>) -> anyhow::Result<Sim> {
    let model = Model::compile(sources, seed)?;
    Sim::compile(model).with_context(|| format!("compiling {}", sources.scenario.path))
}

/// Runs `sim` from its initial state into `recorder`, calling `progress` after every event.
pub fn record<W: Write + Seek + Send + 'static>(
    sim: &Sim,
    recorder: &mut Recorder<W>,
    mut progress: impl FnMut(&Envelope, &State) -> Halt,
) -> Result<State, RunError<LogError>> {
    let mut state = State::initial(&sim.model);
    lfd_sim::run(sim, &mut state, |env, st| {
        recorder.record(env, st)?;
        if progress(env, st) == Halt::ForKill {
            recorder.sync()?;
            halt_for_kill(env.seq);
        }
        Ok(())
    })?;
    Ok(state)
}

/// What a progress callback asks for after an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Halt {
    No,
    /// The crash tests' hook (`simulate --halt-after-seq`): wait until every chunk flushed so
    /// far is in the file, say so on stderr, and wait to be killed.
    ForKill,
}

/// How long a halted run waits to be killed before it gives up.
const HALT_LIMIT_S: u64 = 120;

/// [`Halt::ForKill`]: the event is recorded and every chunk flushed so far is in the file;
/// wait for the SIGKILL (exit 2 if none comes).
fn halt_for_kill(seq: u64) -> ! {
    use std::io::Write as _;
    let mut err = std::io::stderr();
    let _ = writeln!(
        err,
        "simulate: halted after seq {seq}, waiting to be killed"
    );
    let _ = err.flush();
    std::thread::sleep(std::time::Duration::from_secs(HALT_LIMIT_S));
    let _ = writeln!(
        err,
        "simulate: halted for {HALT_LIMIT_S} s and was not killed"
    );
    std::process::exit(2);
}

/// Simulates into a log file; returns the final state.
pub fn simulate_to_file(
    sim: &Sim,
    path: &Path,
    progress: impl FnMut(&Envelope, &State) -> Halt,
) -> anyhow::Result<State> {
    let meta = RunMeta::of_model(&sim.model);
    let mut recorder = Recorder::create(path, &sim.model.sources, &meta)?;
    let state = record(sim, &mut recorder, progress)?;
    recorder.finish_file()?;
    Ok(state)
}

/// Simulates into memory; returns the log bytes and the final state.
pub fn simulate_to_bytes(sim: &Sim, name: &str) -> anyhow::Result<(Vec<u8>, State)> {
    let meta = RunMeta::of_model(&sim.model);
    let mut recorder: Recorder<Cursor<Vec<u8>>> =
        Recorder::in_memory(name, &sim.model.sources, &meta)?;
    let state = record(sim, &mut recorder, |_, _| Halt::No)?;
    let bytes = recorder.finish()?.into_inner();
    Ok((bytes, state))
}

/// Where two logs of the same run first differ, as an event: "first divergence at seq N
/// (EventName)", or a note that the events agree and only the framing differs.
pub fn first_divergence(
    a: &lfd_log::LogReader,
    b: &lfd_log::LogReader,
) -> Result<String, LogError> {
    let mut ia = a.events_from(0)?;
    let mut ib = b.events_from(0)?;
    loop {
        match (ia.next().transpose()?, ib.next().transpose()?) {
            (None, None) => {
                return Ok(
                    "every event is equal; the framing (chunks, snapshots, summary) differs".into(),
                )
            }
            (Some(x), None) => {
                return Ok(format!(
                    "the first log goes on at seq {} ({})",
                    x.seq,
                    x.event.name()
                ))
            }
            (None, Some(y)) => {
                return Ok(format!(
                    "the second log goes on at seq {} ({})",
                    y.seq,
                    y.event.name()
                ))
            }
            (Some(x), Some(y)) if x != y => {
                return Ok(format!(
                    "first divergent event: seq {} ({} vs {})",
                    x.seq,
                    x.event.name(),
                    y.event.name()
                ))
            }
            _ => {}
        }
    }
}

/// What `simulate --resume` did.
#[derive(Debug)]
pub enum ResumeOutcome {
    /// The log was already complete; it was not touched.
    Complete { events: u64 },
    /// The log was continued and replaced by the finished log.
    Resumed {
        resumed: Resumed,
        /// The simulator of the log's own sources and seed, and the final State.
        sim: Box<Sim>,
        state: Box<State>,
    },
}

/// The first source whose text differs between two source sets (None: the same files,
/// whatever their paths).
fn differing_source(a: &Sources, b: &Sources) -> Option<String> {
    let (fa, fb) = (a.files(), b.files());
    if fa.len() != fb.len() {
        return Some(format!(
            "{} source files against {} (a recorded demonstration on one side only)",
            fa.len(),
            fb.len()
        ));
    }
    fa.iter()
        .zip(&fb)
        .find(|(x, y)| x.text != y.text)
        .map(|(x, y)| format!("`{}` differs from the log's `{}`", x.path, y.path))
}

/// Continues the killed run whose log is `log` and replaces the log by the finished one
/// (written next to it first, renamed at the end: the log is never lost). The scenario, the
/// seed and every source come from the log itself; `scenario` and `seed`, when given, must
/// match them. `progress` is called after every event of the continuation.
pub fn resume_file(
    log: &Path,
    scenario: Option<&Path>,
    seed: Option<u64>,
    mut progress: impl FnMut(&Envelope, &State) -> Halt,
) -> anyhow::Result<ResumeOutcome> {
    let inspection = lfd_log::resume::inspect(log)?;
    let (run, sources) = match &inspection {
        Inspection::Complete { run, sources, .. } => (run.as_ref(), sources.as_ref()),
        Inspection::Truncated(plan) => (plan.run_meta(), plan.sources()),
    };
    if let Some(s) = seed {
        anyhow::ensure!(
            s == run.seed,
            "--seed {s} does not match the seed {} of {}: a resumed run continues the log's own run (omit --seed, or pass --seed {})",
            run.seed,
            log.display(),
            run.seed
        );
    }
    if let Some(path) = scenario {
        let given = lfd_log::load_sources(path)?;
        if let Some(why) = differing_source(&given, sources) {
            anyhow::bail!(
                "scenario {} does not match the scenario {} of {} ({why}): a resumed run continues the log's own run (omit SCENARIO, or pass the log's)",
                path.display(),
                sources.scenario.path,
                log.display()
            );
        }
    }
    let plan = match inspection {
        Inspection::Complete { events, .. } => return Ok(ResumeOutcome::Complete { events }),
        Inspection::Truncated(plan) => *plan,
    };
    let run = plan.run_meta();
    let sim = compile(plan.sources(), Some(run.seed))
        .with_context(|| format!("{}: compiling the log's own sources", log.display()))?;
    let lfd_log::resume::Continuation {
        mut state,
        mut sink,
    } = plan.begin(&sim.model)?;
    lfd_sim::run(&sim, &mut state, |env, st| {
        sink.record(env, st)?;
        if progress(env, st) == Halt::ForKill {
            sink.sync()?;
            halt_for_kill(env.seq);
        }
        Ok::<(), ResumeError>(())
    })?;
    let resumed = sink.finish()?;
    Ok(ResumeOutcome::Resumed {
        resumed,
        sim: Box::new(sim),
        state: Box::new(state),
    })
}
