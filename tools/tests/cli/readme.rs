//! The README's walk through a run is a test (issue 19): every command of the `sh` blocks of the
//! sections "Looking at a run", "analyze" and "Coaching" of README.md, "export" of docs/export.md and "Real
//! demonstrations" of docs/inference.md runs on the default run, in that order, and must exit 0;
//! an output block marked `<!-- output of: TOOL ARGS -->` in those files must be exactly what
//! that command prints. The commands are read from the files themselves, so editing them is
//! enough to change what is tested; `LFD_README_EXAMPLES=write` rewrites the output blocks from
//! what the binaries print (then read the diff).
//!
//! One default run (the shared `default_log`) serves every block. The commands run in a fresh
//! temporary folder holding it as `run.mcap` (and links to the repository's `scenarios/` and
//! `tests/`), so what they write (figures, exports, the page) goes there.

use super::*;

/// The sections whose commands are checked, in order: the file and the start of the section's
/// `## ` heading.
const SECTIONS: [(&str, &str); 5] = [
    ("README.md", "## Looking at a run"),
    ("README.md", "## analyze"),
    ("README.md", "## Coaching"),
    ("docs/export.md", "## export"),
    ("docs/inference.md", "## Real demonstrations"),
];
const OUTPUT_MARK: &str = "<!-- output of: ";

/// One command of a README `sh` block: the binary and its arguments.
#[derive(Debug, Clone, PartialEq)]
struct Example {
    tool: String,
    args: Vec<String>,
}

impl Example {
    fn text(&self) -> String {
        format!("{} {}", self.tool, self.args.join(" "))
    }
}

/// `cargo run --release -p lfd-tools --bin TOOL -- ARGS  # comment` → (TOOL, ARGS).
fn parse_command(line: &str) -> Option<Example> {
    let code = line.split(" #").next().unwrap_or("").trim();
    let rest = code.strip_prefix("cargo run --release -p lfd-tools --bin ")?;
    let (tool, args) = rest.split_once(" -- ").unwrap_or((rest, ""));
    Some(Example {
        tool: tool.trim().to_string(),
        args: args.split_whitespace().map(str::to_string).collect(),
    })
}

/// The text of the section of `text` (the file `file`) whose heading starts with `h`.
fn section<'t>(file: &str, text: &'t str, h: &str) -> &'t str {
    let at = text
        .find(&format!("\n{h}"))
        .unwrap_or_else(|| panic!("{file} has no section `{h}`"));
    let body = &text[at + 1..];
    let end = body[3..].find("\n## ").map_or(body.len(), |e| e + 4);
    &body[..end]
}

