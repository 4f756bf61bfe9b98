//! `--coach` through the binaries (issue 28): the terminal coach answered through a pipe
//! (its prompt and force plot on stderr, its advice changing the next attempt's force in
//! `simulate`'s and `analyze`'s output, the log verifying without a coach, the Foxglove export's
//! `/log` carrying the advice); a bad coach script or spec exits 2 naming the file and the
//! place; `seeds` refuses a coached method without a coach and the terminal coach.

use std::io::Write as _;
use std::process::{Command, Stdio};

use crate::{bin, exe, repo, text, tmp};

/// `simulate` with `--coach tty`, its stdin fed `input`.
fn simulate_with_stdin(args: &[&str], input: &str) -> std::process::Output {
    let mut child = Command::new(exe("simulate").unwrap())
        .current_dir(repo())
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run simulate");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    child.wait_with_output().unwrap()
}

#[test]
fn the_terminal_coach_is_asked_and_its_advice_steers_and_replays() {
    let log = tmp("tty-coached.mcap");
    let o = simulate_with_stdin(
        &[
            "scenarios/paper_one_stroke.toml",
            "-o",
            log.to_str().unwrap(),
            "--coach",
            "tty",
        ],
        "too lite\ntoo light a lot\n\n",
    );
    let (stdout, stderr) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{stdout}\n{stderr}");
    // The prompt, the plot of the stroke's force, and the refusal of a line that is no advice.
    assert!(stderr.contains("advice? good | not peeled"), "{stderr}");
    assert!(
        stderr.contains('█') && stderr.contains("0.50 N ┤"),
        "{stderr}"
    );
    assert!(stderr.contains("`too lite` is no advice"), "{stderr}");
    // The second attempt presses 0.5 + 2 × 0.3 N (the paper rule alone: 0.8 N).
    let row2 = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("2  cucumber"))
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(row2.contains("1.10 N"), "{row2}");
    assert!(stdout.contains("attempt   1: too_light a_lot"), "{stdout}");
    let v = bin("replay", &[log.to_str().unwrap(), "--verify"]);
    let (vout, verr) = text(&v);
    assert_eq!(v.status.code(), Some(0), "{vout}\n{verr}");
    assert!(vout.contains("byte for byte"), "{vout}");
    let a = bin("analyze", &[log.to_str().unwrap()]);
    let (aout, _) = text(&a);
    assert!(
        aout.contains(
            "coach on attempt 1 (person): too_light a_lot → attempt 2 at 1.10 N (coached)"
        ),
        "{aout}"
    );
    let fox = tmp("tty-coached-foxglove.mcap");
    let e = bin(
        "export",
        &[log.to_str().unwrap(), "--foxglove", fox.to_str().unwrap()],
    );
    assert_eq!(e.status.code(), Some(0), "{:?}", text(&e));
    let bytes = std::fs::read(&fox).unwrap();
    use foxglove::Decode as _;
    let lines: Vec<String> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == "/log")
        .map(|m| {
            foxglove::messages::Log::decode(&m.data[..])
                .unwrap()
                .message
        })
        .collect();
    assert!(
        lines
            .iter()
            .any(|l| l == "coach on attempt 1 (person): too_light a_lot"),
        "{lines:?}"
    );
}

