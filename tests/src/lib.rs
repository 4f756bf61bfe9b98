//! lfd-tests: helpers shared by the integration-test modules — finding the repository's
//! scenarios, compiling them, and running them in memory. Tests live in `main.rs`'s modules.

use std::path::PathBuf;

use lfd_core::{Envelope, Model, Sources, State};
use lfd_sim::Sim;

/// The repository root (tests run from `tests/`).
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The sources of `scenarios/<name>`.
pub fn sources(name: &str) -> Sources {
    let path = repo_root().join("scenarios").join(name);
    lfd_log::sources::load_sources(&path).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The compiled simulator of `scenarios/<name>` with a seed.
pub fn sim(name: &str, seed: u64) -> Sim {
    let model = Model::compile(&sources(name), Some(seed)).unwrap_or_else(|e| panic!("{e}"));
    Sim::compile(model).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Runs a whole scenario in memory: every envelope and the final State.
pub fn run_events(sim: &Sim) -> (Vec<Envelope>, State) {
    let mut state = State::initial(&sim.model);
    let mut events = Vec::new();
    lfd_sim::run::<std::convert::Infallible, _>(sim, &mut state, |env, _| {
        events.push(env.clone());
        Ok(())
    })
    .unwrap_or_else(|e| panic!("run failed: {e}"));
    (events, state)
}
