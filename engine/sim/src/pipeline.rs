//! The run's top level: [`Sim`] (the compiled, immutable parts of a run beside the core
//! `Model`), [`decide`] (which proposes the next batch of events from the State, never writing
//! it) and [`run`] (the loop that numbers, folds and hands each event to a sink). The loop is
//! the same for a live run, a re-simulation (`replay --verify`) and a resumed run.
//!
//! The loop is **decide → reduce → append**: `decide` proposes, `reduce` checks and folds each
//! event into the State, and only an event the reducer accepted is handed to the sink (the log
//! recorder) with the State after it. A rejected event stops the run with
//! [`RunError::Reduce`] and never reaches the log, so every log holds only events its reducer
//! accepts, in the order it accepted them.

use lfd_core::event::{DemoStarted, RunStarted};
use lfd_core::state::Phase;
use lfd_core::{
    reduce, Envelope, Event, Model, Proposed, ReduceError, State, ENGINE_VERSION, SCHEMA_VERSION,
};

use crate::demo::{DemoError, DemoPlan};
use crate::dynamics::{Arm, ArmError};
use crate::infer::{InferError, SkillClassifier};
use crate::knowledge::Knowledge;
use crate::skills::scratch::Scratch;
use crate::world::{World, WorldError};

/// The URDF link whose frame is the arm's tip.
pub const TIP_LINK: &str = "right_hand";

/// Why a model could not be compiled or a run could not go on.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error("{file}: {source}")]
    Arm { file: String, source: Box<ArmError> },
    #[error("{0}")]
    World(Box<WorldError>),
    #[error("{0}")]
    Demo(Box<DemoError>),
    #[error("{0}")]
    Infer(Box<InferError>),
}

// Boxed: the errors carry file names and messages, and a large `Err` would be copied through
// every `decide` call of the 1 kHz loop.
impl From<WorldError> for SimError {
    fn from(e: WorldError) -> Self {
        SimError::World(Box::new(e))
    }
}
impl From<DemoError> for SimError {
    fn from(e: DemoError) -> Self {
        SimError::Demo(Box::new(e))
    }
}
impl From<InferError> for SimError {
    fn from(e: InferError) -> Self {
        SimError::Infer(Box::new(e))
    }
}

/// Everything compiled once per run, beside the core model.
#[derive(Debug)]
pub struct Sim {
    pub model: Model,
    /// The world: the arm and the object classes as they are (drawn around the database).
    pub world: World,
    /// What the robot knows: the arm and the object classes as the database lists them.
    pub knowledge: Knowledge,
    pub demo: DemoPlan,
    pub infer: SkillClassifier,
    /// Memos of the controller's pure functions (not State: see `skills::scratch`).
    pub scratch: Scratch,
}

impl Sim {
    /// Compiles the arm, the world, the demonstration and the classifier.
    pub fn compile(model: Model) -> Result<Sim, SimError> {
        let robot = &model.sources.robot;
        let arm = Arm::from_urdf(&robot.text, TIP_LINK).map_err(|source| SimError::Arm {
            file: robot.path.clone(),
            source: Box::new(source),
        })?;
        // The robot knows the database; the world is compiled from the classes drawn around
        // it (`[world] database_error`), so the two differ as a real database and a real
        // vegetable do.
        let knowledge = Knowledge::compile(&model, arm.clone())?;
        let world = World::compile(&crate::world::truth::true_model(&model), arm)?;
        let demo = DemoPlan::compile(&model)?;
        let infer = SkillClassifier::compile(&model)?;
        Ok(Sim {
            model,
            world,
            knowledge,
            demo,
            infer,
            scratch: Scratch::default(),
        })
    }
}

impl Sim {
    /// The house's view of the compiled run (the executor's world, knowledge and memos).
    pub fn house(&self) -> crate::exec::House<'_> {
        crate::exec::House {
            demonstrated_m3: self.demo.demonstrated_m3(self.model.task_object),
            world: &self.world,
            knowledge: &self.knowledge,
            scratch: &self.scratch,
        }
    }
}

