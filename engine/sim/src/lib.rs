//! lfd-sim: the simulated world and the agent; `decide` proposes events, never writes State.
pub mod coach;
pub mod demo;
pub mod dynamics;
pub mod exec;
pub mod infer;
pub mod knowledge;
pub mod learn;
pub mod percepts;
pub mod pipeline;
pub mod rng;
pub mod skills;
pub mod world;

#[cfg(test)]
mod blind_tests;
#[cfg(test)]
mod layer_tests;

pub use pipeline::{decide, run, run_coached, RunError, Sim, SimError, MAX_EVENTS, TIP_LINK};
