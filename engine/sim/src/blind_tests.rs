//! The agent is blind to the world's truth (issue 24 item 3): every batch of whole runs is
//! decided again on a State whose every truth field is poisoned, and the agent's events — the
//! controllers', the self-evaluation's and the learner's, with the truth columns the house
//! records blanked — must not change. The poisoned fields are found by destructuring every
//! State type by name ([`poison`]), so a new field does not compile here until it is sorted
//! into the robot's senses or the world's truth. Three planted reads
//! ([`crate::percepts::plant`]) show that the check fails when the agent does read the truth,
//! and a scan of the sources shows that no agent file can name a `State` or a `World`.

use lfd_core::event::{AttemptEvaluated, Event, SkillStarted};
use lfd_core::scenario::{Method, SourceFile, Sources};
use lfd_core::state::{ExecState, Individual, ObjectState, RobotState, State};
use lfd_core::{reduce_next, Model, Proposed};

use crate::percepts::plant::{self, Plant};
use crate::{decide, Sim};

const DB: &str = include_str!("../../../scenarios/objects.toml");
const VEGETABLES: &str = include_str!("../../../scenarios/vegetables.toml");
const SCOOP: &str = include_str!("../../../scenarios/scoop.toml");
const SKILLS: &str = include_str!("../../../scenarios/skills/skills.csv");
const URDF: &str = include_str!("../../../scenarios/robots/baxter_right_arm.urdf");

fn vegetables(seed: u64, method: Method, max_attempts: u32) -> Sim {
    scenario("vegetables.toml", VEGETABLES, seed, method, max_attempts)
}

fn scenario(name: &str, text: &str, seed: u64, method: Method, max_attempts: u32) -> Sim {
    let f = |path: &str, text: &str| SourceFile {
        path: path.into(),
        text: text.into(),
    };
    let sources = Sources {
        scenario: f(name, text),
        database: f("objects.toml", DB),
        robot: f("robots/baxter_right_arm.urdf", URDF),
        skills: f("skills/skills.csv", SKILLS),
        demo_csv: None,
    };
    let mut model = Model::compile(&sources, Some(seed)).unwrap_or_else(|e| panic!("{e}"));
    model.spec.learning.method = method;
    model.spec.execution.max_attempts = max_attempts;
    Sim::compile(model).unwrap_or_else(|e| panic!("{e}"))
}

/// A finite value no sensor reads: a poisoned float.
const BAD: f64 = 7.77e7;

/// `state` with every truth field poisoned. Each State type is destructured by name: a field
/// is either the robot's (left alone: `Percepts::of` reads it), the house's control (left
/// alone: the house decides with it, the agent never gets it) or the world's truth (poisoned).
fn poison(state: &State) -> State {
    let mut s = state.clone();
    let State {
        last_seq: _,
        sim_time_ns: _,
        phase: _,
        seed: _,
        rng,
        demo: _,
        inference: _,
        robot,
        objects,
        exec,
        learner,
        finished: _,
        // The coach's words are the robot's (a simulated coach's source of them is not).
        coach: _,
    } = &mut s;
    // The world's streams (the sensors' and the demonstrator's noise) are the world's.
    rng.demo ^= 0x5a5a;
    rng.sensor ^= 0x5a5a;
    poison_robot(robot);
    objects.iter_mut().for_each(poison_object);
    poison_exec(exec);
    for a in &mut learner.attempts {
        let AttemptEvaluated {
            goal_reached_true,
            damaged_true,
            ..
        } = a;
        *goal_reached_true = !*goal_reached_true;
        *damaged_true = !*damaged_true;
    }
    s
}

