#!/usr/bin/env bash
# What finishing a log costs on this machine's disk (issue 26): one `simulate` run under
# `strace -f -T`, writing a fresh output, then the same run again replacing that output. Prints
# the time of the log's last fsync, of the rename into place, and how many fdatasync calls the
# background syncer made during the run (engine/log/src/syncer.rs). Needs strace.
#
# Usage: tools/bench/fsync_cost.sh [SIMULATE_BINARY] [SCENARIO]
#   (default target/release/simulate, scenarios/cucumber.toml)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
cd "$here/../.."
BIN="${1:-target/release/simulate}"
SC="${2:-scenarios/cucumber.toml}"
command -v strace >/dev/null || { echo "fsync_cost.sh: strace is not installed (apt-get install strace)" >&2; exit 1; }
TMP="$(mktemp -d /tmp/lfd-fsync.XXXXXX)"
trap 'rm -rf "$TMP"' EXIT
# run LABEL: one traced run into $TMP/run.mcap; prints the three figures.
run() {
  strace -f -T -e trace=fsync,fdatasync,rename -o "$TMP/trace" "$BIN" -q "$SC" -o "$TMP/run.mcap"
  # The log's fsync is the last one before the rename; the folder's comes after it.
  awk -v label="$1" '
    /fdatasync\(/ { background++ }
    /fsync\(/ && !renamed { last = $NF }
    /rename\(/ { renamed = 1; rename = $NF }
    END {
      gsub(/[<>]/, "", last); gsub(/[<>]/, "", rename)
      printf "%s: the log'"'"'s final fsync %.1f ms, the rename into place %.2f ms, %d background fdatasync calls\n", label, last * 1000, rename * 1000, background
    }' "$TMP/trace"
}
echo "$BIN $SC:"
run "  a fresh output"
run "  replacing the last output"
