//! lfd-sim: the simulated world and the agent; `decide` proposes events, never writes State.
pub mod dynamics;