fn poison_robot(r: &mut RobotState) {
    let RobotState {
        ticks,
        q: _,
        qd: _,
        tau_applied_nm,
        tool_in_world_m,
        contact_force_n,
        normal_force_n,
        in_contact,
        blade_engaged,
        wrench_force_n: _,
        wrench_torque_nm: _,
        grasped: _,
        contact_object,
        finger_rad: _,
        tactile_n: _,
        grasp_in_hand_m,
        hand_velocity_m_per_s,
        hand_angular_velocity_rad_per_s,
    } = r;
    *ticks = ticks.wrapping_add(12_345);
    *tau_applied_nm = [BAD; 7];
    *tool_in_world_m = [BAD; 3];
    *contact_force_n = [BAD; 3];
    *normal_force_n = BAD;
    *in_contact = !*in_contact;
    *blade_engaged = !*blade_engaged;
    *contact_object = Some(contact_object.map_or(0, |o| o.wrapping_add(1)));
    *grasp_in_hand_m = [BAD; 3];
    *hand_velocity_m_per_s = [BAD; 3];
    *hand_angular_velocity_rad_per_s = [BAD; 3];
}

fn poison_object(o: &mut ObjectState) {
    let ObjectState {
        class: _,
        position_m,
        yaw_rad,
        present: _,
        attached_to_hand: _,
        individual,
        seen_state: _,
        seen_peeled_fraction: _,
        seen_centroid_m: _,
        seen_yaw_rad: _,
        contents,
        spilled_m3,
        dip_depth_m,
        seen_fill_m3: _,
        demo_fill_start_m3: _,
        demo_fill_m3: _,
    } = o;
    *position_m = [BAD; 3];
    *yaw_rad = BAD;
    if let Some(k) = contents {
        k.volume_m3 = BAD;
    }
    *spilled_m3 = BAD;
    *dip_depth_m = BAD;
    if let Some(Individual {
        radius_m,
        length_m,
        engage_force_n,
        release_force_n,
        damage_force_n,
        axial_cells: _,
        angular_cells: _,
        skin,
        peeled_cells,
        damaged_cells,
    }) = individual
    {
        // The grid's size stays (the world indexes its skin with it); everything on it lies.
        *radius_m *= 3.0;
        *length_m *= 3.0;
        *engage_force_n *= 1e3;
        *release_force_n *= 1e3;
        *damage_force_n *= 1e3;
        skin.iter_mut()
            .for_each(|c| *c = lfd_core::state::CELL_DAMAGED);
        *peeled_cells = peeled_cells.wrapping_add(777);
        *damaged_cells = damaged_cells.wrapping_add(777);
    }
}

fn poison_exec(e: &mut ExecState) {
    let ExecState {
        attempt: _,
        attempts_started: _,
        skills_started: _,
        skill,
        skill_ticks: _,
        last_command: _,
        camera_frames: _,
        next_step: _,
        failure: _,
        retracted: _,
        skill_camera_frame: _,
        slot: _,
        vegetables_succeeded: _,
        slot_attempts: _,
        stroke: _,
        seen_peeled_at_contact: _,
        true_peeled_at_contact,
        anchor: _,
        seen_spilled_m3: _,
        seen_spilled_at_attempt_m3: _,
        seen_fill_at_attempt_m3: _,
        true_fill_at_attempt_m3,
        true_spilled_at_attempt_m3,
    } = e;
    *true_peeled_at_contact = Some(BAD);
    *true_fill_at_attempt_m3 = Some(BAD);
    *true_spilled_at_attempt_m3 = BAD;
    if let Some(SkillStarted {
        true_peeled_fraction,
        ..
    }) = skill
    {
        *true_peeled_fraction = BAD;
    }
}

/// The agent's part of a batch, with the truth columns the house records blanked.
fn agent_events(batch: &[Proposed]) -> Vec<Event> {
    batch
        .iter()
        .filter_map(|p| match &p.event {
            Event::SkillStarted(k) => Some(Event::SkillStarted(SkillStarted {
                true_peeled_fraction: 0.0,
                ..k.clone()
            })),
            Event::SkillCommanded(_)
            | Event::SkillEnded(_)
            | Event::AttemptStarted(_)
            | Event::ActionAdded(_)
            | Event::ClustersAssigned(_)
            | Event::QUpdated(_) => Some(p.event.clone()),
            Event::AttemptEvaluated(a) => Some(Event::AttemptEvaluated(AttemptEvaluated {
                goal_reached_true: false,
                damaged_true: false,
                ..a.clone()
            })),
            _ => None,
        })
        .collect()
}

