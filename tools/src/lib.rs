//! lfd-tools: the pieces the thin binaries share — running a scenario into a log, reporting
//! errors once with the right exit code, and the summaries. The binaries in `src/bin/` only
//! parse arguments and call these.

pub mod analyze;
pub mod coach;
pub mod events;
pub mod export;
pub mod import;
pub mod method;
pub mod output;
pub mod run;
pub mod seeds_outcome;
pub mod seeds_table;
pub mod stats;
pub mod summary;
pub mod view;
pub mod windows;

use std::process::ExitCode;

/// The exit code of a failed command (docs/bad-input.md): 1 when the target is not in the log,
/// 2 for every other error.
pub fn exit_code_of(err: &anyhow::Error) -> u8 {
    match err.downcast_ref::<lfd_log::LogError>() {
        Some(e) => e.exit_code() as u8,
        None => 2,
    }
}

/// Prints the error once, with its context chain, and returns the exit code.
pub fn report(tool: &str, result: anyhow::Result<ExitCode>) -> ExitCode {
    match result {
        Ok(code) => code,
        Err(err) => {
            eprintln!("{tool}: {}", message(&err));
            ExitCode::from(exit_code_of(&err))
        }
    }
}

/// The context chain joined by `: `, each cause once: an error whose text already holds its
/// source's (`run.mcap: event seq 40 (…): why` over `event seq 40 (…): why`) does not repeat it.
pub fn message(err: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in err.chain() {
        let text = cause.to_string();
        if out.contains(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
    }
    out
}
