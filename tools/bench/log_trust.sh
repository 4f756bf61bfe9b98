#!/usr/bin/env bash
# Issue 25's measurements (BENCHMARKS.md), in one run. What checking every chunk's CRC costs a
# replay: builds the release tools and the crc_cost example, simulates the default run
# (scenarios/cucumber.toml) into a
# temporary log, and prints, in one run on the same bytes, the raw indexed read (no CRC), the
# CRC32 of every chunk, and the replay (fold_all: read + CRC + decode + reduce), with the CRC's
# share of the replay and the replay's speed against the raw read. Then the bit-flip sweep
# (tools/bench/bitflip.py) on the golden logs: the count of silent results must be 0. Then what
# compressing the same log's chunks would give (the chunk_compression example: LZ4 and zstd,
# chunk by chunk, sizes deterministic), the measurement before schema version 4.
#
# With LFD_BENCH_BASELINE=DIR (another build's release binaries, e.g. the commit before the CRC
# checks), `analyze --json` of the same log by both builds, alternating, median of ROUNDS: the
# end-to-end cost of the checks in the tool that folds every chunk.
#
# Usage: tools/bench/log_trust.sh [ROUNDS]   (run from anywhere; CARGO_TARGET_DIR is honoured)
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$ROOT"
TARGET="${CARGO_TARGET_DIR:-$ROOT/target}"
TMP="$(mktemp -d /tmp/lfd-crc.XXXXXX)"
trap 'rm -rf "$TMP"' EXIT
cargo build --release --locked -p lfd-tools --bin simulate --bin replay --bin analyze --bin export >&2
cargo build --release --locked -p lfd-log --example crc_cost --example chunk_compression >&2
echo "## Issue 25, measured by tools/bench/log_trust.sh on $(date -u '+%Y-%m-%d %H:%M UTC') (load $(cut -d' ' -f1-3 /proc/loadavg))"
echo
"$TARGET/release/simulate" scenarios/cucumber.toml -o "$TMP/run.mcap" | grep '^log:' || true
"$TARGET/release/examples/crc_cost" "$TMP/run.mcap" "${1:-7}"
if [ -n "${LFD_BENCH_BASELINE:-}" ]; then
  now_ns() { date +%s%N; }
  : > "$TMP/this"; : > "$TMP/base"
  for _ in $(seq "${1:-7}"); do
    for b in this base; do
      bin="$TARGET/release/analyze"; [ "$b" = base ] && bin="$LFD_BENCH_BASELINE/analyze"
      t0=$(now_ns); "$bin" "$TMP/run.mcap" --json > /dev/null; t1=$(now_ns)
      echo $(( (t1 - t0) / 1000000 )) >> "$TMP/$b"
    done
  done
  med() { sort -n "$1" | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
  echo "analyze --json of the same log, alternating, median of ${1:-7}: this build $(med "$TMP/this") ms, baseline ($LFD_BENCH_BASELINE) $(med "$TMP/base") ms"
fi
echo
echo "### 200 single-bit flips per log through replay --events --json, analyze --json, export --jsonl"
echo
python3 tools/bench/bitflip.py "$TARGET/release" golden/logs/v*-cucumber_short.mcap
if [ -n "${LFD_BENCH_BASELINE:-}" ]; then
  echo
  echo "The same sweep with the baseline build ($LFD_BENCH_BASELINE; it exits 1 when any flip is silent):"
  echo
  python3 tools/bench/bitflip.py "$LFD_BENCH_BASELINE" golden/logs/v3-cucumber_short.mcap || true
fi
echo
echo "### Chunk compression of the same log (chunk by chunk, one thread)"
echo
"$TARGET/release/examples/chunk_compression" "$TMP/run.mcap" 3