/// A coach script with `body`, written to a temporary file.
fn script(name: &str, body: &str) -> String {
    let p = tmp(name);
    std::fs::write(&p, body).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn a_bad_coach_script_exits_2_naming_the_file_and_the_place() {
    let cases: [(&str, &str, &str); 7] = [
        (
            "verdict.toml",
            "[[advice]]\nattempt = 1\nverdict = \"perfect\"\n",
            ":3:11: unknown verdict `perfect`",
        ),
        (
            "zero.toml",
            "[[advice]]\nattempt = 0\nverdict = \"good\"\n",
            ":2:11: attempt 0: attempts count from 1",
        ),
        (
            "both.toml",
            "[[advice]]\nattempt = 1\nverdict = \"good\"\npartial_demonstration = \"x.csv\"\n",
            "give a verdict or a partial_demonstration, not both",
        ),
        (
            "twice.toml",
            "[[advice]]\nattempt = 1\nverdict = \"good\"\n[[advice]]\nattempt = 1\nverdict = \"uneven\"\n",
            ":5:11: attempt 1 is advised twice",
        ),
        (
            "key.toml",
            "[[advice]]\nattempt = 1\nverdict = \"good\"\nforce_n = 2.0\n",
            ":4:1: unknown field `force_n`",
        ),
        (
            "strength.toml",
            "[[advice]]\nattempt = 1\nverdict = \"too_hard\"\nstrength = \"very\"\n",
            ":4:12: unknown strength `very`",
        ),
        (
            "missing-csv.toml",
            "[[advice]]\nattempt = 1\npartial_demonstration = \"no-such.csv\"\n",
            "no-such.csv: cannot read the partial demonstration",
        ),
    ];
    for (name, body, want) in cases {
        let path = script(name, body);
        let out = tmp("bad-coach.mcap");
        let spec = format!("script:{path}");
        let o = bin(
            "simulate",
            &[
                "scenarios/paper_one_stroke.toml",
                "-o",
                out.to_str().unwrap(),
                "--coach",
                &spec,
            ],
        );
        let (_, stderr) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{name}: {stderr}");
        assert!(
            stderr.contains(name) && stderr.contains(want),
            "{name}: {stderr}"
        );
        assert!(!out.exists(), "{name}: a log was written");
    }
    // A recording the inference finds no stroke in: the mocap recording's approach alone.
    let rec =
        std::fs::read_to_string(repo().join("scenarios/demos/cucumber_mocap_60hz.csv")).unwrap();
    let head: Vec<&str> = rec.lines().take_while(|l| l.starts_with('#')).collect();
    let rows: Vec<&str> = rec.lines().skip(head.len()).take(81).collect();
    std::fs::write(tmp("approach-only.csv"), format!("{}\n", rows.join("\n"))).unwrap();
    let path = script(
        "no-stroke.toml",
        "[[advice]]\nattempt = 1\npartial_demonstration = \"approach-only.csv\"\n",
    );
    let spec = format!("script:{path}");
    let o = bin(
        "simulate",
        &[
            "scenarios/paper_one_stroke.toml",
            "-o",
            tmp("ns.mcap").to_str().unwrap(),
            "--coach",
            &spec,
        ],
    );
    let (_, stderr) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("no-stroke.toml:3:25")
            && stderr
                .contains("approach-only.csv: the inference found no move_with_contact segment"),
        "{stderr}"
    );
}

/// `seeds` on the one-stroke scenario, one seed, with `extra` arguments.
fn seeds_args(extra: &[&'static str]) -> Vec<&'static str> {
    let mut v = vec!["seeds", "scenarios/paper_one_stroke.toml", "--seeds", "1"];
    v.extend_from_slice(extra);
    v
}

#[test]
fn a_bad_coach_spec_or_a_coached_method_without_a_coach_exits_2() {
    let simulate = |coach: &'static str| {
        vec![
            "simulate",
            "scenarios/paper_one_stroke.toml",
            "--coach",
            coach,
        ]
    };
    let cases = [
        (simulate("sim:1.5"), "not an error probability in [0, 1]"),
        (
            simulate("person"),
            "expected script:FILE, tty, sim or sim:ERROR",
        ),
        (
            seeds_args(&["--methods", "paper+coach"]),
            "method `paper+coach` needs a coach",
        ),
        (
            seeds_args(&["--methods", "paper", "--coach", "sim:0.1"]),
            "no method is coached",
        ),
        (
            seeds_args(&["--methods", "paper+coach", "--coach", "tty"]),
            "the terminal coach is simulate's",
        ),
        (
            vec![
                "simulate",
                "scenarios/paper_one_stroke.toml",
                "--method",
                "paper+coach",
            ],
            "a run's coach is `--coach SPEC`",
        ),
    ];
    for (args, want) in cases {
        let o = bin(args[0], &args[1..]);
        let (_, stderr) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(want), "{args:?}: {stderr}");
    }
}

#[test]
fn seeds_runs_a_coached_method_beside_its_uncoached_one() {
    let o = bin(
        "seeds",
        &[
            "scenarios/paper_one_stroke.toml",
            "--seeds",
            "2",
            "--methods",
            "paper,paper+coach",
            "--coach",
            "sim:0",
            "--threads",
            "2",
        ],
    );
    let (stdout, stderr) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{stdout}\n{stderr}");
    assert!(
        stdout.contains("the +coach rows coached by --coach sim:0"),
        "{stdout}"
    );
    assert!(stdout.contains("| paper+coach |"), "{stdout}");
}
