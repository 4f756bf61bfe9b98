#!/usr/bin/env bash
# The benchmark report of issues 3, 7, 13 and 18 in one go: builds the release tools, measures
# the real-time factor of `simulate` with full logging on two scenarios (of the whole run, and of
# the physics time only; best of 3) beside the raw MCAP write of the same log's messages (the
# writer's limit, `cargo run -p lfd-log --example raw_write`), the log's bytes per simulated
# second by channel (tools/bench/bytes.py), the peak resident memory of `simulate`, `replay
# --until end` and `seeds --threads 2` (/usr/bin/time -v), `replay --until` latency at the
# start, middle and end of a short and a ~10x longer log, the replay-vs-raw-read and seek
# benchmarks of lfd-log, the dynamics/world benchmarks of lfd-sim, and Pinocchio's ABA beside
# ours (tools/bench/pinocchio_aba.py in the interop venv), and writes the numbers (with the
# machine's load at each) in the layout of BENCHMARKS.md's "Measured" section (default:
# tools/bench/last-run.md; pass an output path to choose). Every number BENCHMARKS.md and the
# README's Speed section state as measured is one this script prints.
#
# Usage: tools/bench/report.sh [--simulate-only] [OUT.md]   (run from anywhere; CARGO_TARGET_DIR
# is honoured). --simulate-only stops after the simulate, raw-write, bytes and memory sections
# (the criterion benches need their own build of every dependency; the output says it stopped).
# Wall-clock numbers on a shared 2-core machine are noisy: every figure is printed with the
# 1-minute load average measured next to it, and each ratio is taken against a reference
# measured in the same run (or a published one, named as such).
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$ROOT"
ONLY_SIMULATE=0
if [ "${1:-}" = "--simulate-only" ]; then ONLY_SIMULATE=1; shift; fi
OUT="${1:-$ROOT/tools/bench/last-run.md}"
TARGET="${CARGO_TARGET_DIR:-$ROOT/target}"
TMP="$(mktemp -d /tmp/lfd-bench.XXXXXX)"
trap 'rm -rf "$TMP"' EXIT
load() { cut -d' ' -f1 /proc/loadavg; }
now_ns() { date +%s%N; }

cargo build --release --locked -p lfd-tools --bin simulate --bin replay --bin robot --bin seeds >&2
cargo build --release --locked -p lfd-log --example raw_write >&2
SIM="$TARGET/release/simulate"
REPLAY="$TARGET/release/replay"
SEEDS="$TARGET/release/seeds"
ROBOT="$TARGET/release/robot"
RAW_WRITE="$TARGET/release/examples/raw_write"
# The interop venv of the tests (the same place, so it is made once): Pinocchio for the ABA row,
# the official MCAP reader for the bytes by channel.
VENV="${LFD_INTEROP_VENV:-$TARGET/tmp/interop-venv}"
bash tools/interop/venv.sh "$VENV" >&2

{
echo "## Measured by tools/bench/report.sh on $(date -u '+%Y-%m-%d %H:%M UTC')"
echo
echo "Machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //'); load average at the start $(cut -d' ' -f1-3 /proc/loadavg) (1, 5, 15 min)."
echo
echo "### simulate with full logging"
echo
echo "Two real-time factors, both over the same wall time (the whole \`simulate\` run, the best of 3):"
echo "**whole run** = all simulated time / wall, the demonstration phase included (it renders the"
echo "demonstrator's track and infers the policy; no physics runs in it); **physics only** = the"
echo "simulated time of the execution phase, counted as its world ticks (\`WorldStepped\` events) x"
echo "1 ms, / the same wall time. MuJoCo's published 150-200x (issue 7: this arm stepped at 5-7 us per"
echo "1 ms tick, no logging) is a physics-only figure, so it is set against the physics-only factor."
echo "CPU = user + system time of both threads of that run."
[ -n "${LFD_BENCH_BASELINE:-}" ] && echo "Rows \"(baseline)\": \`$LFD_BENCH_BASELINE\`, its runs alternating with this build's."
echo
echo "| scenario | simulated, whole run | of which physics | wall (best of 3) | CPU | real-time factor, whole run | real-time factor, physics only | physics only vs MuJoCo (150-200x, published) | target 250x (whole run / physics only) | log bytes | bytes per simulated s | load |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|"
} > "$OUT"

