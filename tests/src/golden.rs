//! Golden regression: for every scenario, the reduced state at every marker and a digest of the log's events, as insta snapshots in `golden/`.
