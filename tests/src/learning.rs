//! Self-evaluation and learning (issue 5): the Q-learning arithmetic, the growing action set,
//! the ε split, the stiffness clusters and the one-stroke protocol learning to peel the cucumber
//! after a failed attempt.
//! That the state folded from the written log equals the live state at every evaluation is
//! `replay.rs` (every marker, `attempt N` included, replayed from the recorded log bytes).

use lfd_core::event::{ActionAdded, ActionChoice, AttemptEvaluated, Event, QUpdated};
use lfd_core::scenario::{LearningSpec, Method};
use lfd_core::state::QTable;
use lfd_core::types::{FailureReason, Skill};

use lfd_sim::learn::{self, ChoiceInput};
use lfd_sim::percepts::SelfEvaluation;
use lfd_tests::{run_events, sim};

fn table(forces: &[f64], q: &[f64]) -> QTable {
    QTable {
        actions: forces
            .iter()
            .enumerate()
            .map(|(i, f)| ActionAdded {
                cluster: 0,
                skill: Skill::MoveWithContact,
                action: i as u32,
                target_force_n: *f,
            })
            .collect(),
        q: vec![q.to_vec(), vec![0.0; q.len()]],
    }
}

/// No a-priori class values: a learner that is not `signature` ignores them.
fn no_prior() -> learn::signature::Prior<'static> {
    learn::signature::Prior {
        run: &[],
        resistance_n: &[],
        object: 0,
        spread: 0.0,
    }
}

/// The learner's input for a choice on cluster 0's state 0 of the contact skill: `history` is
/// both the vegetable's and the cluster's, the exploration stream at its start, no oracle
/// window and no prior (a test changes a field with `..choice_input(…)`).
fn choice_input<'a>(
    spec: &'a LearningSpec,
    table: &'a QTable,
    history: &'a [SelfEvaluation],
    seed: u64,
) -> ChoiceInput<'a> {
    ChoiceInput {
        spec,
        skill: Skill::MoveWithContact,
        cluster: 0,
        table,
        s: 0,
        history,
        cluster_history: history,
        seed,
        rng_explore_word_pos: 0,
        oracle_window_n: None,
        prior: no_prior(),
        advice: &[],
        slot: 0,
    }
}

fn failure(target: f64) -> SelfEvaluation {
    SelfEvaluation {
        attempt: 1,
        vegetable: 0,
        slot: 0,
        cluster: 0,
        action: 0,
        target_force_n: target,
        goal_reached: false,
        reward: -5.0,
        reason: Some(FailureReason::TooLittleForce),
        peeled_fraction_gained: 0.0,
        mean_normal_force_n: target,
        min_normal_force_n: target - 0.2,
        max_normal_force_n: target + 0.2,
        std_normal_force_n: 0.1,
        contact_fraction: 1.0,
        engaged_fraction: 0.0,
        contact_losses: 0,
        stroke_ticks: 1000,
        damage_seen: false,
        next_state: 0,
        vegetable_done: false,
    }
}

#[test]
fn q_update_uses_the_papers_rewards_and_discount() {
    let model = sim("cucumber.toml", 1).model;
    let l = &model.spec.learning;
    assert_eq!(
        (l.reward_success, l.reward_failure, l.gamma),
        (2.0, -5.0, 0.3)
    );
    let alpha = l.alpha;
    // Failure from 0 with an all-zero next row: α·(−5).
    let t = table(&[0.5], &[0.0]);
    let u = learn::q_update(&t, 0, 0, 0, learn::reward(l, false), 0, alpha, l.gamma).unwrap();
    assert_eq!(u.q_new, alpha * -5.0);
    // Success into the goal state (row 1, all zero): α·2.
    let u = learn::q_update(&t, 0, 0, 0, learn::reward(l, true), 1, alpha, l.gamma).unwrap();
    assert_eq!(u.q_new, alpha * 2.0);
    // Bootstrapping on the next row's maximum: q + α(r + γ·max − q).
    let t = table(&[0.5, 0.8], &[-2.0, 1.0]);
    let u = learn::q_update(&t, 0, 0, 0, -5.0, 0, alpha, 0.3).unwrap();
    assert_eq!(u.q_old, -2.0);
    assert!((u.q_new - (-2.0 + alpha * (-5.0 + 0.3 * 1.0 + 2.0))).abs() < 1e-15);
}