# Each scenario runs 3 times; the row is the run with the least wall time (this machine's wall
# clock varies by ±10% from run to run at the same load, and by far more under load; the
# fastest run is the least disturbed). With LFD_BENCH_BASELINE=PATH (another build's
# `simulate`, e.g. of the commit before a change) its runs alternate with this build's, and it
# gets rows of its own: the same-run comparison.
TIMEFORMAT='%R %U %S'
BUILDS="this"
[ -n "${LFD_BENCH_BASELINE:-}" ] && BUILDS="this baseline"
bin_of() { if [ "$1" = this ]; then echo "$SIM"; else echo "$LFD_BENCH_BASELINE"; fi; }
for sc in cucumber vegetables; do
  l=$(load)
  for i in 1 2 3; do
    for bu in $BUILDS; do
      # "log: PATH — N events, X MiB, S s simulated in W s (F× real time)". A fresh output
      # each time (tools/bench/vs_mujoco.sh says why).
      rm -f "$TMP/$sc.$bu.mcap"
      { time "$(bin_of $bu)" "scenarios/$sc.toml" -o "$TMP/$sc.$bu.mcap" | grep '^log:' > "$TMP/$sc.$bu.line$i"; } 2> "$TMP/$sc.$bu.time$i"
    done
  done
  cp "$TMP/$sc.this.mcap" "$TMP/$sc.mcap"
  # The physics time: one WorldStepped event per 1 ms world tick (every run gives the same log).
  ticks=$("$REPLAY" "$TMP/$sc.mcap" --events | grep -c ' /world/step ' || true)
  for bu in $BUILDS; do
    i=$(for i in 1 2 3; do
      echo "$(sed -E 's/.* s simulated in ([0-9.]+) s.*/\1/' "$TMP/$sc.$bu.line$i") $i"
    done | sort -n | head -1 | cut -d' ' -f2)
    line=$(cat "$TMP/$sc.$bu.line$i")
    cpu_s=$(tail -1 "$TMP/$sc.$bu.time$i" | awk '{ printf "%.2f", $2 + $3 }')
    sim_s=$(echo "$line" | sed -E 's/.* ([0-9.]+) s simulated in ([0-9.]+) s.*/\1/')
    wall_s=$(echo "$line" | sed -E 's/.* ([0-9.]+) s simulated in ([0-9.]+) s.*/\2/')
    bytes=$(stat -c %s "$TMP/$sc.$bu.mcap")
    [ "$bu" = this ] && echo "$line" | grep -o '[0-9]* events' | grep -o '^[0-9]*' > "$TMP/$sc.events"
    name="$sc"; [ "$bu" = baseline ] && name="$sc (baseline)"
    awk -v sc="$name" -v s="$sim_s" -v p="$ticks" -v w="$wall_s" -v c="$cpu_s" -v b="$bytes" -v l="$l" 'BEGIN {
      p = p / 1000; f = s / w; fp = p / w;
      printf "| %s | %.1f s | %.1f s (%d%%) | %.3f s | %.2f s | %.0fx | %.0fx | %.2f-%.2f | %s / %s | %.1f MiB | %.0f kB/s | %s |\n",
        sc, s, p, 100 * p / s, w, c, f, fp, fp / 200, fp / 150, (f >= 250 ? "met" : "missed"),
        (fp >= 250 ? "met" : "missed"), b / 1048576, b / s / 1000, l }' >> "$OUT"
  done
  "$RAW_WRITE" "$TMP/$sc.mcap" 3 > "$TMP/$sc.raw"
  echo "$sc (load $(load)): $(tr '\n' ';' < "$TMP/$sc.raw" | sed 's/;$//; s/;/; /g')" >> "$TMP/raw.md"
