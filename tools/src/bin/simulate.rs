//! `simulate [SCENARIO] [-o run.mcap] [--seed N] [--method M] [--coach SPEC]`: runs the whole pipeline — demonstration,
//! inference, execution, self-evaluation and learning — into an MCAP log, and prints what
//! happened. A progress bar on a terminal; silent (but for the summary) when piped.
//!
//! The log is written to `run.mcap.partial` beside the output and renamed at the end, so a
//! run that fails or is killed leaves the previous `run.mcap` untouched. An output that is one
//! of the run's own sources is refused (exit 2).
//!
//! `simulate --resume run.mcap` continues a killed run's log (`run.mcap.partial` when a killed
//! `simulate -o run.mcap` left one, else `run.mcap` itself) from its last complete snapshot,
//! with the log's own scenario, sources and seed (a SCENARIO or `--seed` given too must match
//! them), and replaces `run.mcap` by the finished log, which equals an uninterrupted run's log
//! byte for byte. A complete log is left untouched (exit 0).

use std::io::IsTerminal as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context as _;
use clap::Parser;
use lfd_core::state::Phase;
use lfd_core::{Envelope, State};
use lfd_tools::run::{Halt, ResumeOutcome};
use lfd_tools::{run, summary};

/// The scenario when none is given.
const DEFAULT_SCENARIO: &str = "scenarios/cucumber.toml";
/// The log when `-o` is not given.
const DEFAULT_OUTPUT: &str = "run.mcap";

/// Simulate a scenario and write its event log.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Args {
    /// The scenario file [default: scenarios/cucumber.toml]. With --resume: optional, and it
    /// must be the log's own scenario.
    scenario: Option<PathBuf>,
    /// The log to write [default: run.mcap], through `<log>.partial` renamed at the end.
    #[arg(short, long, conflicts_with = "resume")]
    output: Option<PathBuf>,
    /// The seed (default: the scenario's). With --resume: optional, and it must be the log's.
    #[arg(long)]
    seed: Option<u64>,
    /// The learning method instead of the scenario's: paper, paper_eager, epsilon_greedy, fixed,
    /// fixed@F (the fixed method at F newtons), signature or oracle. The log attaches the scenario
    /// with this method written into its `[learning]` table, so replay and analyze see the method
    /// that ran.
    #[arg(long, conflicts_with = "resume")]
    method: Option<String>,
    /// A coach who advises after every attempt (the paper's future work): script:FILE (a TOML
    /// list of advice by attempt), tty (you, at the terminal) or sim[:ERROR] (a simulated coach
    /// who judges from the world's truth and is wrong with probability ERROR). The log records
    /// every advice on /coach; replay and --verify need no coach, --resume goes on with this one.
    #[arg(long, conflicts_with = "resume", value_name = "SPEC")]
    coach: Option<String>,
    /// Continue the killed run of this log from its last complete snapshot (with the log's
    /// own scenario, sources and seed) and replace it by the finished log, which equals an
    /// uninterrupted run's byte for byte. A complete log is left as it is.
    #[arg(long, value_name = "LOG")]
    resume: Option<PathBuf>,
    /// Print nothing but errors.
    #[arg(short, long)]
    quiet: bool,
    /// Testing only (the crash tests): after recording event N, say so on stderr and wait to
    /// be killed (at most 120 s, then fail).
    #[arg(long, hide = true, value_name = "N")]
    halt_after_seq: Option<u64>,
}

fn main() -> ExitCode {
    lfd_tools::report("simulate", run_cli(Args::parse()))
}

/// After every event: the progress bar, and the test hook `--halt-after-seq`.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    halt_after_seq: Option<u64>,
}

impl Progress {
    fn new(args: &Args) -> Progress {
        Progress {
            // The terminal coach asks on stderr: no bar to draw over its questions.
            bar: (!args.quiet
                && std::io::stderr().is_terminal()
                && args.coach.as_deref() != Some("tty"))
            .then(progress_bar),
            halt_after_seq: args.halt_after_seq,
        }
    }

    fn event(&self, env: &Envelope, st: &State) -> Halt {
        if let Some(bar) = &self.bar {
            if env.seq.is_multiple_of(4096) {
                bar.set_message(progress_text(st));
                bar.tick();
            }
        }
        if self.halt_after_seq == Some(env.seq) {
            Halt::ForKill
        } else {
            Halt::No
        }
    }

    fn done(self) {
        if let Some(bar) = self.bar {
            bar.finish_and_clear();
        }
    }
}

