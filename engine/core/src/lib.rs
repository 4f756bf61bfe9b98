//! lfd-core: the immutable [`Model`], the [`Event`] vocabulary, the [`State`] and the pure
//! [`reduce`]. Everything here is a function of its inputs: no I/O, no RNG, no clock, no physics.
//! The simulator (`lfd-sim`) proposes events; the log (`lfd-log`) stores them; this crate folds them.

pub mod advice;
pub mod carry;
pub mod codec;
pub mod event;
pub mod marker;
pub mod reduce;
pub mod scenario;
pub mod state;
pub mod types;

pub use event::{Channel, Envelope, Event, Proposed, SCHEMA_VERSION};
pub use marker::{Marker, MarkerError};
pub use reduce::{reduce, reduce_next, ReduceError};
pub use scenario::{Model, ScenarioError, Sources};
pub use state::State;

/// The engine version written into every log (`RunStarted`, `lfd.run`).
pub const ENGINE_VERSION: &str = env!("CARGO_PKG_VERSION");