/// The next batch of events. Reads `state`, never writes it.
pub fn decide(sim: &Sim, state: &State) -> Result<Vec<Proposed>, SimError> {
    let mut out = Vec::new();
    decide_into(sim, state, &mut out)?;
    Ok(out)
}

/// [`decide`] into `out` (cleared first), so a run reuses one batch buffer instead of
/// allocating one per tick.
pub fn decide_into(sim: &Sim, state: &State, out: &mut Vec<Proposed>) -> Result<(), SimError> {
    out.clear();
    if state.phase == Phase::Execution {
        crate::exec::decide_execution(&sim.model, sim.house(), state, out);
        return Ok(());
    }
    out.extend(decide_outside_execution(sim, state)?);
    Ok(())
}

/// The batches of the phases around execution (a few events each, once per run or per
/// demonstration frame).
fn decide_outside_execution(sim: &Sim, state: &State) -> Result<Vec<Proposed>, SimError> {
    let at = |event| Proposed {
        sim_time_ns: state.sim_time_ns,
        event,
    };
    let model = &sim.model;
    Ok(match state.phase {
        Phase::Start => vec![at(Event::RunStarted(RunStarted {
            schema_version: SCHEMA_VERSION,
            engine_version: ENGINE_VERSION.to_string(),
            model_digest: model.digest,
            seed: model.seed,
            scenario_name: model.spec.name.clone(),
        }))],
        Phase::Demo if state.demo.source.is_none() => {
            let started: DemoStarted = sim.demo.started();
            vec![at(Event::DemoStarted(started))]
        }
        Phase::Demo => {
            let k = state.demo.frames.len() as u32;
            let frame = sim.demo.frame(k, state.seed, state.rng.demo);
            let t = frame.frame_time_ns.max(state.sim_time_ns);
            let mut out = vec![Proposed {
                sim_time_ns: t,
                event: Event::DemoFramePerceived(frame),
            }];
            // With the first and the last frame: what the containers held before and after.
            if let Some(c) = sim.demo.contents_seen(k, state.seed, state.rng.sensor) {
                out.push(Proposed {
                    sim_time_ns: t,
                    event: Event::ContentsPerceived(c),
                });
            }
            out
        }
        Phase::Inference => {
            let inf = crate::infer::infer(model, &sim.infer, &state.demo)?;
            let mut out: Vec<Proposed> =
                Vec::with_capacity(inf.piks.len() + inf.segments.len() + 1);
            out.extend(inf.piks.into_iter().map(|p| at(Event::PikDetected(p))));
            out.extend(
                inf.segments
                    .into_iter()
                    .map(|s| at(Event::SegmentClassified(s))),
            );
            out.push(at(Event::PolicyInferred(inf.policy)));
            out
        }
        // The execution phase is decided into the run's buffer by `decide_into`.
        Phase::Execution | Phase::Finished => Vec::new(),
    })
}

/// Why a run stopped early.
#[derive(Debug, thiserror::Error)]
pub enum RunError<E: std::error::Error + 'static> {
    #[error("{0}")]
    Sim(#[from] SimError),
    #[error(
        "reducer rejected an event decide proposed (a bug; reproduce with seed={seed}): {source}"
    )]
    Reduce { seed: u64, source: ReduceError },
    #[error("decide proposed nothing in phase {0:?} (a bug)")]
    Stalled(Phase),
    #[error("the run exceeded {0} events without finishing")]
    TooLong(u64),
    #[error("decide proposed a batch that breaks the batch rules resuming relies on (a bug; reproduce with seed={seed}): {what}")]
    Batch { seed: u64, what: String },
    #[error("{0}")]
    Sink(E),
    #[error("{0}")]
    Coach(#[from] crate::coach::CoachError),
}

/// An upper bound on the events of one run (every loop is bounded).
pub const MAX_EVENTS: u64 = 200_000_000;

