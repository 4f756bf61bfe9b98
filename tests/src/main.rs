//! lfd integration tests: one binary, one module per topic.
mod analyze;
mod bad_input;
mod baselines;
mod determinism;
mod fuzz_regressions;
mod golden;
mod inference;
mod kit;
mod kit_variants;
mod learning;
mod physics;
mod recording;
mod replay;
mod resume;
mod schema;
mod skill_examples;
mod world;
