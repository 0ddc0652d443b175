#!/usr/bin/env bash
# IR-SIM against fctl before and after a change: ../shared/perf/side_by_side.sh, unmodified, run
# with one repeat at a time on an earlier commit and on this checkout, alternating, ROUNDS times
# per team size, so both trees (and IR-SIM, which every call runs again) see the same load:
#
#   bench/irsim_before_after.sh [COMMIT] [IRSIM_PYTHON] ["4 32 128"] [SECONDS] [ROUNDS]
#
# Defaults: 52a450f (the last commit before issue 12's physics work), /work/irsim-venv/bin/python
# (IR-SIM in a virtual environment of its own: `python3 -m venv /work/irsim-venv &&
# /work/irsim-venv/bin/pip install ir-sim==2.12.0`; it is never a dependency of fctl), N = 4 32
# 128, 30 s, 3 rounds. Run it with the project's environment active (its python runs fctl). Prints
# every line side_by_side.sh prints, with its tree and round, then the medians per tree and N.
set -euo pipefail
base=${1:-52a450f}
irpy=${2:-/work/irsim-venv/bin/python}
sizes=${3:-"4 32 128"}
seconds=${4:-30}
rounds=${5:-3}
here=$(cd "$(dirname "$0")/.." && pwd)
script=$here/../shared/perf/side_by_side.sh
before=$(mktemp -d)
trap 'git -C "$here" worktree remove --force "$before" >/dev/null 2>&1 || true' EXIT
git -C "$here" worktree add --detach -q "$before" "$base"
py=$(command -v python)
out=$(mktemp)
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
for n in $sizes; do
  for round in $(seq "$rounds"); do
    for tree in before after; do
      dir=$here
      [ "$tree" = before ] && dir=$before
      # side_by_side.sh runs "$FCTL run ..." unquoted: this word list is the fctl command.
      fctl="env PYTHONPATH=$dir $py -m fctl"
      (cd "$dir" && bash "$script" "$fctl" "$irpy" "$n" "$seconds" 1) \
        | { grep -E "^N=" || true; } | sed "s/^/$tree round $round | /" | tee -a "$out"
    done
  done
done
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
python - "$out" <<'PY'
import collections, re, statistics, sys
rows = collections.defaultdict(list)
pattern = re.compile(
    r"(\w+) round \d+ \| N=\s*(\d+)\s+IR-SIM loop\s+([\d.]+)x.*fctl kinematic\s+([\d.]+)x"
    r"\s+fctl physics\s+([\d.]+)x\s+kin/IR-SIM ([\d.]+)\s+phys/IR-SIM ([\d.]+)"
)
for line in open(sys.argv[1]):
    m = pattern.search(line)
    if m:
        rows[(int(m[2]), m[1])].append([float(x) for x in m.groups()[2:]])
print("\n| N | tree | IR-SIM | fctl kinematic | fctl physics | kinematic / IR-SIM | physics / IR-SIM |")
print("|---|---|---|---|---|---|---|")
for (n, tree), vals in sorted(rows.items(), key=lambda kv: (kv[0][0], kv[0][1] != "before")):
    med = [statistics.median(col) for col in zip(*vals)]
    each = " ".join(f"{v[4]:.2f}" for v in vals)
    print(
        f"| {n} | {tree} | {med[0]:.1f}x | {med[1]:.1f}x | {med[2]:.1f}x | {med[3]:.2f} | "
        f"**{med[4]:.2f}** ({each}) |"
    )
PY
