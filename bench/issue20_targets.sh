#!/usr/bin/env bash
# Issue 20's tick targets in one run, each ratio printed beside its target:
#
#   bench/issue20_targets.sh [ROUNDS]       (default 1; the project's environment active)
#
# It reuses the scripts that measure them, one after another, and prints their own output:
# - bench/lockstep.py --today <61eefe3> --skip-group1: A, a 64-run 4-robot 60 s sweep against the
#   batch of 2026-12-15 (commit FCTL_TODAY_COMMIT, default 61eefe3, unpacked with git archive into
#   a temporary folder), target >= 5x; C, a single 4-robot kinematic run against overhead.py's raw
#   PyBullet loop, target <= 2.0 (was 3.3);
# - bench/mission_floor.py: fig7 kinematic against the floor of its own PyBullet calls, target
#   <= 2.0 (was 4.45), as fctl run steps it and as step() with its observation;
# - bench/irsim_cpu.py: physics on the side-by-side scene against IR-SIM at N = 4, 32, 128, target
#   >= 1.5x, with this checkout's twins built ahead of time (--ahead, fctl twins build). IR-SIM is
#   a benchmark peer in a virtual environment of its own, FCTL_IRSIM_VENV (default
#   ~/.cache/fctl-bench/irsim-venv, made here on first use: pip install ir-sim==2.12.0).
# Every numba row runs on this checkout's twins built ahead of time (fctl twins build, into a
# temporary FCTL_CACHE_DIR first). The VMAS side by side is bench/vmas_side_by_side.sh. The machine is shared: read the spreads.
set -euo pipefail
rounds=${1:-1}
here=$(cd "$(dirname "$0")/.." && pwd)
commit=${FCTL_TODAY_COMMIT:-61eefe3}
irsim=${FCTL_IRSIM_VENV:-$HOME/.cache/fctl-bench/irsim-venv}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir "$work/today"
git -C "$here" archive "$commit" | tar -x -C "$work/today"
if ! "$irsim/bin/python" -c "import irsim" >/dev/null 2>&1; then
  echo "setting IR-SIM up in $irsim" >&2
  python3 -m venv "$irsim"
  "$irsim/bin/python" -m pip install --quiet ir-sim==2.12.0
fi
cd "$here"
# This checkout's twins built ahead of time (fctl twins build) into a cache of this run's own:
# every numba row below runs on them, as a user's runs do once they have built them.
export FCTL_CACHE_DIR=$work/cache
python -m fctl twins build >&2
log=$work/log
echo "issue 20 targets, $(date -u +%FT%TZ), $(git rev-parse --short HEAD), load $(cut -d' ' -f1-3 /proc/loadavg)" | tee "$log"
python bench/lockstep.py --today "$work/today" --rounds "$rounds" --repeats 3 --skip-group1 | tee -a "$log"
python bench/mission_floor.py --repeats $((2 * rounds + 1)) | tee -a "$log"
python bench/irsim_cpu.py --irsim "$irsim/bin/python" --rounds "$rounds" --ahead | tee -a "$log"
python - "$log" "$commit" <<'PY'
import re, sys
text = open(sys.argv[1]).read()
rows = []
for name, x in re.findall(r"^\s+(group \d+ \w+): .*throughput x([\d.]+) of today", text, re.M):
    rows.append((f"64-run sweep, {name}, x the batch of {sys.argv[2]}", x, ">= 5 (was 3.9-4.8)", float(x) >= 5))
for kernel, x in re.findall(r"C: one run alone, (\w+)\s*: [\d.]+\s+ratio ([\d.]+)", text):
    rows.append((f"one 4-robot kinematic run, {kernel}, x the raw loop", x, "<= 2.0 (was 3.3)", float(x) <= 2))
for kernel, loop, x, lo, hi in re.findall(r"^fctl (\w+) +(run|step)[^:]*: .*ratio ([\d.]+) \[([\d.]+), ([\d.]+)\]", text, re.M):
    how = "fctl run's loop" if loop == "run" else "step with its observation"
    rows.append((f"fig7 kinematic, {kernel}, {how}, x its PyBullet floor [pairs {lo}-{hi}]", x, "<= 2.0 (was 4.45)", float(x) <= 2))
for n, x, each in re.findall(r"^\| (\d+) \| after \|.*\*\*([\d.]+)\*\* \(([\d. ]+)\)", text, re.M):
    rows.append((f"physics N = {n}, x IR-SIM (rounds {each})", x, ">= 1.5", float(x) >= 1.5))
print("\n| target | measured | goal | met |\n|---|---|---|---|")
for what, x, goal, met in rows:
    print(f"| {what} | {x} | {goal} | {'yes' if met else 'no'} |")
PY
echo "load at the end $(cut -d' ' -f1-3 /proc/loadavg)"
