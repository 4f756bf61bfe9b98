//! Running a scenario into a log: compile the model and the simulator, drive `lfd_sim::run`
//! and hand every event to the [`lfd_log::Recorder`]. Also the in-memory variant used by
//! `replay --verify` (re-simulation must equal the log byte for byte) and by the tests.

use std::io::{Cursor, Seek, Write};
use std::path::Path;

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
    mut progress: impl FnMut(&Envelope, &State),
) -> Result<State, RunError<LogError>> {
    let mut state = State::initial(&sim.model);
    lfd_sim::run(sim, &mut state, |env, st| {
        recorder.record(env, st)?;
        progress(env, st);
        Ok(())
    })?;
    Ok(state)
}

/// Simulates into a log file; returns the final state.
pub fn simulate_to_file(
    sim: &Sim,
    path: &Path,
    progress: impl FnMut(&Envelope, &State),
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
    let state = record(sim, &mut recorder, |_, _| {})?;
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