/// What one poisoned run showed.
#[derive(Debug, Default)]
struct Checked {
    /// The first batch whose agent events changed under the poison.
    leak: Option<String>,
    compared: u32,
    /// The poison changed the world's own events somewhere (else it proved nothing).
    world_differs: bool,
    failed_attempts: u32,
    /// Attempts whose force a coach's direction set.
    coached_attempts: u32,
}

/// Runs `sim` to its end, deciding every batch that is not a plain tick, and every
/// `tick_stride`-th tick, again on the poisoned State; stops at the first leak.
fn check(sim: &Sim, tick_stride: u64) -> Checked {
    check_coached(sim, tick_stride, None)
}

/// [`check`] with a coach asked whenever one is due (its advice is the robot's: not poisoned).
fn check_coached(
    sim: &Sim,
    tick_stride: u64,
    mut coach: Option<&mut dyn crate::coach::Coach>,
) -> Checked {
    let mut state = State::initial(&sim.model);
    let mut out = Checked::default();
    let mut ticks = 0u64;
    while !state.finished() {
        let advice = coach
            .as_deref_mut()
            .and_then(|c| crate::coach::ask(sim, &state, c).unwrap_or_else(|e| panic!("{e}")));
        if let Some(a) = advice {
            let t = state.sim_time_ns;
            reduce_next(&sim.model, &mut state, t, Event::AdviceGiven(a))
                .unwrap_or_else(|e| panic!("{e}"));
            continue;
        }
        let batch = decide(sim, &state).unwrap_or_else(|e| panic!("{e}"));
        let tick = matches!(
            batch.first().map(|p| &p.event),
            Some(Event::SkillCommanded(_))
        );
        ticks += u64::from(tick);
        let executing = state.learner.clusters.is_some();
        if executing && (!tick || ticks.is_multiple_of(tick_stride)) {
            let other = decide(sim, &poison(&state)).unwrap_or_else(|e| panic!("{e}"));
            out.compared += 1;
            out.world_differs |= batch != other;
            if agent_events(&batch) != agent_events(&other) {
                out.leak = Some(format!(
                    "at {} ns ({}): the agent's events changed under the poison",
                    state.sim_time_ns,
                    batch.first().map_or("-", |p| p.event.name())
                ));
                return out;
            }
        }
        for p in batch {
            if let Event::AttemptEvaluated(a) = &p.event {
                out.failed_attempts += u32::from(!a.goal_reached);
            }
            if let Event::AttemptStarted(a) = &p.event {
                let coached = a.choice == lfd_core::event::ActionChoice::Coached;
                out.coached_attempts += u32::from(coached);
            }
            reduce_next(&sim.model, &mut state, p.sim_time_ns, p.event)
                .unwrap_or_else(|e| panic!("{e}"));
        }
    }
    out
}

/// Every learner but the oracle (the one baseline handed the truth, by the house), over seeds
/// whose runs fail attempts, on the vegetables: no agent event changes under the poison.
#[test]
fn the_agent_decides_the_same_on_a_state_whose_every_truth_is_poisoned() {
    plant::set(None);
    let methods = [
        Method::Paper,
        Method::PaperEager,
        Method::EpsilonGreedy,
        Method::Fixed,
        Method::Signature,
    ];
    let mut failed = 0;
    for method in methods {
        for seed in [1, 2] {
            let sim = vegetables(seed, method, 8);
            failed += blind_run(&sim, &format!("{method:?}, seed {seed}"));
        }
    }
    assert!(
        failed > 0,
        "no run failed an attempt: no failure path was compared"
    );
}

/// The poison check of one run: no leak, enough proposals compared, the poison reached the
/// world. Returns the run's failed attempts.
fn blind_run(sim: &Sim, what: &str) -> u32 {
    let c = check(sim, 97);
    assert_eq!(c.leak, None, "{what}");
    assert!(c.compared > 200, "{what}: {c:?}");
    assert!(
        c.world_differs,
        "{what}: the poison never reached the world"
    );
    c.failed_attempts
}

