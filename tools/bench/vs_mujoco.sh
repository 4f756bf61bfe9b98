#!/usr/bin/env bash
# Issue 26's headline ratio: `simulate` on a scenario, the whole run with full logging to disk
# (best of 3), against MuJoCo's bare `mj_step` of the same arm (scenarios/robots/
# baxter_right_arm.urdf at 1 kHz, tools/bench/mujoco_step.py) over the same simulated time,
# the two alternating in the same minutes. Prints each real-time factor, their ratio, and the
# load average. Creates the pinned venv target/mujoco-venv on first use
# (tools/bench/mujoco-requirements.txt).
#
# Usage: tools/bench/vs_mujoco.sh [SCENARIO ...]   (default scenarios/cucumber.toml
#   scenarios/vegetables.toml; needs the release build: cargo build --release -p lfd-tools)
# With LFD_BENCH_BASELINE=<another build's simulate>, each round also runs that build (this,
# baseline, MuJoCo, in turn), and a line per scenario gives this build's time against it.
# LFD_BENCH_RUNS=N takes the best of N rounds instead of 3 (this VM's speed drifts within
# seconds: more rounds make the ratios steadier).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
cd "$here/../.."
. tools/pinned_venv.sh
venv="${LFD_MUJOCO_VENV:-$PWD/target/mujoco-venv}"
pinned_venv "$venv" tools/bench/mujoco-requirements.txt \
  "vs_mujoco.sh: creating the venv $venv with the pinned mujoco (once)" >&2
bin="${LFD_BIN_DIR:-$PWD/target/release}"
urdf=scenarios/robots/baxter_right_arm.urdf
tmp="$(mktemp -d /tmp/lfd-vs-mujoco.XXXXXX)"
trap 'rm -rf "$tmp"' EXIT
[ "$#" -gt 0 ] || set -- scenarios/cucumber.toml scenarios/vegetables.toml
now() { date +%s.%N; }
runs="${LFD_BENCH_RUNS:-3}"
# timed SIMULATE BEST: runs SIMULATE on $sc into $tmp/run.mcap and prints min(BEST, its wall
# time). A fresh output each time: replacing the last run's log frees its blocks inside the
# rename (14–19 ms for 22 MiB, tools/bench/fsync_cost.sh, on this machine's ext4 with online discard), a cost of the
# benchmark's housekeeping, not of the run.
timed() {
  rm -f "$tmp/run.mcap"
  local t0 t1
  t0=$(now)
  "$1" -q "$sc" -o "$tmp/run.mcap"
  t1=$(now)
  awk -v a="$t0" -v b="$t1" -v best="$2" 'BEGIN { w = b - a; print (best == "" || w < best) ? w : best }'
}
for sc in "$@"; do
  best=""
  base=""
  mj=""
  for _ in $(seq 1 "$runs"); do
    best=$(timed "$bin/simulate" "$best")
    [ -z "${LFD_BENCH_BASELINE:-}" ] || base=$(timed "$LFD_BENCH_BASELINE" "$base")
    sim_s=$("$bin/replay" "$tmp/run.mcap" | sed -n 's/.*run time \([0-9.]*\) s.*/\1/p' | head -n 1)
    line=$("$venv/bin/python" tools/bench/mujoco_step.py "$urdf" "$sim_s" 1)
    w=$(echo "$line" | sed -n 's/.* in \([0-9.]*\) s .*/\1/p')
    mj=$(awk -v w="$w" -v b="$mj" 'BEGIN { print (b == "" || w < b) ? w : b }')
  done
  awk -v sc="$sc" -v s="$sim_s" -v w="$best" -v m="$mj" -v r="$runs" -v l="$(cut -d' ' -f1-3 /proc/loadavg)" -v v="$line" 'BEGIN {
    printf "%s: %.3f s simulated; simulate (full logging, to disk) %.3f s = %.0fx real time; MuJoCo bare mj_step %.3f s = %.0fx; simulate / MuJoCo = %.2f (best of %d each, alternating; load %s)\n", sc, s, w, s / w, m, s / m, m / w, r, l
  }'
  [ -z "$base" ] || awk -v sc="$sc" -v s="$sim_s" -v w="$best" -v b="$base" -v bb="$LFD_BENCH_BASELINE" -v r="$runs" 'BEGIN {
    printf "%s: baseline %s %.3f s = %.0fx real time; this build / baseline = %.2fx the speed (best of %d each, alternating)\n", sc, bb, b, s / b, b / w, r
  }'
done
echo "($line)"