#[test]
fn the_action_set_grows_by_0_3_n_from_0_5_n() {
    let spec = LearningSpec {
        epsilon: 0.0,
        ..LearningSpec::default()
    };
    let init = learn::initial_actions(&spec, Skill::MoveWithContact, 2);
    assert_eq!(init.len(), 2);
    assert!(init
        .iter()
        .all(|a| a.target_force_n == 0.5 && a.action == 0));
    let mut t = table(&[0.5], &[-2.5]);
    let mut history = vec![failure(0.5)];
    let mut forces = vec![0.5];
    for _ in 0..4 {
        let input = choice_input(&spec, &t, &history, 7);
        let c = learn::choose(&input).unwrap();
        assert_eq!(c.choice, ActionChoice::ExploreNew);
        let added = c.added.clone().expect("a new action");
        assert_eq!(added.action as usize, t.actions.len());
        forces.push(added.target_force_n);
        t.actions.push(added);
        for row in &mut t.q {
            row.push(0.0);
        }
        // The new action failed too: every action of the state is penalised again.
        let a = t.actions.len() - 1;
        t.q[0][a] = -2.5;
        history.push(failure(c.target_force_n));
    }
    for w in forces.windows(2) {
        assert!((w[1] - w[0] - 0.3).abs() < 1e-12, "{forces:?}");
    }
    // The first attempt on a vegetable exploits the best action (ties: the newest).
    let t = table(&[0.5, 0.8, 1.1], &[-2.5, 1.0, 1.0]);
    let input = choice_input(&spec, &t, &[], 7);
    let c = learn::choose(&input).unwrap();
    assert_eq!(
        (c.action, c.choice, c.added),
        (2, ActionChoice::Exploit, None)
    );
}

#[test]
fn exploration_splits_by_epsilon_and_is_seeded() {
    let spec = LearningSpec {
        epsilon: 0.2,
        ..LearningSpec::default()
    };
    let t = table(&[0.5, 0.8, 1.1], &[-2.5, -2.5, -2.5]);
    let history = [failure(1.1)];
    let mut random = 0;
    let mut pos = 0u128;
    let n = 5000;
    for _ in 0..n {
        let input = ChoiceInput {
            rng_explore_word_pos: pos,
            ..choice_input(&spec, &t, &history, 11)
        };
        let c = learn::choose(&input).unwrap();
        let again = learn::choose(&input).unwrap();
        assert_eq!(c, again, "the same stream position gives the same choice");
        assert!(
            c.rng_explore_word_pos > pos,
            "the choice draws from the exploration stream"
        );
        match c.choice {
            ActionChoice::ExploreRandom => {
                random += 1;
                assert!(c.action < 3 && c.added.is_none());
            }
            ActionChoice::ExploreNew => assert!((c.target_force_n - 1.4).abs() < 1e-12),
            other => panic!("unexpected {other:?}"),
        }
        pos = c.rng_explore_word_pos;
    }
    let share = random as f64 / n as f64;
    // Binomial(5000, 0.2): σ ≈ 0.0057; 4σ.
    assert!((share - 0.2).abs() < 0.023, "random retries {share}");
}

#[test]
fn kmeans_separates_soft_from_hard_produce() {
    let model = sim("cucumber.toml", 1).model;
    let labels = model.object(model.task_object).class.states.clone();
    let c = learn::assign_clusters(&model.database, labels).expect("the database has produce");
    assert_eq!(c.centroids_log10_pa.len(), 2);
    assert!(c.centroids_log10_pa[0] < c.centroids_log10_pa[1]);
    let of =
        |name: &str| learn::cluster_of(&c, name).unwrap_or_else(|| panic!("{name} not clustered"));
    assert_eq!(of("tomato"), 0, "tomato is soft");
    assert_eq!(of("carrot"), 1, "carrot is hard");
    assert_eq!(of("potato"), 1, "potato is hard");
    assert_ne!(of("tomato"), of("potato"));
    // The Q tables' states are the task class's states: unpeeled, the goal, and the gouged
    // flesh the camera can see.
    assert_eq!(
        c.state_labels,
        vec![
            "unpeeled".to_string(),
            "peeled".to_string(),
            "damaged".to_string()
        ]
    );
}