done
{
echo
echo "The writer's limit: the same log's messages written again through the MCAP writer alone (one"
echo "thread, into memory, chunks closed where the log closed them; no simulation, no event"
echo "encoding), best of 3 (\`cargo run --release -p lfd-log --example raw_write -- LOG 3\`):"
echo
sed 's/^/- /' "$TMP/raw.md"
echo
echo "### Bytes by channel (tools/bench/bytes.py, the official \`mcap\` reader)"
echo
"$VENV/bin/python" tools/bench/bytes.py "$TMP/cucumber.mcap" "$TMP/vegetables.mcap"
if [ -n "${LFD_BENCH_BASELINE:-}" ]; then
  echo "The baseline's logs (\`$LFD_BENCH_BASELINE\`):"
  echo
  "$VENV/bin/python" tools/bench/bytes.py "$TMP/cucumber.baseline.mcap" "$TMP/vegetables.baseline.mcap"
fi
echo "### Peak resident memory (\`/usr/bin/time -v\`)"
echo
echo "| command | cucumber | vegetables | vegetables / cucumber |"
echo "|---|---|---|---|"
} >> "$OUT"
rss_kb() { /usr/bin/time -v "$@" 2>&1 >/dev/null | sed -n 's/.*Maximum resident set size (kbytes): //p'; }
for what in simulate replay seeds; do
  row=""
  for sc in cucumber vegetables; do
    case $what in
      simulate) kb=$(rss_kb "$SIM" "scenarios/$sc.toml" -o "$TMP/rss.mcap") ;;
      replay) kb=$(rss_kb "$REPLAY" "$TMP/$sc.mcap" --until end) ;;
      seeds) kb=$(rss_kb "$SEEDS" "scenarios/$sc.toml" --seeds 4 --methods paper --threads 2) ;;
    esac
    row="$row $kb"
  done
  set -- $row
  case $what in
    simulate) name="\`simulate SCENARIO -o run.mcap\`" ;;
    replay) name="\`replay run.mcap --until end\`" ;;
    seeds) name="\`seeds SCENARIO --seeds 4 --methods paper --threads 2\`" ;;
  esac
  awk -v n="$name" -v a="$1" -v b="$2" 'BEGIN { printf "| %s | %.1f MiB | %.1f MiB | %.2f |\n", n, a / 1024, b / 1024, b / a }' >> "$OUT"
done
echo "" >> "$OUT"
echo "(load $(load))" >> "$OUT"
if [ "$ONLY_SIMULATE" = 1 ]; then
  printf '\n(run with --simulate-only: the replay, lfd-log, lfd-sim and Pinocchio sections were not run)\n' >> "$OUT"
  echo "wrote $OUT" >&2
  exit 0
fi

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

