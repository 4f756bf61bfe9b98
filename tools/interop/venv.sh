#!/usr/bin/env bash
# Creates (once) the Python venv of the interoperability test at $1 with the pinned official
# MCAP readers of requirements.txt. Idempotent: a stamp holding the requirements' text marks a
# finished install; a different or missing stamp reinstalls. Fails loudly (exit != 0) when
# python3, venv or pip cannot do it — the test then fails with this output, it never skips.
set -euo pipefail
venv="${1:?usage: venv.sh VENV_DIR}"
here="$(cd "$(dirname "$0")" && pwd)"
req="$here/requirements.txt"
stamp="$venv/.lfd-requirements"
if [ -x "$venv/bin/python" ] && [ -f "$stamp" ] && cmp -s "$req" "$stamp"; then
  exit 0
fi
command -v python3 >/dev/null || { echo "venv.sh: python3 is not installed (apt-get install python3 python3-venv)" >&2; exit 1; }
rm -rf "$venv"
python3 -m venv "$venv" || { echo "venv.sh: python3 -m venv $venv failed (apt-get install python3-venv)" >&2; exit 1; }
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check --no-input -r "$req" \
  || { echo "venv.sh: pip install -r $req into $venv failed (is PyPI reachable?)" >&2; exit 1; }
cp "$req" "$stamp"
