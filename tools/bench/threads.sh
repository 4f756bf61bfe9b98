#!/usr/bin/env bash
# Instructions per thread of one `simulate` run (callgrind, `--separate-threads=yes`): the
# simulation thread and the log's writer thread, which run in parallel on the 2 cores, so the
# run takes as long as the slower one. Instruction counts do not depend on the machine's load,
# which the wall clock of this shared VM does (BENCHMARKS.md).
#
# Usage: tools/bench/threads.sh SIMULATE_BINARY [SCENARIO]   (default scenarios/cucumber.toml)
# Prints: "<binary> <scenario>: simulation thread N Ir, writer thread M Ir", the writer's
# instructions in zstd's block compression (inclusive), and the five functions with the most
# instructions (exclusive) of each thread. Needs valgrind.
set -euo pipefail
BIN="${1:?usage: threads.sh SIMULATE_BINARY [SCENARIO]}"
SC="${2:-scenarios/cucumber.toml}"
TMP="$(mktemp -d /tmp/lfd-threads.XXXXXX)"
trap 'rm -rf "$TMP"' EXIT
. "$(dirname "$0")/callgrind_simulate.sh"
callgrind_simulate "$BIN" "$SC" "$TMP"
sim=$(ls "$TMP"/cg.*-01)
writer=$(ls "$TMP"/cg.*-02)
ir() { sed -n 's/^summary: //p' "$1"; }
echo "$BIN $SC: simulation thread $(ir "$sim") Ir, writer thread $(ir "$writer") Ir"
# The writer's floor at zstd level 1: its block compression, inclusive (issue 26).
zstd_ir=$(callgrind_annotate --inclusive=yes "$writer" 2>/dev/null \
  | sed -n 's/^ *\([0-9,]*\) (.*:ZSTD_compressBlock_internal \[.*/\1/p' | head -n 1)
echo "  writer thread in zstd's block compression (ZSTD_compressBlock_internal, inclusive): ${zstd_ir:-0} Ir"
for t in "$sim" "$writer"; do
  echo "  top of $( [ "$t" = "$sim" ] && echo simulation || echo writer ) thread:"
  callgrind_annotate "$t" 2>/dev/null | grep -E '^ *[0-9,]+ \(' | sed -n '2,6p' \
    | sed -E 's#/root/.cargo/registry/src/[^/]+/##; s# \[[^]]*\]$##' | cut -c1-150 | sed 's/^/    /'
done