/// The one-stroke protocol learns: its first attempt, at the demonstrated 0.5 N, fails for too
/// little force, and the learner adds a larger force that peels. (The default scenario's three
/// strokes succeed in their first attempt, so it has no failure to learn from.)
#[test]
fn the_one_stroke_protocol_learns_to_peel_the_cucumber_after_a_failure() {
    let s = sim("paper_one_stroke.toml", 1);
    assert_eq!(s.model.spec.learning.method, Method::Paper);
    let (events, state) = run_events(&s);
    let evals: Vec<&AttemptEvaluated> = events
        .iter()
        .filter_map(|e| match &e.event {
            Event::AttemptEvaluated(a) => Some(a),
            _ => None,
        })
        .collect();
    let updates: Vec<&QUpdated> = events
        .iter()
        .filter_map(|e| {
            let Event::QUpdated(q) = &e.event else {
                return None;
            };
            Some(q)
        })
        .collect();
    // Self-evaluation: every evaluated attempt is followed by its Q update.
    assert_eq!(updates.len(), evals.len());
    let failed: Vec<&&AttemptEvaluated> = evals.iter().filter(|a| !a.goal_reached).collect();
    assert!(
        !failed.is_empty(),
        "the run has a failure to learn from: {evals:#?}"
    );
    for a in &evals {
        assert!(
            a.target_force_n > 0.0,
            "attempt {} has its force",
            a.attempt
        );
        assert_eq!(
            a.reason.is_none(),
            a.goal_reached,
            "attempt {}: a failure has its reason",
            a.attempt
        );
        assert!(a.stroke_ticks > 0 || a.reason == Some(FailureReason::TrajectoryFailed));
    }
    for (i, a) in evals.iter().enumerate() {
        if a.goal_reached {
            continue;
        }
        // A failure is punished: a negative reward lowers its action's Q value ...
        let q = updates[i];
        assert_eq!(
            (q.cluster, q.action),
            (a.cluster, a.action),
            "attempt {}",
            a.attempt
        );
        assert!(
            a.reward < 0.0 && q.reward < 0.0,
            "attempt {}: {a:?}",
            a.attempt
        );
        assert!(q.q_new < q.q_old, "attempt {}: {q:?}", a.attempt);
        // ... and the next attempt tries another action; after too little force, a larger one.
        let next = evals
            .get(i + 1)
            .expect("a failure is not the run's last attempt");
        assert_ne!(next.action, a.action, "attempt {}", next.attempt);
        if a.reason == Some(FailureReason::TooLittleForce) {
            assert!(
                next.target_force_n > a.target_force_n,
                "attempt {} after too little force at {} N: {} N",
                next.attempt,
                a.target_force_n,
                next.target_force_n
            );
        }
    }
    assert_eq!(
        failed[0].reason,
        Some(FailureReason::TooLittleForce),
        "the demonstrated 0.5 N is below the cucumber's engagement force"
    );
    let last = evals.last().unwrap();
    assert!(
        last.goal_reached && last.goal_reached_true,
        "the last attempt peels: {last:?}"
    );
    assert!(last.peeled_fraction_gained >= 0.10);
    assert!(updates.last().unwrap().q_new > updates.last().unwrap().q_old);
    let finished = state.finished.as_ref().expect("the run finished");
    assert!(finished.success, "{}", finished.summary);
    let cucumber = s.model.object_by_name("cucumber").unwrap().id;
    assert!(state.objects[cucumber as usize].seen_peeled_fraction >= 0.10);
    assert_eq!(state.objects[cucumber as usize].seen_state, "peeled");
}

/// Issue 17 §1: the paper adds a new action only when every existing action of the state is
/// penalised; our earlier reading (`paper_eager`) adds one after any failure.
#[test]
fn the_paper_adds_an_action_only_when_every_action_is_penalised() {
    let choose = |method: Method, q: &[f64]| {
        let spec = LearningSpec {
            method,
            epsilon: 0.0,
            ..LearningSpec::default()
        };
        let t = table(&[0.5, 0.8, 1.1], q);
        let history = [failure(1.1)];
        learn::choose(&choice_input(&spec, &t, &history, 3)).unwrap()
    };
    // 0.8 N succeeded on an earlier vegetable (Q > 0): the paper retries it, no new action.
    let c = choose(Method::Paper, &[-2.5, 1.0, -2.5]);
    assert_eq!(
        (c.action, c.added, c.choice),
        (1, None, ActionChoice::Exploit)
    );
    // An untried action (Q = 0) is not penalised either.
    let c = choose(Method::Paper, &[-2.5, -2.5, 0.0]);
    assert_eq!((c.action, c.added), (2, None));
    // Every action penalised: the paper's new action, 0.3 N above the strongest.
    let c = choose(Method::Paper, &[-2.5, -1.0, -2.5]);
    assert_eq!(c.choice, ActionChoice::ExploreNew);
    assert!((c.target_force_n - 1.4).abs() < 1e-12, "{c:?}");
    // The eager reading adds one although 0.8 N worked before.
    let c = choose(Method::PaperEager, &[-2.5, 1.0, -2.5]);
    assert_eq!(c.choice, ActionChoice::ExploreNew);
}

/// Issue 17 §2: the oracle takes the middle of the individual's true window, and only the
/// executor's oracle hook gives it that window.
#[test]
fn the_oracle_takes_the_middle_of_the_true_window() {
    let spec = LearningSpec {
        method: Method::Oracle,
        ..LearningSpec::default()
    };
    let t = table(&[0.5], &[0.0]);
    let input = ChoiceInput {
        oracle_window_n: Some((0.8, 2.0)),
        ..choice_input(&spec, &t, &[], 3)
    };
    let c = learn::choose(&input).unwrap();
    assert!((c.target_force_n - 1.4).abs() < 1e-12, "{c:?}");
    assert!(c.added.is_some());
}