/// The scoop's agent is blind to the rice (issue 27): the world's contents, spills and dips are
/// poisoned with the rest, and nothing the agent proposes changes; the robot reads only the
/// cameras' fills.
#[test]
fn the_scoop_agent_decides_the_same_with_the_rice_poisoned() {
    plant::set(None);
    let failed: u32 = [1, 2]
        .into_iter()
        .map(|seed| {
            let sim = scenario("scoop.toml", SCOOP, seed, Method::Paper, 3);
            blind_run(&sim, &format!("scoop, seed {seed}"))
        })
        .sum();
    assert!(
        failed > 0,
        "no attempt failed: the check saw no failure to judge"
    );
}

/// A coach whose verdicts depend on the attempt's number alone: too light a lot, too hard, not
/// peeled, good, uneven, in turn.
struct Cycling;

impl crate::coach::Coach for Cycling {
    fn advise(
        &mut self,
        asked: &crate::coach::Asked<'_>,
    ) -> Result<lfd_core::event::AdviceGiven, crate::coach::CoachError> {
        use lfd_core::event::{Advice, CoachSource, CoachVerdict as V, Strength};
        let n = asked.attempt.attempt;
        let verdict = [V::TooLight, V::TooHard, V::NotPeeled, V::Good, V::Uneven][n as usize % 5];
        Ok(lfd_core::event::AdviceGiven {
            attempt: n,
            source: CoachSource::Person,
            advice: Advice::Verdict {
                verdict,
                strength: Strength::ALot,
            },
        })
    }
}

/// A coached agent is as blind as an uncoached one (issue 28): with every verdict in turn
/// steering the learner, no agent event changes under the poison.
#[test]
fn the_coached_agent_decides_the_same_with_the_truth_poisoned() {
    plant::set(None);
    for method in [Method::Paper, Method::Signature] {
        let sim = vegetables(1, method, 8);
        let c = check_coached(&sim, 97, Some(&mut Cycling));
        assert_eq!(c.leak, None, "{method:?}");
        assert!(c.compared > 200 && c.world_differs, "{method:?}: {c:?}");
        assert!(c.failed_attempts > 0, "{method:?}: no failure to judge");
        assert!(
            c.coached_attempts > 0,
            "{method:?}: the coach never steered: {c:?}"
        );
    }
}

/// Each planted read of the truth is caught by the check above.
#[test]
fn the_poison_check_catches_each_planted_read_of_the_truth() {
    for p in [
        Plant::EngagementForce,
        Plant::BladeEngaged,
        Plant::PeeledCells,
    ] {
        plant::set(Some(p));
        let c = check(&vegetables(1, Method::Signature, 8), 7);
        plant::set(None);
        assert!(c.leak.is_some(), "{p:?} was not caught: {c:?}");
    }
}

/// The agent's files cannot name the State or the world's model: they get `Percepts` and
/// `Knowledge` (the house, the world and the tests may).
#[test]
fn no_agent_file_names_the_state_or_the_worlds_model() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/src");
    let mut files = Vec::new();
    for dir in ["skills", "learn", "infer"] {
        for e in std::fs::read_dir(format!("{root}/{dir}")).unwrap() {
            files.push(e.unwrap().path());
        }
    }
    for f in ["exec/choose.rs", "exec/evaluate.rs"] {
        files.push(format!("{root}/{f}").into());
    }
    assert!(files.len() > 20, "{files:?}");
    for path in files {
        let text = std::fs::read_to_string(&path).unwrap();
        // A test module at the end of a file may build States.
        let code = text.split("\n#[cfg(test)]\nmod ").next().unwrap_or("");
        for (i, line) in code.lines().enumerate() {
            let line = line.split("//").next().unwrap_or("");
            let names = |w: &str| {
                line.match_indices(w).any(|(k, _)| {
                    let before = line[..k].chars().next_back();
                    let after = line[k + w.len()..].chars().next();
                    !before.is_some_and(|c| c.is_alphanumeric() || c == '_')
                        && !after.is_some_and(|c| c.is_alphanumeric() || c == '_')
                })
            };
            assert!(
                !names("State") && !names("World"),
                "{}:{}: an agent file names the State or the world's model: {line}",
                path.display(),
                i + 1
            );
        }
    }
}
