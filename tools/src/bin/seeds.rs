//! `seeds SCENARIO --seeds N [--methods paper,paper_eager,epsilon_greedy,fixed,fixed@F,signature,
//! oracle] [--threads T] [--alpha A] [--epsilon E] [--csv FILE]`, or `seeds SCENARIO --windows N`
//! (the force window of every produce class over N drawn individuals, `lfd_tools::windows`):
//! runs the whole pipeline (demonstration, inference, execution, learning) in memory for N seeds
//! per learning method and prints, per method, the mean and the 95% confidence interval of the
//! learning outcomes. Parallel across runs only (std threads); every run is deterministic and
//! independent of the thread count, and the results are reported in seed order, so the output
//! is the same for any `--threads`. No log is written: the method override (`--methods`) and
//! `--alpha`/`--epsilon` change the compiled model in memory, not the scenario file.
//!
//! `seeds SCENARIO --seeds N --methods … --outcomes` prints, instead of the table, one JSON line
//! per run: the run's outcome document, which `--from-runs` reads as it reads `analyze --json`
//! (the Ray sweep's task runs one seed so, in memory, with no log).
//!
//! `seeds SCENARIO --seeds N --methods … --from-runs DIR` runs nothing: it prints the same table
//! from the runs' outcome or `analyze --json` documents in DIR (`<method>-seed<S>.json`, as the Ray sweep
//! of `tools/sweep/` writes them; a run that failed leaves `<method>-seed<S>.failed` with why).
//! A run without a result makes the table INCOMPLETE (header and footnote) and the exit code 1.
//! `--alpha`/`--epsilon` are refused there: `simulate` runs the scenario's α and ε, and the
//! header must not name rates the runs did not use. `--csv FILE` writes the per-run values in
//! either mode.
//!
//! Metrics per run, all from the robot's own self-evaluation (`goal_reached`, `damage_seen`),
//! the verdicts every method — the `fixed` baseline included — runs on; the world's truth
//! (`goal_reached_true`, `damaged_true`) is only compared with them, in the last column:
//! - attempts to first success: mean over the run's vegetables that were peeled of the attempt
//!   number of their first success;
//! - failed attempts: attempts whose own visible peeled gain did not reach 10% (or that gouged);
//! - damaged vegetables: vegetables the robot saw or felt gouged;
//! - first-try success on later vegetables of a cluster: the fraction of the vegetables that are
//!   not the first of their stiffness cluster whose first attempt succeeded;
//! - peeled vegetables;
//! - self-evaluation agrees with truth: the fraction of the run's attempts whose two verdicts
//!   (goal reached, damage) both equal the world's truth. The table's footer counts the
//!   attempts where they differ, so a rounded 1.00 cannot hide a disagreement.
//!
//! A second table puts every method against the `oracle` row (failed attempts in excess of it,
//! paired by seed) and the faithful `paper` row (the ratio of the means, with a delta-method
//! 95% interval over the paired runs), when those rows were run.
//!
//! The outcomes, the statistics and the tables' text are `lfd_tools::seeds_outcome`'s,
//! `lfd_tools::stats`'s and `lfd_tools::seeds_table`'s.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use anyhow::{bail, Context as _};
use clap::Parser;
use lfd_core::event::Event;
use lfd_core::{Model, Sources, State};
use lfd_sim::Sim;
use lfd_tools::coach::CoachSpec;
use lfd_tools::method::{parse_method_list, MethodRun};
use lfd_tools::seeds_outcome::{outcome_document, AttemptVerdict, RunOutcome, Verdicts};
use lfd_tools::seeds_table::{self, FailedRun, Overrides, TableInput};

/// Runs a scenario over many seeds per learning method.
#[derive(Debug, Parser)]
#[command(name = "seeds", version)]
struct Args {
    /// The scenario file.
    scenario: PathBuf,
    /// Seeds per method.
    #[arg(long, default_value_t = 10)]
    seeds: u32,
    /// The first seed (runs use first-seed, first-seed + 1, …).
    #[arg(long, default_value_t = 1)]
    first_seed: u64,
    /// Comma-separated methods: paper, paper_eager, epsilon_greedy, fixed, signature, oracle;
    /// `fixed@F` runs the fixed method at F newtons instead of the scenario's `fixed_force_n`.
    #[arg(long, default_value = "paper,epsilon_greedy,fixed,signature")]
    methods: String,
    /// Worker threads (default: the machine's parallelism).
    #[arg(long)]
    threads: Option<usize>,
    /// Print the per-run values as JSON lines as well.
    #[arg(long)]
    json: bool,
    /// Print each run's outcome document (a JSON line: its seed, method, simulated time and
    /// attempts' verdicts, the fields of `analyze --json` that `--from-runs` reads) instead of
    /// the table: what a task of the Ray sweep returns, with no log written.
    #[arg(long, conflicts_with_all = ["from_runs", "csv", "json", "windows"])]
    outcomes: bool,
    /// Run nothing: make the table from the runs' `analyze --json` files in this folder.
    #[arg(long, value_name = "DIR")]
    from_runs: Option<PathBuf>,
    /// Write the per-run values (method, seed, every column of the table) to this CSV file.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// Override the scenario's learning rate α for every method (the sensitivity table).
    #[arg(long, conflicts_with = "from_runs")]
    alpha: Option<f64>,
    /// Override the scenario's exploration rate ε for every method (the sensitivity table).
    #[arg(long, conflicts_with = "from_runs")]
    epsilon: Option<f64>,
    /// The coach of the `METHOD+coach` methods (issue 28): sim[:ERROR] (a simulated coach who
    /// judges from the world's truth, wrong with probability ERROR) or script:FILE. The terminal
    /// coach is simulate's: seeds runs many runs at once.
    #[arg(long, value_name = "SPEC", conflicts_with = "from_runs")]
    coach: Option<String>,
    /// Print the force window of every produce class over this many drawn individuals and exit.
    #[arg(long, conflicts_with_all = ["from_runs", "csv", "json"])]
    windows: Option<u32>,
}

