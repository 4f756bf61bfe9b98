#!/usr/bin/env python3
"""Single-bit flips through the readers (issue 25): for each log, N seeded positions in the
middle 80% of the file (the header, the sources and the summary are checked elsewhere; the
middle is the chunks), one bit flipped at each, and the flipped file put through
`replay --events --json`, `analyze --json` and `export --jsonl`. Each result is one of:

- identical: exit 0 and the same output as the intact log (the flip hit bytes no reader uses,
  e.g. a message index, or a bit the reader checks and ignores);
- refused: exit 2 with a message (the flip was detected);
- SILENT: exit 0 and a different output: corruption that reached the user (counted whether or
  not stderr said anything: a notice beside an altered history is not a refusal);
- other: any other exit code (a panic is 101): a bug.

Prints one table row per (log, command) and the total of silent and other results; exits 1 if
either is not 0. With --list it also prints every silent or other flip (byte, bit, command).

Usage: bitflip.py [--flips N] [--seed S] [--list] BIN_DIR LOG.mcap [LOG.mcap ...]
(BIN_DIR holds the release `replay`, `analyze` and `export`.)
"""
import argparse
import os
import random
import subprocess
import sys
import tempfile

COMMANDS = ["replay --events --json", "analyze --json", "export --jsonl"]


def run(bin_dir, command, log, tmp):
    """(exit code, output bytes, stderr text) of one command on one log."""
    name, *flags = command.split()
    argv = [os.path.join(bin_dir, name), log, *flags]
    out_file = None
    if name == "export":
        out_file = os.path.join(tmp, "out.jsonl")
        if os.path.exists(out_file):
            os.remove(out_file)
        argv.append(out_file)
    p = subprocess.run(argv, capture_output=True, timeout=600)
    out = p.stdout
    if out_file is not None:
        # The summary line names the output path, which is the same every time; the file is
        # the output.
        out = open(out_file, "rb").read() if os.path.exists(out_file) else b""
    return p.returncode, out, p.stderr.decode("utf-8", "replace")


def classify(base, got):
    code, out, err = got
    if code == 0 and out == base[1]:
        return "identical"
    if code == 0:
        return "silent"
    if code == 2 and err.strip():
        return "refused"
    return "other"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--flips", type=int, default=200)
    ap.add_argument("--seed", type=int, default=25)
    ap.add_argument("--list", action="store_true")
    ap.add_argument("bin_dir")
    ap.add_argument("logs", nargs="+")
    a = ap.parse_args()
    kinds = ["identical", "refused", "silent", "other"]
    print(f"| log | command | flips | " + " | ".join(kinds) + " |")
    print("|---|---|---|" + "---|" * len(kinds))
    bad_total = 0
    listed = []
    with tempfile.TemporaryDirectory(prefix="lfd-bitflip.") as tmp:
        for log in a.logs:
            data = open(log, "rb").read()
            lo, hi = len(data) // 10, len(data) - len(data) // 10
            rng = random.Random(f"{a.seed}:{os.path.basename(log)}")
            flips = [(rng.randrange(lo, hi), rng.randrange(8)) for _ in range(a.flips)]
            # The intact log at the path the flipped ones take: outputs name the log's path.
            flipped = os.path.join(tmp, os.path.basename(log))
            with open(flipped, "wb") as f:
                f.write(data)
            base = {c: run(a.bin_dir, c, flipped, tmp) for c in COMMANDS}
            for c, b in base.items():
                if b[0] != 0:
                    sys.exit(f"{c} fails on the intact {log}: {b[2]}")
            counts = {c: dict.fromkeys(kinds, 0) for c in COMMANDS}
            for at, bit in flips:
                bad = bytearray(data)
                bad[at] ^= 1 << bit
                with open(flipped, "wb") as f:
                    f.write(bad)
                for c in COMMANDS:
                    got = run(a.bin_dir, c, flipped, tmp)
                    k = classify(base[c], got)
                    counts[c][k] += 1
                    if k in ("silent", "other"):
                        err = got[2].strip().replace("\n", " / ")[:200]
                        listed.append(f"{os.path.basename(log)} byte {at} bit {bit}: {c}: {k} (exit {got[0]}; stderr: {err or '-'})")
            for c in COMMANDS:
                row = " | ".join(str(counts[c][k]) for k in kinds)
                print(f"| {os.path.basename(log)} | `{c}` | {a.flips} | {row} |")
                bad_total += counts[c]["silent"] + counts[c]["other"]
    print()
    print(f"silent or other results: {bad_total}")
    if a.list:
        for line in listed:
            print(line)
    sys.exit(1 if bad_total else 0)


if __name__ == "__main__":
    main()
