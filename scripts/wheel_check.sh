#!/usr/bin/env bash
# Build the wheel, install it into a fresh virtual environment outside the checkout, and run
# the library from another directory: the composition examples, every python block of the
# README, and short runs of each hds-pbd command. Nothing here reads the checkout but the
# wheel and the scripts run as files (their directory, not the checkout, is on sys.path).
#
# Usage: scripts/wheel_check.sh [PYTHON]   (default python3; `make wheel-check` passes the
# project's venv python). Everything it writes goes to a temporary directory, removed at the
# end unless KEEP=1.
set -euo pipefail

ROOT="$(cd "$(dirname "$0")/.." && pwd)"
PYTHON="${1:-python3}"
export DRAKE_ALLOW_NETWORK=none
TMP="$(mktemp -d -t hds_pbd_wheel.XXXXXX)"
if [ "${KEEP:-0}" != 1 ]; then trap 'rm -rf "$TMP"' EXIT; fi
step() { echo "== wheel-check: $*"; }

step "building the wheel"
# From a copy of the files git tracks or would add (not build/, nor an egg-info), so that
# nothing left over from an earlier build goes into the wheel and the checkout stays clean.
mkdir -p "$TMP/src"
git -C "$ROOT" ls-files -z --cached --others --exclude-standard \
    | (cd "$ROOT" && xargs -0 tar -cf - --ignore-failed-read) | tar -xf - -C "$TMP/src"
"$PYTHON" -m pip wheel --quiet --no-deps -w "$TMP/dist" "$TMP/src"
WHEEL="$(ls "$TMP"/dist/hds_pbd-*.whl)"
echo "$WHEEL"

step "installing it into a fresh venv at $TMP/venv"
"$PYTHON" -m venv "$TMP/venv"
VPY="$TMP/venv/bin/python"
"$VPY" -m pip install --quiet -c "$ROOT/constraints.txt" "$WHEEL"
HDS="$TMP/venv/bin/hds-pbd"

mkdir -p "$TMP/run"
cd "$TMP/run"
step "the installed package is the wheel's, not the checkout's"
"$VPY" - "$ROOT" <<'EOF'
import sys
from pathlib import Path

import hds_pbd

where = Path(hds_pbd.__file__).resolve()
root = Path(sys.argv[1]).resolve()
assert root not in where.parents, f"hds_pbd imported from the checkout: {where}"
print("hds_pbd from", where.parent)
EOF

step "composition examples"
"$VPY" "$ROOT/scripts/compose_planner.py" --render "$TMP/run/compose_planner.svg"
"$VPY" "$ROOT/scripts/compose_monitor.py" --duration 2 --log "$TMP/run/events.csv" \
    --render "$TMP/run/compose_monitor.svg"
"$VPY" "$ROOT/scripts/compose_execution.py" --duration 2 --render "$TMP/run/compose_execution.svg"

step "README python blocks"
"$VPY" "$ROOT/tests/readme_blocks.py" "$ROOT/README.md" --python "$VPY"

step "hds-pbd commands"
"$HDS" plan --example seed000
"$HDS" demonstrate --strategy head=direct-head,body=direct-body --out "$TMP/run/rec.csv" --quiet
"$HDS" monitor "$TMP/run/rec.csv"
"$HDS" learn "$TMP/run/rec.csv" --out "$TMP/run/learned.csv"
"$HDS" execute --time-limit 3 --log-dir "$TMP/run/execute"

step "another task from the installed package: the peg in hole, built, demonstrated, run"
PEG="$("$VPY" -c 'from hds_pbd.task_model import bundled_task_model_path as p; print(p("peg_in_hole"))')"
SKETCH="$(dirname "$PEG")/demonstrations/straight-in.yaml"
"$HDS" task build "$PEG" --out "$TMP/run/peg" --seeds 5
"$HDS" demonstrate --task "$TMP/run/peg" --waypoints "$SKETCH" --seed 1 \
    --out "$TMP/run/peg.csv" --quiet
"$HDS" learn "$TMP/run/peg.csv" --task "$TMP/run/peg" --out "$TMP/run/peg_demos.csv"
"$HDS" plan "$TMP/run/peg_demos.csv" --task "$TMP/run/peg"
"$HDS" execute --task "$TMP/run/peg" --demos "$TMP/run/peg.csv" --time-limit 12 --quiet \
    | tee "$TMP/run/peg_execute.txt"
grep -q "^success: seated" "$TMP/run/peg_execute.txt"
step "passed"