/// One run's attempts' verdicts in run order and its simulated time (s).
type RunVerdicts = (Vec<AttemptVerdict>, f64);

/// Runs one seed in memory and collects its attempts' verdicts.
fn run_one(
    sources: &Sources,
    method: &MethodRun,
    over: Overrides,
    seed: u64,
    coach: Option<&CoachSpec>,
) -> anyhow::Result<RunVerdicts> {
    let mut model = Model::compile(sources, Some(seed))?;
    model.spec.learning.method = method.method;
    if let Some(a) = over.alpha {
        model.spec.learning.alpha = a;
    }
    if let Some(e) = over.epsilon {
        model.spec.learning.epsilon = e;
    }
    if let Some(f) = method.fixed_force_n {
        model.spec.learning.fixed_force_n = f;
    }
    let sim = Sim::compile(model)?;
    let mut state = State::initial(&sim.model);
    let mut attempts: Vec<AttemptVerdict> = Vec::new();
    let mut built = match coach.filter(|_| method.coached) {
        Some(spec) => Some(lfd_tools::coach::build(spec, &sim)?),
        None => None,
    };
    let coach = built
        .as_mut()
        .map(|b| &mut *b.coach as &mut dyn lfd_sim::coach::Coach);
    lfd_sim::run_coached::<std::convert::Infallible, _>(&sim, &mut state, coach, |env, _| {
        match &env.event {
            Event::AttemptStarted(a) => attempts.push(AttemptVerdict {
                slot: a.slot,
                cluster: a.cluster,
                evaluated: None,
            }),
            Event::AttemptEvaluated(a) => {
                let v = Verdicts {
                    goal_reached: a.goal_reached,
                    damage_seen: a.damage_seen,
                    goal_reached_true: a.goal_reached_true,
                    damaged_true: a.damaged_true,
                };
                match attempts.iter_mut().rev().find(|p| p.slot == a.slot) {
                    Some(p) if p.evaluated.is_none() => p.evaluated = Some(v),
                    _ => attempts.push(AttemptVerdict {
                        slot: a.slot,
                        cluster: 0,
                        evaluated: Some(v),
                    }),
                }
            }
            _ => {}
        }
        Ok(())
    })
    .map_err(|e| anyhow::anyhow!("seed {seed}: {e}"))?;
    Ok((attempts, state.sim_time_ns as f64 * 1e-9))
}

/// Every (method, seed) of the arguments, method-major, seeds in order.
fn jobs(methods: &[MethodRun], args: &Args) -> Vec<(usize, u64)> {
    (0..methods.len())
        .flat_map(|m| (0..u64::from(args.seeds)).map(move |i| (m, args.first_seed + i)))
        .collect()
}

/// Runs every job in memory on `--threads` threads; results in job order.
fn run_in_memory(
    args: &Args,
    sources: &Sources,
    methods: &[MethodRun],
) -> anyhow::Result<Vec<RunVerdicts>> {
    let jobs = jobs(methods, args);
    let coach = coach_of(args, methods)?;
    let threads = args
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, jobs.len());
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<anyhow::Result<RunVerdicts>>>> =
        Mutex::new((0..jobs.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(&(m, seed)) = jobs.get(i) else {
                    break;
                };
                let r = run_one(sources, &methods[m], overrides(args), seed, coach.as_ref());
                if let Ok(mut guard) = results.lock() {
                    guard[i] = Some(r);
                }
            });
        }
    });
    let results = results
        .into_inner()
        .map_err(|_| anyhow::anyhow!("a worker thread panicked"))?;
    results
        .into_iter()
        .map(|r| {
            r.ok_or_else(|| anyhow::anyhow!("a run did not report (a worker thread panicked)"))?
        })
        .collect()
}

