#!/usr/bin/env bash
# Issue 28: coaching measured (the README's coaching numbers).
#   tools/learn/coach.sh [SEEDS] [THREADS]     (default: 100 seeds, 2 threads)
# 1. The paper's rule and the signature rule, each with and without a simulated coach who is
#    wrong 10% of the time, on scenarios/vegetables.toml.
# 2. How the gain falls as the coach's error rises: signature+coach at errors 0, 0.1 and 0.3
#    beside the uncoached signature (the same seeds: every run is a function of its seed).
set -euo pipefail
cd "$(dirname "$0")/../.."
seeds="${1:-100}"
threads="${2:-2}"
cargo build --release --locked -q -p lfd-tools --bin seeds
bin=target/release/seeds
echo "== seeds scenarios/vegetables.toml --seeds $seeds --methods paper,signature,paper+coach,signature+coach --coach sim:0.1"
"$bin" scenarios/vegetables.toml --seeds "$seeds" --threads "$threads" \
  --methods paper,signature,paper+coach,signature+coach --coach sim:0.1
for e in 0 0.3; do
  echo "== seeds scenarios/vegetables.toml --seeds $seeds --methods signature,signature+coach --coach sim:$e"
  "$bin" scenarios/vegetables.toml --seeds "$seeds" --threads "$threads" \
    --methods signature,signature+coach --coach "sim:$e"
done
