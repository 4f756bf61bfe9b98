//! The CLI through the real binaries, one module per topic. This file holds only the shared
//! helpers (paths, running a binary, one default-scenario log per test process); each module
//! owns its topic's tests and must not depend on another module's files.

mod analyze;
mod bad_input;
mod coach;
mod contract;
mod crash;
mod export;
mod import;
mod output;
mod readme;
mod report_browser;
mod robot_pinocchio;
mod sweep;

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

/// The interop venv with the pinned PyPI packages (tools/interop/requirements.txt), made by
/// tools/interop/venv.sh on first use (under the target directory, or at `$LFD_INTEROP_VENV`
/// when CI made it first) and reused while its stamp matches. Once per test process: two
/// concurrent venv.sh runs on a missing venv would delete each other's half-made install. A venv
/// that cannot be made fails the test that needs it, never skips it.
pub fn interop_venv() -> &'static Path {
    static VENV: OnceLock<PathBuf> = OnceLock::new();
    VENV.get_or_init(|| {
        let dir = std::env::var_os("LFD_INTEROP_VENV")
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("interop-venv"));
        let script = repo().join("tools/interop/venv.sh");
        let o = Command::new("bash")
            .arg(&script)
            .arg(&dir)
            .output()
            .expect("run bash tools/interop/venv.sh");
        let (stdout, stderr) = text(&o);
        assert!(
            o.status.success(),
            "cannot make the interoperability venv at {} with {} (python3 -m venv + pip install \
             -r tools/interop/requirements.txt); the interop tests need it:\n{stdout}\n{stderr}",
            dir.display(),
            script.display()
        );
        dir
    })
}

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

pub fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lfd-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// The path of the lfd-tools binary `name` (None: lfd-tools builds no such binary).
pub fn exe(name: &str) -> Option<&'static str> {
    Some(match name {
        "simulate" => env!("CARGO_BIN_EXE_simulate"),
        "replay" => env!("CARGO_BIN_EXE_replay"),
        "robot" => env!("CARGO_BIN_EXE_robot"),
        "seeds" => env!("CARGO_BIN_EXE_seeds"),
        "analyze" => env!("CARGO_BIN_EXE_analyze"),
        "export" => env!("CARGO_BIN_EXE_export"),
        "import" => env!("CARGO_BIN_EXE_import"),
        _ => return None,
    })
}

/// Runs the binary at `exe` in the folder `dir` with `args`.
pub fn run_exe<S: AsRef<OsStr>>(exe: &str, dir: &Path, args: &[S]) -> Output {
    Command::new(exe)
        .current_dir(dir)
        .args(args)
        .output()
        .expect("run the binary")
}

pub fn bin(name: &str, args: &[&str]) -> Output {
    let exe = exe(name).unwrap_or_else(|| panic!("no binary named {name} in lfd-tools"));
    run_exe(exe, &repo(), args)
}

/// The first pair of lines where the texts `a` and `b` differ (None: one is the other with
/// more lines, or they are equal).
pub fn first_differing_lines<'a>(a: &'a str, b: &'a str) -> Option<(&'a str, &'a str)> {
    a.lines().zip(b.lines()).find(|(x, y)| x != y)
}

pub fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// The paper's one-stroke run (a failed attempt at 0.5 N, then a success), shared by the tests
/// of this binary that take a failure apart (the default run succeeds at once).
pub fn one_stroke_log() -> &'static Path {
    static LOG: OnceLock<PathBuf> = OnceLock::new();
    LOG.get_or_init(|| {
        let out = tmp("one-stroke.mcap");
        let o = bin(
            "simulate",
            &[
                "scenarios/paper_one_stroke.toml",
                "-o",
                out.to_str().unwrap(),
            ],
        );
        let (stdout, stderr) = text(&o);
        assert_eq!(
            o.status.code(),
            Some(0),
            "simulate failed:\n{stdout}\n{stderr}"
        );
        out
    })
}

/// One default-scenario log shared by the tests of this binary.
pub fn default_log() -> &'static Path {
    static LOG: OnceLock<PathBuf> = OnceLock::new();
    LOG.get_or_init(|| {
        let out = tmp("run.mcap");
        let o = bin("simulate", &["-o", out.to_str().unwrap()]);
        let (stdout, stderr) = text(&o);
        assert_eq!(
            o.status.code(),
            Some(0),
            "simulate failed:\n{stdout}\n{stderr}"
        );
        assert!(
            stdout.contains("policy: approach(peeler)"),
            "summary lacks the policy:\n{stdout}"
        );
        assert!(
            stdout.contains("attempts:"),
            "summary lacks the attempts:\n{stdout}"
        );
        assert!(
            stderr.is_empty(),
            "simulate printed to stderr when piped:\n{stderr}"
        );
        out
    })
}
