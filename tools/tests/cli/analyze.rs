//! `analyze` on real logs: the attempt table, `--json`, `--attempt N`, plots and the HTML page.