#[allow(clippy::disallowed_methods)] // wall-clock time only for the progress bar and the summary
fn run_cli(args: Args) -> anyhow::Result<ExitCode> {
    if let Some(log) = &args.resume {
        return resume(&args, log);
    }
    let scenario = args
        .scenario
        .clone()
        .unwrap_or_else(|| PathBuf::from(DEFAULT_SCENARIO));
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(DEFAULT_OUTPUT));
    let mut sources = lfd_log::load_sources(&scenario)?;
    run::check_output_not_source(&output, &scenario, &sources)?;
    if let Some(m) = &args.method {
        lfd_tools::method::apply_to_sources(
            &mut sources,
            &lfd_tools::method::parse_method_run(m)?,
        )?;
    }
    let sim = run::compile(&sources, args.seed)?;
    for w in sim.demo.warnings() {
        eprintln!("simulate: warning: {w}");
    }
    let mut built = match &args.coach {
        Some(spec) => Some(lfd_tools::coach::build(
            &lfd_tools::coach::CoachSpec::parse(spec)?,
            &sim,
        )?),
        None => None,
    };
    let trace = built.as_ref().and_then(|b| b.trace.clone());
    let coaching = match built.as_mut() {
        Some(b) => run::Coaching {
            coach: Some(&mut *b.coach),
            meta: b.meta.clone(),
        },
        None => run::Coaching::default(),
    };
    let progress = Progress::new(&args);
    let started = std::time::Instant::now();
    let state = run::simulate_to_file_coached(&sim, &output, coaching, |env, st| {
        if let Some(t) = &trace {
            t.observe(env, st);
        }
        progress.event(env, st)
    })
    .with_context(|| {
        format!(
            "simulating {} into {}",
            scenario.display(),
            output.display()
        )
    })?;
    let wall_s = started.elapsed().as_secs_f64();
    progress.done();
    if !args.quiet {
        print!("{}", summary::full(&sim.model, &state, None));
        print_log_line(&output, &state, wall_s);
    }
    // A run that ends without learning the task is a result, not an error: exit 0.
    Ok(ExitCode::SUCCESS)
}

#[allow(clippy::disallowed_methods)] // wall-clock time only for the summary
fn resume(args: &Args, log: &Path) -> anyhow::Result<ExitCode> {
    let progress = Progress::new(args);
    let started = std::time::Instant::now();
    let outcome = run::resume_file(log, args.scenario.as_deref(), args.seed, |env, st| {
        progress.event(env, st)
    })
    .with_context(|| format!("resuming {}", log.display()))?;
    let wall_s = started.elapsed().as_secs_f64();
    progress.done();
    match outcome {
        ResumeOutcome::Complete { events, moved_from } => {
            if !args.quiet {
                match moved_from {
                    Some(from) => println!(
                        "{} was complete ({events} events, its run finished) but not yet renamed: moved to {}",
                        from.display(),
                        log.display()
                    ),
                    None => println!(
                        "{} is complete ({events} events, its run finished): nothing to resume, the file is unchanged",
                        log.display()
                    ),
                }
            }
        }
        ResumeOutcome::Resumed {
            moved_from,
            resumed,
            sim,
            state,
        } => {
            if let (Some(from), false) = (&moved_from, args.quiet) {
                println!(
                    "the killed run of {} left its log in {}: continuing it",
                    log.display(),
                    from.display()
                );
            }
            if !args.quiet {
                print!("{}", summary::full(&sim.model, &state, None));
                let killed = resumed
                    .killed_last_seq
                    .map_or("held no complete chunk".to_string(), |s| {
                        format!("held the events through seq {s}")
                    });
                println!(
                    "resumed {} {}: the killed run's log {killed}; {} events copied, {} re-simulated events equal to the killed run's, {} new",
                    log.display(),
                    resumed.start,
                    resumed.copied_events,
                    resumed.checked_events,
                    resumed.events - resumed.copied_events - resumed.checked_events
                );
                print_log_line(log, &state, wall_s);
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn print_log_line(output: &Path, state: &State, wall_s: f64) {
    let bytes = std::fs::metadata(output).map(|m| m.len()).unwrap_or(0);
    let sim_s = summary::secs(state.sim_time_ns);
    println!(
        "log: {} — {} events, {:.1} MiB, {:.1} s simulated in {:.2} s ({:.0}× real time)",
        output.display(),
        state.next_seq(),
        bytes as f64 / (1024.0 * 1024.0),
        sim_s,
        wall_s,
        sim_s / wall_s.max(1e-9)
    );
}

fn progress_bar() -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new_spinner();
    bar.set_style(
        indicatif::ProgressStyle::with_template("{spinner} {elapsed} {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner()),
    );
    bar
}

fn progress_text(st: &lfd_core::State) -> String {
    let phase = match st.phase {
        Phase::Start | Phase::Demo => "demonstration",
        Phase::Inference => "inference",
        Phase::Execution => "execution",
        Phase::Finished => "done",
    };
    format!(
        "{phase}: t {:.2} s, seq {}, attempts {}",
        summary::secs(st.sim_time_ns),
        st.next_seq(),
        st.learner.attempts.len()
    )
}
