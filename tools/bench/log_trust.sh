#!/usr/bin/env bash
# Issue 25's measurements (BENCHMARKS.md), in one run:
# 1. the logs' sizes and simulate's speed: the default run (scenarios/cucumber.toml) and
#    scenarios/vegetables.toml, simulated by this build and, with LFD_BENCH_BASELINE=DIR (the
#    release binaries of another build, e.g. the last schema-version-3 commit), by that build
#    too, alternating, best of ROUNDS each, with the ratio of the real-time factors;
# 2. what checking every chunk's CRC costs a replay (the crc_cost example on the default log:
#    raw indexed read, CRC32 of every chunk, replay = fold_all), and the replay's speed against
#    the raw read;
# 3. whether the compact encoding of the 1 kHz channels still pays in zstd chunks (the
#    tick_encodings example), and, with a baseline, the baseline's own log compressed chunk by
#    chunk (the chunk_compression example: what compression alone would have given);
# 4. the bit-flip sweep (tools/bench/bitflip.py) on every golden log: the count of silent
#    results must be 0.
#
# Usage: tools/bench/log_trust.sh [ROUNDS]   (run from anywhere; CARGO_TARGET_DIR is honoured)
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$ROOT"
TARGET="${CARGO_TARGET_DIR:-$ROOT/target}"
ROUNDS="${1:-5}"
TMP="$(mktemp -d /tmp/lfd-logtrust.XXXXXX)"
trap 'rm -rf "$TMP"' EXIT
cargo build --release --locked -p lfd-tools --bin simulate --bin replay --bin analyze --bin export >&2
cargo build --release --locked -p lfd-log --example crc_cost --example chunk_compression --example tick_encodings >&2
BIN="$TARGET/release"
echo "## Issue 25, measured by tools/bench/log_trust.sh on $(date -u '+%Y-%m-%d %H:%M UTC') (load $(cut -d' ' -f1-3 /proc/loadavg))"
echo

# "SIMULATED_S FACTOR MIB" of one simulate run (from its `log:` line).
one_run() {
  "$1/simulate" "$2" -o "$3" | awk '/^log:/ { for (i = 1; i <= NF; i++) { if ($i == "MiB,") mib = $(i-1); if ($i == "simulated") sim = $(i-2); if ($i ~ /×$/) f = $i } } END { sub(/\(/, "", f); sub(/×/, "", f); print sim, f, mib }'
}

echo "### Log size and simulate's real-time factor (writing to $TMP), best of $ROUNDS, alternating"
echo
echo "| scenario | build | log MiB | kB per simulated s | best real-time factor |"
echo "|---|---|---:|---:|---:|"
for scenario in scenarios/cucumber.toml scenarios/vegetables.toml; do
  builds="this"
  [ -n "${LFD_BENCH_BASELINE:-}" ] && builds="this base"
  declare -A best=() mib=()
  for _ in $(seq "$ROUNDS"); do
    for b in $builds; do
      dir="$BIN"; [ "$b" = base ] && dir="$LFD_BENCH_BASELINE"
      read -r sim_s factor size < <(one_run "$dir" "$scenario" "$TMP/$b.mcap")
      mib[$b]=$size
      if [ -z "${best[$b]:-}" ] || awk -v a="$factor" -v b="${best[$b]}" 'BEGIN { exit !(a > b) }'; then best[$b]=$factor; fi
    done
  done
  for b in $builds; do
    per_s=$(awk -v m="${mib[$b]}" -v s="$sim_s" 'BEGIN { printf "%.0f", m * 1048.576 / s }')
    echo "| $scenario | $b | ${mib[$b]} | $per_s | ${best[$b]}× |"
  done
  if [ -n "${LFD_BENCH_BASELINE:-}" ]; then
    echo "| $scenario | this / base | $(awk -v a="${mib[this]}" -v b="${mib[base]}" 'BEGIN { printf "%.3f", a / b }') | | $(awk -v a="${best[this]}" -v b="${best[base]}" 'BEGIN { printf "%.3f", a / b }') |"
  fi
  if [ "$scenario" = scenarios/cucumber.toml ]; then
    cp "$TMP/this.mcap" "$TMP/default.mcap"
    [ -n "${LFD_BENCH_BASELINE:-}" ] && cp "$TMP/base.mcap" "$TMP/default-base.mcap"
  fi
  unset best mib
done
echo
echo "### Replay against the raw read, and the CRC's cost (the default run's log)"
echo
"$BIN/examples/crc_cost" "$TMP/default.mcap" 7
echo
echo "### The compact encoding in zstd chunks (the default run's log)"
echo
"$BIN/examples/tick_encodings" "$TMP/default.mcap"
if [ -n "${LFD_BENCH_BASELINE:-}" ]; then
  echo
  echo "The baseline's own log of the same run, its chunks compressed one by one (compression alone):"
  echo
  "$BIN/examples/chunk_compression" "$TMP/default-base.mcap" 1 || true
fi
echo
echo "### 200 single-bit flips per golden log through replay --events --json, analyze --json, export --jsonl"
echo
python3 tools/bench/bitflip.py "$BIN" golden/logs/v*-cucumber_short.mcap