/// The coach of the coached methods: required by them, refused without them.
fn coach_of(args: &Args, methods: &[MethodRun]) -> anyhow::Result<Option<CoachSpec>> {
    let coached = methods.iter().find(|m| m.coached);
    match (&args.coach, coached) {
        (None, Some(m)) => bail!(
            "method `{}` needs a coach: --coach sim:ERROR (e.g. sim:0.1) or script:FILE",
            m.token
        ),
        (Some(c), None) => {
            bail!("--coach {c}: no method is coached (name them METHOD+coach, e.g. paper+coach)")
        }
        (None, None) => Ok(None),
        (Some(c), Some(_)) => match CoachSpec::parse(c)? {
            CoachSpec::Tty => {
                bail!("--coach tty: seeds runs many runs at once; the terminal coach is simulate's")
            }
            spec => Ok(Some(spec)),
        },
    }
}

fn overrides(args: &Args) -> Overrides {
    Overrides {
        alpha: args.alpha,
        epsilon: args.epsilon,
    }
}

/// The result file of a run in a `--from-runs` folder, and the file a failed run leaves.
fn run_files(dir: &Path, method: &MethodRun, seed: u64) -> (PathBuf, PathBuf) {
    let stem = format!("{}-seed{seed}", method.token);
    (
        dir.join(format!("{stem}.json")),
        dir.join(format!("{stem}.failed")),
    )
}

/// Reads one run's result from a `--from-runs` folder: Ok(Err(reason)) when it gave none.
fn read_run(
    dir: &Path,
    method: &MethodRun,
    seed: u64,
) -> anyhow::Result<Result<RunOutcome, String>> {
    let (json, failed) = run_files(dir, method, seed);
    // A run's result is a few kB of JSON; the cap keeps a wrong folder from filling memory.
    match lfd_log::read_capped(&json, lfd_log::MAX_SOURCE_BYTES) {
        Ok(text) => RunOutcome::from_analyze_json(&text, method, seed)
            .map(Ok)
            .with_context(|| format!("{}", json.display())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Err(
            match lfd_log::read_capped(&failed, lfd_log::MAX_SOURCE_BYTES) {
                Ok(why) => why.trim().to_string(),
                Err(_) => format!("no result ({} is missing)", json.display()),
            },
        )),
        Err(e) => Err(e).with_context(|| format!("reading {}", json.display())),
    }
}

fn run(args: Args) -> anyhow::Result<ExitCode> {
    let sources = lfd_log::sources::load_sources(&args.scenario)
        .with_context(|| format!("reading {}", args.scenario.display()))?;
    // Compile once up front so a bad scenario fails before any run (or, with --from-runs,
    // before a sweep starts its tasks).
    let model = Model::compile(&sources, None)?;
    if let Some(n) = args.windows {
        let error = model.spec.world.database_error;
        let w = lfd_tools::windows::class_windows(&model.database, n, args.first_seed, error)?;
        print!(
            "{}",
            lfd_tools::windows::windows_table(&w, &model.spec.learning.vegetables, n, error)
        );
        return Ok(ExitCode::SUCCESS);
    }
    for (name, v) in [("--alpha", args.alpha), ("--epsilon", args.epsilon)] {
        if v.is_some_and(|v| !(0.0..=1.0).contains(&v)) {
            bail!("{name} must be in [0, 1]");
        }
    }
    let methods = parse_method_list(&args.methods)?;
    if args.seeds == 0 {
        bail!("--seeds must be at least 1");
    }
    let mut by_method: Vec<(MethodRun, Vec<RunOutcome>)> =
        methods.iter().map(|m| (m.clone(), Vec::new())).collect();
    let mut failed: Vec<FailedRun> = Vec::new();
    match &args.from_runs {
        None => {
            for ((m, seed), (attempts, sim_time_s)) in jobs(&methods, &args)
                .into_iter()
                .zip(run_in_memory(&args, &sources, &methods)?)
            {
                if args.outcomes {
                    let doc = outcome_document(&methods[m], seed, &attempts, sim_time_s);
                    println!("{doc}");
                }
                by_method[m]
                    .1
                    .push(RunOutcome::from_attempts(seed, &attempts, sim_time_s));
            }
            if args.outcomes {
                return Ok(ExitCode::SUCCESS);
            }
        }
        Some(dir) => {
            for (m, seed) in jobs(&methods, &args) {
                match read_run(dir, &methods[m], seed)? {
                    Ok(r) => by_method[m].1.push(r),
                    Err(reason) => failed.push(FailedRun {
                        method: methods[m].clone(),
                        seed,
                        reason,
                    }),
                }
            }
        }
    }
    if args.json {
        for (m, runs) in &by_method {
            for r in runs {
                println!("{}", seeds_table::json_line(m, r));
            }
        }
    }
    let scenario = args.scenario.display().to_string();
    print!(
        "{}",
        seeds_table::table(&TableInput {
            scenario: &scenario,
            seeds: args.seeds,
            first_seed: args.first_seed,
            overrides: overrides(&args),
            by_method: &by_method,
            failed: &failed,
            coach: args.coach.as_deref(),
        })
    );
    if let Some(path) = &args.csv {
        lfd_tools::output::write_file(path, seeds_table::csv(&by_method, &failed).as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(if failed.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn main() -> ExitCode {
    let args = Args::parse();
    lfd_tools::report("seeds", run(args))
}