/// Checks the two rules of a batch that make a run resumable from its log (`simulate
/// --resume`, `lfd_log::resume`): every event of a batch carries the same sim time, and an
/// `AttemptStarted` is the last event of its batch. With the recorder's snapshot policy
/// (a snapshot after every `AttemptStarted` and after the first event of every new second)
/// they mean that every snapshot sits at a batch boundary the run can go on from: after an
/// `AttemptStarted` the batch is over, and the first event of a new second opens its batch
/// (an earlier event of the same batch would have had the same time and been snapshotted
/// itself), so the state before it ends the previous one. `decide` is the only place a batch
/// is cut; this check is the guard that a change to it cannot silently break resuming.
pub fn check_batch(batch: &[Proposed]) -> Result<(), String> {
    let Some(first) = batch.first() else {
        return Ok(());
    };
    for (i, p) in batch.iter().enumerate() {
        if p.sim_time_ns != first.sim_time_ns {
            return Err(format!(
                "event {i} ({}) of a batch of {} is at {} ns, the batch's first ({}) at {} ns",
                p.event.name(),
                batch.len(),
                p.sim_time_ns,
                first.event.name(),
                first.sim_time_ns
            ));
        }
        if matches!(p.event, Event::AttemptStarted(_)) && i + 1 != batch.len() {
            return Err(format!(
                "AttemptStarted is event {i} of a batch of {}, not its last",
                batch.len()
            ));
        }
    }
    Ok(())
}

/// Runs from `state` until `RunFinished`: decide, number, reduce, then hand to the sink (with
/// the State after the event; an event `reduce` rejects is never handed over). The sink writes the log; a failing sink stops the run. `state`
/// must be at a batch boundary: the initial state, or the state after the last event of a
/// batch (a resumed run starts from one, see [`check_batch`]).
pub fn run<E, F>(sim: &Sim, state: &mut State, sink: F) -> Result<(), RunError<E>>
where
    E: std::error::Error + 'static,
    F: FnMut(&Envelope, &State) -> Result<(), E>,
{
    run_coached(sim, state, None, sink)
}

/// [`run`] with a coach: whenever one is due ([`crate::coach::due`]: an attempt's closing
/// retract has ended and the coach has not been asked about it) the coach's `AdviceGiven` is
/// the batch instead of `decide`'s, and the evaluation `decide` proposes next reads it. Without
/// a coach this is [`run`], event for event.
pub fn run_coached<E, F>(
    sim: &Sim,
    state: &mut State,
    mut coach: Option<&mut dyn crate::coach::Coach>,
    mut sink: F,
) -> Result<(), RunError<E>>
where
    E: std::error::Error + 'static,
    F: FnMut(&Envelope, &State) -> Result<(), E>,
{
    let mut batch = Vec::with_capacity(16);
    while !state.finished() {
        let advice = match coach.as_deref_mut() {
            Some(c) => crate::coach::ask(sim, state, c)?,
            None => None,
        };
        if let Some(a) = advice {
            batch.clear();
            batch.push(Proposed {
                sim_time_ns: state.sim_time_ns,
                event: Event::AdviceGiven(a),
            });
        } else {
            decide_into(sim, state, &mut batch)?;
        }
        if batch.is_empty() {
            return Err(RunError::Stalled(state.phase));
        }
        check_batch(&batch).map_err(|what| RunError::Batch {
            seed: state.seed,
            what,
        })?;
        for p in batch.drain(..) {
            if state.next_seq() >= MAX_EVENTS {
                return Err(RunError::TooLong(MAX_EVENTS));
            }
            // The envelope is built here and folded by reference (`reduce_next` would return it
            // by value: one more copy of a 448-byte value per event).
            let env = Envelope {
                seq: state.next_seq(),
                sim_time_ns: p.sim_time_ns,
                event: p.event,
            };
            reduce(&sim.model, state, &env).map_err(|source| RunError::Reduce {
                seed: state.seed,
                source,
            })?;
            sink(&env, state).map_err(RunError::Sink)?;
        }
    }
    Ok(())
}