# Criterion's output as "| name | median |" rows (the middle of its [low median high] triple);
# the target column names the issue a row is held against.
criterion_rows() {
  awk '
    { if ($0 !~ /time:/ && $0 ~ /^[a-zA-Z]/ && $0 !~ /^(Benchmarking|Found|Gnuplot|change|Performance|No change|Change within|Warning|WARNING|cpu:|logs:|interleaved)/) name = $0 }
    (/^ *time: / || / time: +\[/) && !/%/ { line = $0; sub(/^.*time: */, "", line);
      if (match($0, /^[^ ].* time:/)) { name = $0; sub(/ *time:.*/, "", name) }
      split(line, t, " "); sub(/^\[/, "", t[1]);
      tgt = "";
      if (name ~ /^aba \((warm|cold)/) tgt = "<= 1.5 us (issue 3)";
      if (name ~ /world tick \(engaged/) tgt = "<= 3 us (issue 3)";
      if (name ~ /fold_all_reduce|raw_indexed_reader/) tgt = "replay >= 70% of the raw read (issue 7: the interleaved ratio above)";
      printf "| %s | %s %s | %s |\n", name, t[3], t[4], tgt }'
}

# lfd-log: replay throughput against a raw IndexedReader read of the same bytes, and seek in a
# short and a 10x longer log (synthetic logs). The bench's interleaved lines are the ratios
# (both seek variants: to the last attempt's marker, and 1000 events past a snapshot).
cargo bench --locked -p lfd-log --bench replay -- --quick > "$TMP/log-bench.txt" 2>&1 || { cat "$TMP/log-bench.txt" >&2; exit 1; }
{
echo
echo "### lfd-log replay bench (\`cargo bench -p lfd-log --bench replay -- --quick\`), load $(load)"
echo
echo "Interleaved (the two sides of each ratio alternate 31 times in one loop):"
echo
echo '```'
grep -E '^(logs:|interleaved|  /)' "$TMP/log-bench.txt" || true
echo '```'
echo
echo "| benchmark (criterion, --quick) | median time | target |"
echo "|---|---|---|"
criterion_rows < "$TMP/log-bench.txt"
} >> "$OUT"

# Pinocchio's ABA through its Python binding, in thread CPU time, just before our dynamics bench
# prints its own ABA in the same clock (the `cpu:` line): the side by side of issue 3.
"$VENV/bin/python" tools/bench/pinocchio_aba.py --robot "$ROBOT" --json "$TMP/pin.json" > "$TMP/pin.md"
pin_load=$(load)

# lfd-sim: RNEA / ABA / CRBA per call, and one world tick.
cargo bench --locked -p lfd-sim --bench dynamics > "$TMP/dynamics.txt" 2>&1 || { cat "$TMP/dynamics.txt" >&2; exit 1; }
dyn_load=$(load)
cargo bench --locked -p lfd-sim --bench world > "$TMP/world.txt" 2>&1 || { cat "$TMP/world.txt" >&2; exit 1; }
{
echo
echo "### lfd-sim dynamics and world tick (criterion medians, wall clock), load $dyn_load (dynamics), $(load) (world)"
echo
echo "ABA warm = the joint sines memoised, as \`simulate\` calls it (the controller has just evaluated the"
echo "same configuration); cold = three configurations cycled, so the two-slot memo misses on every call."
echo
echo "| benchmark | time per call | target |"
echo "|---|---|---|"
criterion_rows < "$TMP/dynamics.txt"
criterion_rows < "$TMP/world.txt"
echo
echo "### ABA beside Pinocchio (thread CPU time, the same state and arm with the world's hand), load $pin_load"
echo
cat "$TMP/pin.md"
echo
grep '^cpu:' "$TMP/dynamics.txt" | sed 's/^cpu: /ours (`cargo bench -p lfd-sim --bench dynamics`, its `cpu:` line): /'
echo
warm=$(grep '^cpu:' "$TMP/dynamics.txt" | sed -E 's/.*aba warm ([0-9.]+) us.*/\1/')
cold=$(grep '^cpu:' "$TMP/dynamics.txt" | sed -E 's/.*aba cold ([0-9.]+) us.*/\1/')
python3 - "$TMP/pin.json" "$warm" "$cold" <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))
warm, cold = float(sys.argv[2]), float(sys.argv[3])
print("| ours | µs per call (CPU) | / Pinocchio's pin.aba (faster convention, binding included) | / Pinocchio's C++ ABA (estimate: binding subtracted) | target 1.5 us (issue 3) |")
print("|---|---|---|---|---|")
for name, v in (("ABA warm (as in simulate)", warm), ("ABA cold (sines computed)", cold)):
    print(f"| {name} | {v:.3f} | {v / p['aba_best_us']:.2f} | {v / p['aba_cpp_estimate_us']:.2f} | "
          f"{'met' if v <= 1.5 else 'missed'} |")
PY
} >> "$OUT"
echo >> "$OUT"
echo "wrote $OUT" >&2
