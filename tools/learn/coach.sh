#!/usr/bin/env bash
# Issue 28: coaching measured (the README's and docs/coaching.md's numbers).
#   tools/learn/coach.sh [SEEDS] [THREADS]     (default: 100 seeds, 2 threads)
# 1. The paper's rule and the signature rule, each with and without a simulated coach who is
#    wrong 10% of the time, on scenarios/vegetables.toml.
# 2. How the gain falls as the coach's error rises: signature+coach at errors 0, 0.1 and 0.3
#    beside the uncoached signature (the same seeds: every run is a function of its seed).
# 3. Where the failed attempts are: the same means over the seeds on which every row of the
#    table peeled at least one vegetable, and the count of the others (runs whose inferred
#    policy fails every attempt, which no verdict on a force can mend).
set -euo pipefail
cd "$(dirname "$0")/../.."
seeds="${1:-100}"
threads="${2:-2}"
cargo build --release --locked -q -p lfd-tools --bin seeds
bin=target/release/seeds
csvs="$(mktemp -d)"
trap 'rm -rf "$csvs"' EXIT
split() {
  python3 - "$@" <<'PY'
import csv, sys
rows = [r for f in sys.argv[1:] for r in csv.DictReader(open(f))]
by = {}
for r in rows:
    by.setdefault(r["method"], {})[int(r["seed"])] = r
seeds = set.intersection(*(set(v) for v in by.values()))
good = sorted(s for s in seeds if all(float(by[m][s]["peeled_vegetables"]) > 0 for m in by))
print(f"seeds on which every row peeled a vegetable: {len(good)} of {len(seeds)}")
for m, runs in by.items():
    f = [float(runs[s]["failed_attempts"]) for s in good]
    d = [float(runs[s]["damaged_vegetables"]) for s in good]
    print(f"  {m}: failed attempts {sum(f) / len(f):.2f}, damaged vegetables {sum(d) / len(d):.2f} (mean over them)")
PY
}
echo "== seeds scenarios/vegetables.toml --seeds $seeds --methods paper,signature,paper+coach,signature+coach --coach sim:0.1"
"$bin" scenarios/vegetables.toml --seeds "$seeds" --threads "$threads" \
  --methods paper,signature,paper+coach,signature+coach --coach sim:0.1 --csv "$csvs/e0.1.csv"
split "$csvs/e0.1.csv"
for e in 0 0.3; do
  echo "== seeds scenarios/vegetables.toml --seeds $seeds --methods signature,signature+coach --coach sim:$e"
  "$bin" scenarios/vegetables.toml --seeds "$seeds" --threads "$threads" \
    --methods signature,signature+coach --coach "sim:$e" --csv "$csvs/e$e.csv"
  split "$csvs/e$e.csv"
done
