//! Running a scenario into a log: compile the model and the simulator, drive `lfd_sim::run`
//! and hand every event to the [`lfd_log::Recorder`], through `<log>.partial` renamed over the
//! log only when it is complete (and never over one of the run's own sources). Also the
//! in-memory variant used by
//! `replay --verify` (re-simulation must equal the log byte for byte) and by the tests, and
//! [`resume_file`] (`simulate --resume`): a killed run's log continued from its own sources
//! and seed (the log side — the continuation point, the checks, the safe replacement of the
//! file — is `lfd_log::resume`).

use std::io::{Cursor, Seek, Write};
use std::path::{Path, PathBuf};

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

/// The coach of a run and the `lfd.run` keys that name it (none: an uncoached run).
#[derive(Default)]
pub struct Coaching<'c> {
    pub coach: Option<&'c mut dyn lfd_sim::coach::Coach>,
    pub meta: std::collections::BTreeMap<String, String>,
}

impl std::fmt::Debug for Coaching<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Coaching")
            .field("coach", &self.coach.is_some())
            .field("meta", &self.meta.keys())
            .finish()
    }
}

impl Coaching<'_> {
    /// The run metadata of `sim`'s run with this coach.
    pub fn run_meta(&self, sim: &Sim) -> RunMeta {
        RunMeta {
            coach: self.meta.clone(),
            ..RunMeta::of_model(&sim.model)
        }
    }
}

/// Runs `sim` from its initial state into `recorder`, calling `progress` after every event.
pub fn record<W: Write + Seek + Send + 'static>(
    sim: &Sim,
    recorder: &mut Recorder<W>,
    progress: impl FnMut(&Envelope, &State) -> Halt,
) -> Result<State, RunError<LogError>> {
    record_coached(sim, recorder, None, progress)
}

