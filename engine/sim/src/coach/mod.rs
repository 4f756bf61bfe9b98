//! Coaching (issue 28, the paper's future work): the house's side of a person's advice. A
//! [`Coach`] is asked once per attempt, after its closing retract and before its evaluation
//! ([`due`]); what it says is an `AdviceGiven` event that the loop folds like any other, so a
//! coached run replays and verifies from its log without the coach ([`Logged`]). This module
//! owns when a coach is asked and the coaches that need the simulator (the simulated coach,
//! who judges from the world's truth, [`Simulated`]; the logged one; the re-inference of a
//! partial demonstration, [`partial`]). It must not decide what the learner does with the
//! advice (that is `exec::evaluate` and `learn::coached`), and no coach reaches the world.

pub mod partial;
mod simulated;

use std::collections::BTreeMap;

use lfd_core::event::{AdviceGiven, AttemptEvaluated, AttemptStarted};
use lfd_core::state::{Phase, State};

use crate::pipeline::Sim;

pub use simulated::Simulated;

/// Why a coach could not advise.
#[derive(Debug, thiserror::Error)]
pub enum CoachError {
    #[error("{0}")]
    Partial(#[from] partial::PartialError),
    #[error("the coach: {0}")]
    Io(String),
    #[error(
        "the log holds no advice on attempt {attempt}, which its coached run asked for (the log \
         is not the record of this run: re-simulate it with its own coach)"
    )]
    NotLogged { attempt: u32 },
}

/// What a coach is shown when it is asked about an attempt.
#[derive(Debug, Clone, Copy)]
pub struct Asked<'a> {
    pub sim: &'a Sim,
    /// The whole State, the world's truth included: a coach is the house's (a person who
    /// watches the vegetable); only its words reach the robot.
    pub state: &'a State,
    pub attempt: &'a AttemptStarted,
    /// The robot's self-evaluation of the attempt before any advice, with the truth columns.
    pub evaluation: &'a AttemptEvaluated,
}

/// A source of advice.
pub trait Coach {
    /// The advice on the attempt of `asked` (`Advice::Nothing` for none).
    fn advise(&mut self, asked: &Asked<'_>) -> Result<AdviceGiven, CoachError>;
}

/// The attempt a coach is to be asked about now: the running attempt's closing retract has
/// ended, it is not evaluated yet, and the coach has not been asked about it. None otherwise
/// (and always in a run without a coach, whose loop never calls this).
pub fn due(state: &State) -> Option<&AttemptStarted> {
    if state.phase != Phase::Execution || state.learner.clusters.is_none() {
        return None;
    }
    let attempt = state.exec.attempt.as_ref()?;
    let waiting = state.exec.skill.is_none() && state.exec.retracted;
    (waiting && state.coach.on(attempt.attempt).is_none()).then_some(attempt)
}

/// Asks `coach` about the due attempt, if one is due.
pub fn ask(
    sim: &Sim,
    state: &State,
    coach: &mut dyn Coach,
) -> Result<Option<AdviceGiven>, CoachError> {
    let Some(attempt) = due(state) else {
        return Ok(None);
    };
    let Some(clusters) = state.learner.clusters.as_ref() else {
        return Ok(None);
    };
    let evaluation = crate::exec::evaluated(&sim.model, sim.house(), state, attempt, clusters);
    let asked = Asked {
        sim,
        state,
        attempt,
        evaluation: &evaluation,
    };
    coach.advise(&asked).map(Some)
}

/// The coach of a log's re-simulation (`replay --verify`) or continuation: the advice the log
/// holds, attempt by attempt, and for an attempt it does not hold the live coach `then` (a
/// resumed run goes on with its coach), or an error (a re-simulation must ask only what was
/// asked).
pub struct Logged<'c> {
    logged: BTreeMap<u32, AdviceGiven>,
    then: Option<&'c mut dyn Coach>,
}

impl std::fmt::Debug for Logged<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Logged")
            .field("attempts", &self.logged.keys().collect::<Vec<_>>())
            .field("then", &self.then.is_some())
            .finish()
    }
}

impl<'c> Logged<'c> {
    pub fn new(
        advice: impl IntoIterator<Item = AdviceGiven>,
        then: Option<&'c mut dyn Coach>,
    ) -> Self {
        Logged {
            logged: advice.into_iter().map(|a| (a.attempt, a)).collect(),
            then,
        }
    }
}

impl Coach for Logged<'_> {
    fn advise(&mut self, asked: &Asked<'_>) -> Result<AdviceGiven, CoachError> {
        let attempt = asked.attempt.attempt;
        if let Some(a) = self.logged.remove(&attempt) {
            return Ok(a);
        }
        match self.then.as_deref_mut() {
            Some(c) => c.advise(asked),
            None => Err(CoachError::NotLogged { attempt }),
        }
    }
}
