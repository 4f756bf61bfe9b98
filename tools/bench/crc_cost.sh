#!/usr/bin/env bash
# What checking every chunk's CRC costs a replay (issue 25, BENCHMARKS.md): builds the release
# tools and the crc_cost example, simulates the default run (scenarios/cucumber.toml) into a
# temporary log, and prints, in one run on the same bytes, the raw indexed read (no CRC), the
# CRC32 of every chunk, and the replay (fold_all: read + CRC + decode + reduce), with the CRC's
# share of the replay and the replay's speed against the raw read. Then the bit-flip sweep
# (tools/bench/bitflip.py) on the golden logs: the count of silent results must be 0.
#
# Usage: tools/bench/crc_cost.sh [ROUNDS]   (run from anywhere; CARGO_TARGET_DIR is honoured)
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$ROOT"
TARGET="${CARGO_TARGET_DIR:-$ROOT/target}"
TMP="$(mktemp -d /tmp/lfd-crc.XXXXXX)"
trap 'rm -rf "$TMP"' EXIT
cargo build --release --locked -p lfd-tools --bin simulate --bin replay --bin analyze --bin export >&2
cargo build --release --locked -p lfd-log --example crc_cost >&2
echo "## CRC cost, measured by tools/bench/crc_cost.sh on $(date -u '+%Y-%m-%d %H:%M UTC') (load $(cut -d' ' -f1-3 /proc/loadavg))"
echo
"$TARGET/release/simulate" scenarios/cucumber.toml -o "$TMP/run.mcap" | grep '^log:' || true
"$TARGET/release/examples/crc_cost" "$TMP/run.mcap" "${1:-7}"
echo
echo "### 200 single-bit flips per log through replay --events --json, analyze --json, export --jsonl"
echo
python3 tools/bench/bitflip.py "$TARGET/release" golden/logs/v*-cucumber_short.mcap