/// Each file of [`SECTIONS`] once, in order, with its text.
fn files() -> Vec<(&'static str, String)> {
    let mut out: Vec<(&'static str, String)> = Vec::new();
    for (f, _) in SECTIONS {
        if !out.iter().any(|(g, _)| *g == f) {
            out.push((f, std::fs::read_to_string(repo().join(f)).unwrap()));
        }
    }
    out
}

/// Every command line of the `sh` blocks of a section.
fn commands(section: &str) -> Vec<Example> {
    let mut out = Vec::new();
    let mut in_sh = false;
    for line in section.lines() {
        match line.trim_end() {
            "```sh" => in_sh = true,
            "```" => in_sh = false,
            l if in_sh && !l.trim_start().starts_with('#') && !l.trim().is_empty() => {
                let ex = parse_command(l).unwrap_or_else(|| {
                    panic!("an example block holds what is not a `cargo run` command: {l}")
                });
                out.push(ex);
            }
            _ => {}
        }
    }
    out
}

/// The output blocks of the README: (the byte range of the block's body, the command).
fn output_blocks(readme: &str) -> Vec<(std::ops::Range<usize>, Example)> {
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(i) = readme[from..].find(OUTPUT_MARK) {
        let at = from + i + OUTPUT_MARK.len();
        let end = at + readme[at..].find(" -->").expect("an unclosed output mark");
        let mark = &readme[at..end];
        let ex = parse_mark(mark).unwrap_or_else(|| panic!("an empty output mark: {mark:?}"));
        let fence = end + readme[end..].find("```\n").expect("a fence after the mark") + 4;
        let rest = &readme[fence..];
        let close = if rest.starts_with("```") {
            fence // an empty block (before its first `write`)
        } else {
            fence + rest.find("\n```").expect("a closing fence") + 1
        };
        out.push((fence..close, ex));
        from = close;
    }
    out
}

/// `TOOL ARGS` of an output mark.
fn parse_mark(mark: &str) -> Option<Example> {
    let mut words = mark.split_whitespace();
    Some(Example {
        tool: words.next()?.to_string(),
        args: words.map(str::to_string).collect(),
    })
}

/// A fresh folder with the default run as `run.mcap`, and the repository's scenarios and
/// test data where the README's paths expect them.
fn workdir() -> PathBuf {
    let dir = tmp("readme-examples");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(default_log(), dir.join("run.mcap")).unwrap();
    for d in ["scenarios", "tests"] {
        std::os::unix::fs::symlink(repo().join(d).canonicalize().unwrap(), dir.join(d)).unwrap();
    }
    dir
}

fn run_in(dir: &Path, ex: &Example) -> Output {
    let exe = exe(&ex.tool).unwrap_or_else(|| {
        panic!(
            "an example runs `{}`, which lfd-tools does not build",
            ex.tool
        )
    });
    run_exe(exe, dir, &ex.args)
}

#[test]
fn every_readme_example_runs_on_the_default_run() {
    let files = files();
    let text_of = |f: &str| files.iter().find(|(g, _)| *g == f).map(|(_, t)| t.as_str());
    let examples: Vec<Example> = SECTIONS
        .iter()
        .flat_map(|(f, h)| commands(section(f, text_of(f).unwrap(), h)))
        .collect();
    assert!(
        examples.len() >= 10,
        "the example sections hold only {} commands: {examples:?}",
        examples.len()
    );
    let blocks: usize = files.iter().map(|(_, t)| output_blocks(t).len()).sum();
    assert!(
        blocks >= 3,
        "the example files show only {blocks} marked output blocks"
    );
    let dir = workdir();
    let mut failures = Vec::new();
    let mut outputs: Vec<(Example, String)> = Vec::new();
    for ex in &examples {
        let o = run_in(&dir, ex);
        let (stdout, stderr) = text(&o);
        if o.status.code() != Some(0) {
            failures.push(format!(
                "`{}` exited {:?}:\n{stderr}",
                ex.text(),
                o.status.code()
            ));
        }
        outputs.push((ex.clone(), stdout));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    for (f, text) in &files {
        check_outputs(&repo().join(f), text, &examples, &outputs);
    }
}

/// Every marked output block equals what its command printed.
fn check_outputs(path: &Path, readme: &str, examples: &[Example], outputs: &[(Example, String)]) {
    let blocks = output_blocks(readme);
    let write = std::env::var("LFD_README_EXAMPLES").as_deref() == Ok("write");
    let mut new = readme.to_string();
    let mut failures = Vec::new();
    // Replace from the end so the earlier ranges stay valid.
    for (range, ex) in blocks.iter().rev() {
        assert!(
            examples.contains(ex),
            "{} shows the output of `{}`, which none of the example blocks runs",
            path.display(),
            ex.text()
        );
        let printed = &outputs.iter().find(|(e, _)| e == ex).unwrap().1;
        let shown = &readme[range.clone()];
        if shown != printed.as_str() {
            if write {
                new.replace_range(range.clone(), printed);
            } else {
                let first = first_differing_lines(shown, printed)
                    .map_or("(one has more lines)".to_string(), |(a, b)| {
                        format!("shown: {a}\nprinted: {b}")
                    });
                failures.push(format!("`{}`: {first}", ex.text()));
            }
        }
    }
    if write {
        std::fs::write(path, new).unwrap();
        return;
    }
    assert!(
        failures.is_empty(),
        "{}: output blocks differ from what the commands print; rewrite them with \
         `LFD_README_EXAMPLES=write cargo test -p lfd-tools --test cli readme` and read the \
         diff:\n{}",
        path.display(),
        failures.join("\n")
    );
}

#[test]
fn the_readme_parser_reads_commands_and_marks() {
    let ex = parse_command(
        "cargo run --release -p lfd-tools --bin replay -- run.mcap --until PIK 2   # a note",
    )
    .unwrap();
    assert_eq!(ex.tool, "replay");
    assert_eq!(ex.args, ["run.mcap", "--until", "PIK", "2"]);
    assert!(parse_command("cargo test --workspace").is_none());
    let text = "x\n<!-- output of: analyze run.mcap -->\n```\nline 1\nline 2\n```\n";
    let blocks = output_blocks(text);
    assert_eq!(blocks.len(), 1);
    assert_eq!(&text[blocks[0].0.clone()], "line 1\nline 2\n");
    assert_eq!(blocks[0].1.args, ["run.mcap"]);
    let empty = "<!-- output of: analyze run.mcap -->\n```\n```\n\n```sh\nx\n```\n";
    let blocks = output_blocks(empty);
    assert_eq!(blocks[0].0.len(), 0, "an empty block stays empty");
}
