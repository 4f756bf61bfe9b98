//! Determinism is a tested property (DESIGN §6): the same scenario and seed give byte-identical
//! logs twice in one process and in two processes; another seed gives another log. A failure
//! names the seed and the first event where the two runs diverge.

use lfd_log::LogReader;
use lfd_tests::sim;
use lfd_tools::run::{first_divergence, simulate_to_bytes};

const SCENARIO: &str = "cucumber.toml";
const SEED: u64 = 11;

fn log_bytes(seed: u64) -> Vec<u8> {
    let sim = sim(SCENARIO, seed);
    simulate_to_bytes(&sim, "determinism.mcap")
        .expect("simulate")
        .0
}

fn assert_same(a: Vec<u8>, b: Vec<u8>, what: &str) {
    if a == b {
        return;
    }
    let ra = LogReader::from_bytes(a).expect("first log reads");
    let rb = LogReader::from_bytes(b).expect("second log reads");
    let first = first_divergence(&ra, &rb).expect("events read");
    panic!("{what}: logs differ (reproduce with seed={SEED}, scenario {SCENARIO}): {first}");
}

#[test]
fn same_seed_same_bytes_in_one_process() {
    assert_same(log_bytes(SEED), log_bytes(SEED), "two runs in one process");
}

#[test]
fn another_seed_another_log() {
    assert_ne!(
        log_bytes(SEED),
        log_bytes(SEED + 1),
        "seeds {SEED} and {} gave the same log",
        SEED + 1
    );
}

/// The child half of `same_seed_same_bytes_in_two_processes`: when the environment names an
/// output file, write the log there (the parent runs this test binary again, filtered to this
/// test). Without the variable it checks nothing and returns.
#[test]
fn child_writes_log() {
    if let Ok(path) = std::env::var("LFD_DETERMINISM_CHILD_OUT") {
        std::fs::write(path, log_bytes(SEED)).expect("child writes its log");
    }
}

#[test]
fn same_seed_same_bytes_in_two_processes() {
    let dir = std::env::temp_dir().join(format!("lfd-determinism-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("child.mcap");
    let status = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "determinism::child_writes_log",
            "--test-threads",
            "1",
        ])
        .env("LFD_DETERMINISM_CHILD_OUT", &out)
        .status()
        .expect("spawn the child process");
    assert!(status.success(), "child process failed: {status}");
    let child = std::fs::read(&out).expect("the child wrote its log");
    let _ = std::fs::remove_dir_all(&dir);
    assert_same(
        log_bytes(SEED),
        child,
        "a run in this process and one in a child process",
    );
}
