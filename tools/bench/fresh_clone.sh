#!/usr/bin/env bash
# The README's two commands on a fresh clone (issue 29): clones this checkout's HEAD into a
# temporary folder with an empty target directory, then times, one after the other,
#   1. the main command: cargo run --locked --release -p lfd-tools --bin simulate
#   2. the test command: cargo test --workspace --locked
# and prints both wall times with the load average before each. The cargo registry cache of
# this machine is used (a fresh clone, not a fresh machine: nothing is downloaded twice). The
# temporary folder is deleted at the end.
#
# Usage: tools/bench/fresh_clone.sh   (run on a quiet machine; it takes as long as it measures)
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
TMP="$(mktemp -d /tmp/lfd-fresh.XXXXXX)"
trap 'rm -rf "$TMP"' EXIT
git clone -q --no-hardlinks "$ROOT" "$TMP/lfd"
cd "$TMP/lfd"
unset CARGO_TARGET_DIR
load() { cut -d' ' -f1-3 /proc/loadavg; }
echo "## The README's two commands on a fresh clone of $(git rev-parse --short HEAD), $(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) cores"
echo
t0=$SECONDS; l0=$(load)
cargo run --locked --release -p lfd-tools --bin simulate > "$TMP/simulate.out" 2> "$TMP/simulate.err"
main_s=$((SECONDS - t0))
t1=$SECONDS; l1=$(load)
INSTA_UPDATE=no cargo test --workspace --locked > "$TMP/test.out" 2> "$TMP/test.err"
test_s=$((SECONDS - t1))
echo "| command | wall time | load before |"
echo "|---|---:|---|"
printf '| `cargo run --release -p lfd-tools --bin simulate` | %d min %02d s | %s |\n' $((main_s / 60)) $((main_s % 60)) "$l0"
printf '| `cargo test --workspace --locked` | %d min %02d s | %s |\n' $((test_s / 60)) $((test_s % 60)) "$l1"
echo
grep '^result:' "$TMP/simulate.out" || true
grep -c '^test result: ok' "$TMP/test.out" | sed 's/^/test binaries passed: /'