/// [`record`] with a coach.
pub fn record_coached<W: Write + Seek + Send + 'static>(
    sim: &Sim,
    recorder: &mut Recorder<W>,
    coach: Option<&mut dyn lfd_sim::coach::Coach>,
    mut progress: impl FnMut(&Envelope, &State) -> Halt,
) -> Result<State, RunError<LogError>> {
    let mut state = State::initial(&sim.model);
    lfd_sim::run_coached(sim, &mut state, coach, |env, st| {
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

/// What a log being written is called until it is complete: `<log>.partial`, beside it.
pub const PARTIAL_SUFFIX: &str = ".partial";

/// The file [`simulate_to_file`] writes `path` through (`run.mcap` → `run.mcap.partial`).
pub fn partial_of(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(PARTIAL_SUFFIX);
    PathBuf::from(name)
}

/// Simulates into a log file; returns the final state. The log is written to
/// [`partial_of`]`(path)` and renamed to `path` when it is complete, so a run that fails
/// leaves `path` as it was (and removes its partial file), and a run that is killed leaves
/// `path` as it was and its partial log beside it, which `simulate --resume path` finishes.
pub fn simulate_to_file(
    sim: &Sim,
    path: &Path,
    progress: impl FnMut(&Envelope, &State) -> Halt,
) -> anyhow::Result<State> {
    simulate_to_file_coached(sim, path, Coaching::default(), progress)
}

/// [`simulate_to_file`] with a coach.
pub fn simulate_to_file_coached(
    sim: &Sim,
    path: &Path,
    coaching: Coaching<'_>,
    progress: impl FnMut(&Envelope, &State) -> Halt,
) -> anyhow::Result<State> {
    let meta = coaching.run_meta(sim);
    let partial = partial_of(path);
    let written = (|| {
        let mut recorder = Recorder::create(&partial, &sim.model.sources, &meta)?;
        let state = record_coached(sim, &mut recorder, coaching.coach, progress)?;
        recorder.finish_file()?;
        anyhow::Ok(state)
    })();
    let state = match written {
        Ok(state) => state,
        Err(e) => {
            let _ = std::fs::remove_file(&partial);
            return Err(e);
        }
    };
    move_into_place(&partial, path)?;
    Ok(state)
}

/// Renames a complete log over `path` and makes the rename durable (best effort: some file
/// systems cannot sync a folder, and the log is complete and in place either way).
fn move_into_place(from: &Path, path: &Path) -> anyhow::Result<()> {
    std::fs::rename(from, path).with_context(|| {
        format!(
            "{}: cannot move the complete log {} over it",
            path.display(),
            from.display()
        )
    })?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let _ = std::fs::File::open(dir).and_then(|d| d.sync_all());
    Ok(())
}

/// An output path that is one of the run's own sources (or the partial file of the output
/// is): writing it would destroy the scenario it is made from.
#[derive(Debug, thiserror::Error)]
#[error("-o {out}: is the run's own {role} {source_path}: writing the log there would destroy it (choose another output)")]
pub struct OutputIsSource {
    pub out: String,
    pub role: &'static str,
    pub source_path: String,
}

/// Refuses an output (or its partial file) that is one of the sources of the scenario at
/// `scenario` (files resolved relative to the scenario's folder, as `load_sources` reads them).
pub fn check_output_not_source(
    out: &Path,
    scenario: &Path,
    sources: &Sources,
) -> Result<(), OutputIsSource> {
    let dir = scenario.parent().unwrap_or(Path::new(""));
    let roles = [
        "scenario",
        "object database",
        "robot",
        "skills",
        "recorded demonstration",
    ];
    let mut paths = vec![(roles[0], scenario.to_path_buf())];
    for (role, f) in roles[1..].iter().zip(&sources.files()[1..]) {
        paths.push((role, dir.join(&f.path)));
    }
    for target in [out.to_path_buf(), partial_of(out)] {
        let Ok(t) = std::fs::canonicalize(&target) else {
            continue; // a file that does not exist is no source
        };
        for (role, p) in &paths {
            if std::fs::canonicalize(p).is_ok_and(|c| c == t) {
                return Err(OutputIsSource {
                    out: out.display().to_string(),
                    role,
                    source_path: p.display().to_string(),
                });
            }
        }
    }
    Ok(())
}

/// Simulates into memory; returns the log bytes and the final state.
pub fn simulate_to_bytes(sim: &Sim, name: &str) -> anyhow::Result<(Vec<u8>, State)> {
    simulate_to_bytes_coached(sim, name, Coaching::default())
}

/// [`simulate_to_bytes`] with a coach.
pub fn simulate_to_bytes_coached(
    sim: &Sim,
    name: &str,
    coaching: Coaching<'_>,
) -> anyhow::Result<(Vec<u8>, State)> {
    let meta = coaching.run_meta(sim);
    let mut recorder: Recorder<Cursor<Vec<u8>>> =
        Recorder::in_memory(name, &sim.model.sources, &meta)?;
    let state = record_coached(sim, &mut recorder, coaching.coach, |_, _| Halt::No)?;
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
    /// The log was already complete; it was not touched (but for `moved_from`: a complete
    /// partial log, killed between its end and its rename, was moved into place).
    Complete {
        events: u64,
        moved_from: Option<PathBuf>,
    },
    /// The log was continued and replaced by the finished log.
    Resumed {
        /// The killed run's partial log that was continued (`<log>.partial`), when it was not
        /// the log itself.
        moved_from: Option<PathBuf>,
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

/// Continues the killed run whose log is `target` and replaces it by the finished log
/// (written next to it first, renamed at the end: the log is never lost). A killed
/// `simulate -o target` left its run in `<target>.partial` ([`partial_of`]) and `target` as it
/// was: when that file exists it is the run continued, and the finished log is moved over
/// `target`.
/// The scenario, the seed and every source come from the log itself; `scenario` and `seed`,
/// when given, must match them. `progress` is called after every event of the continuation.
pub fn resume_file(
    target: &Path,
    scenario: Option<&Path>,
    seed: Option<u64>,
    mut progress: impl FnMut(&Envelope, &State) -> Halt,
) -> anyhow::Result<ResumeOutcome> {
    let partial = partial_of(target);
    let moved_from = partial.is_file().then_some(partial);
    let log = moved_from.as_deref().unwrap_or(target);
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
        Inspection::Complete { events, .. } => {
            if let Some(from) = &moved_from {
                move_into_place(from, target)?;
            }
            return Ok(ResumeOutcome::Complete { events, moved_from });
        }
        Inspection::Truncated(plan) => *plan,
    };
    let run = plan.run_meta();
    let sim = compile(plan.sources(), Some(run.seed))
        .with_context(|| format!("{}: compiling the log's own sources", log.display()))?;
    let mut coach = crate::coach::from_meta(&run.coach, &sim, log)?;
    let lfd_log::resume::Continuation {
        mut state,
        mut sink,
    } = plan.begin(&sim.model)?;
    let coach = coach
        .as_mut()
        .map(|c| &mut **c as &mut dyn lfd_sim::coach::Coach);
    lfd_sim::run_coached(&sim, &mut state, coach, |env, st| {
        sink.record(env, st)?;
        if progress(env, st) == Halt::ForKill {
            sink.sync()?;
            halt_for_kill(env.seq);
        }
        Ok::<(), ResumeError>(())
    })?;
    let resumed = sink.finish()?;
    if let Some(from) = &moved_from {
        move_into_place(from, target)?;
    }
    Ok(ResumeOutcome::Resumed {
        moved_from,
        resumed,
        sim: Box::new(sim),
        state: Box::new(state),
    })
}
