//! `simulate [SCENARIO] [-o run.mcap] [--seed N]`: runs the whole pipeline — demonstration,
//! inference, execution, self-evaluation and learning — into an MCAP log, and prints what
//! happened. A progress bar on a terminal; silent (but for the summary) when piped.

use std::io::IsTerminal as _;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use clap::Parser;
use lfd_core::state::Phase;
use lfd_tools::{run, summary};

/// Simulate a scenario and write its event log.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Args {
    /// The scenario file.
    #[arg(default_value = "scenarios/cucumber.toml")]
    scenario: PathBuf,
    /// The log to write.
    #[arg(short, long, default_value = "run.mcap")]
    output: PathBuf,
    /// The seed (default: the scenario's).
    #[arg(long)]
    seed: Option<u64>,
    /// Print nothing but errors.
    #[arg(short, long)]
    quiet: bool,
}

fn main() -> ExitCode {
    lfd_tools::report("simulate", run_cli(Args::parse()))
}

#[allow(clippy::disallowed_methods)] // wall-clock time only for the progress bar and the summary
fn run_cli(args: Args) -> anyhow::Result<ExitCode> {
    let sources = lfd_log::load_sources(&args.scenario)?;
    let sim = run::compile(&sources, args.seed)?;
    let bar = (!args.quiet && std::io::stderr().is_terminal()).then(progress_bar);
    let started = std::time::Instant::now();
    let state = run::simulate_to_file(&sim, &args.output, |env, st| {
        if let Some(bar) = &bar {
            if env.seq % 4096 == 0 {
                bar.set_message(progress_text(st));
                bar.tick();
            }
        }
    })
    .with_context(|| {
        format!(
            "simulating {} into {}",
            args.scenario.display(),
            args.output.display()
        )
    })?;
    let wall_s = started.elapsed().as_secs_f64();
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    if !args.quiet {
        print!("{}", summary::full(&sim.model, &state));
        let bytes = std::fs::metadata(&args.output)
            .map(|m| m.len())
            .unwrap_or(0);
        let sim_s = summary::secs(state.sim_time_ns);
        println!(
            "log: {} — {} events, {:.1} MiB, {:.1} s simulated in {:.2} s ({:.0}× real time)",
            args.output.display(),
            state.next_seq(),
            bytes as f64 / (1024.0 * 1024.0),
            sim_s,
            wall_s,
            sim_s / wall_s.max(1e-9)
        );
    }
    // A run that ends without learning the task is a result, not an error: exit 0.
    Ok(ExitCode::SUCCESS)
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
