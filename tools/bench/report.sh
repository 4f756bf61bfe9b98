#!/usr/bin/env bash
# The benchmark report of issue 7 in one go: builds the release tools, measures the real-time
# factor of `simulate` with full logging on two scenarios, the log's bytes per simulated second,
# `replay --until` latency at the start, middle and end of a short and a ~10x longer log, the
# replay-vs-raw-read and seek benchmarks of lfd-log, and the dynamics/world benchmarks of
# lfd-sim, and writes the numbers (with the machine's load at each) to BENCHMARKS.md's
# "Measured" section (default: tools/bench/last-run.md; pass an output path to choose).
#
# Usage: tools/bench/report.sh [OUT.md]      (run from anywhere; CARGO_TARGET_DIR is honoured)
# Wall-clock numbers on a shared 2-core machine are noisy: every figure is printed with the
# 1-minute load average measured next to it, and each ratio is taken against a reference
# measured in the same run (or a published one, named as such).
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$ROOT"
OUT="${1:-$ROOT/tools/bench/last-run.md}"
TARGET="${CARGO_TARGET_DIR:-$ROOT/target}"
TMP="$(mktemp -d /tmp/lfd-bench.XXXXXX)"
trap 'rm -rf "$TMP"' EXIT
load() { cut -d' ' -f1 /proc/loadavg; }
now_ns() { date +%s%N; }

cargo build --release --locked -p lfd-tools --bin simulate --bin replay >&2
SIM="$TARGET/release/simulate"
REPLAY="$TARGET/release/replay"

{
echo "## Measured by tools/bench/report.sh on $(date -u '+%Y-%m-%d %H:%M UTC')"
echo
echo "Machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //')."
echo
echo "### simulate with full logging"
echo
echo "| scenario (median of 5 runs) | simulated | wall | real-time factor | vs MuJoCo (150-200x, no logging; published, issue 7) | target 250x | log bytes | bytes per simulated s | load |"
echo "|---|---|---|---|---|---|---|---|---|"
} > "$OUT"

# Each scenario runs 5 times; the row is the run with the median real-time factor (this
# machine's wall clock varies by ±10% from run to run at the same load).
for sc in cucumber vegetables; do
  l=$(load)
  for i in 1 2 3 4 5; do
    # "log: PATH — N events, X MiB, S s simulated in W s (F× real time)"
    "$SIM" "scenarios/$sc.toml" -o "$TMP/$sc.mcap" | grep '^log:' > "$TMP/$sc.line$i"
  done
  line=$(for i in 1 2 3 4 5; do
    f=$(sed -E 's/.*\(([0-9.]+)× real time\).*/\1/' "$TMP/$sc.line$i")
    echo "$f $(cat "$TMP/$sc.line$i")"
  done | sort -n | sed -n 3p | cut -d' ' -f2-)
  sim_s=$(echo "$line" | sed -E 's/.* ([0-9.]+) s simulated in ([0-9.]+) s.*/\1/')
  wall_s=$(echo "$line" | sed -E 's/.* ([0-9.]+) s simulated in ([0-9.]+) s.*/\2/')
  factor=$(echo "$line" | sed -E 's/.*\(([0-9.]+)× real time\).*/\1/')
  bytes=$(stat -c %s "$TMP/$sc.mcap")
  echo "$line" | grep -o '[0-9]* events' | grep -o '^[0-9]*' > "$TMP/$sc.events"
  awk -v sc="$sc" -v s="$sim_s" -v w="$wall_s" -v f="$factor" -v b="$bytes" -v l="$l" 'BEGIN {
    printf "| %s | %.1f s | %.3f s | %.0fx | %.2f-%.2f | %s | %.1f MiB | %.0f kB/s | %s |\n",
      sc, s, w, f, f / 200, f / 150, (f >= 250 ? "met" : "missed"), b / 1048576, b / s / 1000, l }' >> "$OUT"
done

# replay --until latency: start, middle and end of the short log (cucumber) and the longer one
# (vegetables), each the median of 7 runs, next to a full replay of the same file.
median() { sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
time_cmd() { # prints ms
  local t0 t1; t0=$(now_ns); "$@" > /dev/null; t1=$(now_ns); echo $(( (t1 - t0) / 1000 )) | awk '{printf "%.2f\n", $1/1000}'; }
{
echo
echo "### replay --until (CLI, open + seek + fold + print; median of 7)"
echo
echo "| log | events | at 1% | at 50% | at 99% | end | 99% / 1% | load |"
echo "|---|---|---|---|---|---|---|---|"
} >> "$OUT"
for sc in cucumber vegetables; do
  f="$TMP/$sc.mcap"
  n=$(cat "$TMP/$sc.events")
  row="| $sc | $n"
  declare -a ms=()
  for frac in 1 50 99; do
    seq=$(( n * frac / 100 ))
    m=$(for _ in 1 2 3 4 5 6 7; do time_cmd "$REPLAY" "$f" --until seq "$seq"; done | median)
    ms+=("$m"); row="$row | $m ms"
  done
  m=$(for _ in 1 2 3 4 5 6 7; do time_cmd "$REPLAY" "$f"; done | median)
  row="$row | $m ms | $(awk -v a="${ms[2]}" -v b="${ms[0]}" 'BEGIN{printf "%.2f", a/b}') | $(load) |"
  echo "$row" >> "$OUT"
done

# lfd-log: replay throughput against a raw IndexedReader read of the same bytes, and seek in a
# short and a 10x longer log (synthetic logs; the bench prints its interleaved ratios).
{
echo
echo "### lfd-log replay bench (\`cargo bench -p lfd-log --bench replay -- --quick\`), load $(load)"
echo
echo '```'
cargo bench --locked -p lfd-log --bench replay -- --quick 2>&1 | grep -E '^(logs:|interleaved|  )' || true
echo '```'
} >> "$OUT"

# lfd-sim: RNEA / ABA / CRBA per call, and one world tick.
{
echo
echo "### lfd-sim dynamics and world tick (criterion medians), load $(load)"
echo
echo "| benchmark | time per call | target |"
echo "|---|---|---|"
} >> "$OUT"
for b in dynamics world; do
  cargo bench --locked -p lfd-sim --bench "$b" 2>&1 | awk '
    { if ($0 !~ /time:/ && $0 ~ /^[a-zA-Z]/ && $0 !~ /^(Benchmarking|Found|Gnuplot|change|Performance|No change)/) name = $0 }
    /time:/ { line = $0; sub(/^.*time: */, "", line);
      if (match($0, /^[^ ].* time:/)) { name = $0; sub(/ *time:.*/, "", name) }
      split(line, t, " ");
      tgt = ""; if (name == "aba" || name == "aba (sincos computed)") tgt = "<= 1.5 us (issue 3)"; if (name ~ /world tick \(engaged/) tgt = "<= 3 us (issue 3)";
      printf "| %s | %s %s | %s |\n", name, t[3], t[4], tgt }' >> "$OUT"
done
echo >> "$OUT"
echo "wrote $OUT" >&2
