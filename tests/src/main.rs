//! lfd integration tests: one binary, one module per topic.
mod determinism;
mod inference;
mod learning;
mod log;
mod physics;
mod replay;
mod world;
