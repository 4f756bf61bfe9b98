//! `analyze --html` in a real browser (issue 19): the default run's page is rendered by headless
//! Chromium (Debian's `chromium`, which `.ci/run` installs), and a check injected into a copy
//! of the page reports what the browser built: every figure drawn at a real size with its text,
//! the tables and their rows, and no script error or console message (the page itself has no
//! script, so any console line from it is a fault). One screenshot of the page as it is is kept
//! under `target/tmp/` as a CI artifact, not as a golden.
//!
//! Where no Chromium is installed the test says so on the terminal (past the test harness's
//! capture) and passes: a machine without a browser cannot run it. Under CI
//! (`LFD_REQUIRE_CHROMIUM=1`, which `.ci/run` exports) a missing Chromium fails it instead.
//!
//! Why the `chromium` command line and not a CDP client: `--dump-dom` gives the DOM after the
//! page's scripts ran, which is all the check needs, with no extra crate or Python package.

use std::io::Write as _;

use super::*;

/// The check appended to a copy of the page: errors are caught from the start of `<head>`,
/// and the result is written into the DOM as JSON in `<pre id="lfd-check">`.
const CATCH: &str = "<script>window.__lfdErrors=[];\
window.addEventListener('error',e=>__lfdErrors.push('error: '+e.message));\
for(const k of ['error','warn']){const f=console[k];console[k]=(...a)=>{__lfdErrors.push(k+': '+a.join(' '));f.apply(console,a);};}\
</script>";
const CHECK: &str = "<script>(()=>{\
const figs=[...document.querySelectorAll('figure')];\
const drawn=figs.filter(f=>{const s=f.querySelector('svg');if(!s)return false;\
const r=s.getBoundingClientRect();return r.width>=300&&r.height>=200&&s.querySelectorAll('text').length>0&&s.querySelectorAll('path,polyline,line,rect,circle').length>0;});\
const pre=document.createElement('pre');pre.id='lfd-check';\
pre.textContent=JSON.stringify({figures:figs.length,drawn:drawn.length,\
tables:document.querySelectorAll('table').length,rows:document.querySelectorAll('table tr').length,\
errors:window.__lfdErrors});document.body.appendChild(pre);})();</script>";

/// Set to `1` (as `.ci/run` does), a missing Chromium fails the test instead of skipping it.
const REQUIRE_CHROMIUM: &str = "LFD_REQUIRE_CHROMIUM";

fn chromium_required() -> bool {
    std::env::var_os(REQUIRE_CHROMIUM).is_some_and(|v| v == "1")
}

fn chromium() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .flat_map(|name| std::env::split_paths(&path).map(move |d| d.join(name)))
        .find(|p| p.is_file())
}

/// Runs headless Chromium on `url` with `args`; (stdout, stderr).
fn browse(exe: &Path, profile: &Path, args: &[&str], url: &str) -> (String, String) {
    let o = Command::new("timeout")
        .arg("120")
        .arg(exe)
        .args([
            "--headless",
            "--no-sandbox", // CI runs as root
            "--disable-gpu",
            "--no-first-run",
            "--enable-logging=stderr",
            "--v=0",
            "--window-size=1280,2400",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(args)
        .arg(url)
        .output()
        .expect("run chromium");
    let (stdout, stderr) = text(&o);
    assert!(
        o.status.success(),
        "chromium failed ({:?}):\n{stderr}",
        o.status.code()
    );
    (stdout, stderr)
}

#[test]
fn the_html_report_renders_in_headless_chromium() {
    let Some(exe) = chromium() else {
        // CI installs Chromium and sets this: there a missing browser is a failure, not a skip.
        assert!(
            !chromium_required(),
            "no chromium on PATH, and {REQUIRE_CHROMIUM}=1 says this machine must run the \
             browser test (apt-get install chromium)"
        );
        // Past the harness's capture, so a person running `cargo test` sees it.
        let _ = writeln!(
            std::io::stderr(),
            "the_html_report_renders_in_headless_chromium: SKIPPED, no chromium on PATH \
             (apt-get install chromium; .ci/run installs it)"
        );
        return;
    };
    let dir = tmp("report-browser");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let page = dir.join("run.html");
    let o = bin(
        "analyze",
        &[
            default_log().to_str().unwrap(),
            "--html",
            page.to_str().unwrap(),
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o).1);
    let html = std::fs::read_to_string(&page).unwrap();
    let figures = html.matches("<figure").count();
    assert!(figures >= 5, "the page holds {figures} figures");

    let checked = dir.join("checked.html");
    let with_check = html
        .replacen("<head>", &format!("<head>\n{CATCH}"), 1)
        .replacen("</body>", &format!("{CHECK}\n</body>"), 1);
    std::fs::write(&checked, with_check).unwrap();
    let url = format!("file://{}", checked.display());
    let (dom, stderr) = browse(&exe, &dir.join("profile"), &["--dump-dom"], &url);
    let json = dom
        .split("<pre id=\"lfd-check\">")
        .nth(1)
        .and_then(|s| s.split("</pre>").next())
        .unwrap_or_else(|| panic!("the check did not run; chromium said:\n{stderr}"));
    let got: serde_json::Value = serde_json::from_str(&json.replace("&quot;", "\"")).unwrap();
    assert_eq!(got["figures"], figures, "{got}");
    assert_eq!(got["drawn"], figures, "a figure is not drawn: {got}");
    assert!(got["tables"].as_u64() >= Some(2), "{got}");
    assert!(got["rows"].as_u64() >= Some(4), "{got}");
    assert_eq!(got["errors"], serde_json::json!([]), "{got}");
    let console: Vec<&str> = stderr
        .lines()
        .filter(|l| l.contains(":CONSOLE") && l.contains("checked.html"))
        .collect();
    assert!(
        console.is_empty(),
        "console messages:\n{}",
        console.join("\n")
    );

    // The page as a person sees it, kept for CI (not compared with anything).
    let shot = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("report-screenshot.png");
    let _ = std::fs::remove_file(&shot);
    let url = format!("file://{}", page.display());
    browse(
        &exe,
        &dir.join("profile"),
        &[&format!("--screenshot={}", shot.display())],
        &url,
    );
    let png = std::fs::read(&shot).expect("the screenshot");
    assert!(
        png.starts_with(b"\x89PNG") && png.len() > 20_000,
        "{} bytes",
        png.len()
    );
}
