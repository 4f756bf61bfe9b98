//! lfd-sim: the simulated world and the agent; `decide` proposes events, never writes State.
pub mod demo;
pub mod dynamics;
pub mod exec;
pub mod infer;
pub mod learn;
pub mod pipeline;
pub mod rng;
pub mod skills;
pub mod world;

pub use pipeline::{decide, run, RunError, Sim, SimError, MAX_EVENTS, TIP_LINK};
