#!/usr/bin/env bash
# bench/overhead.py on an earlier commit and on this checkout, alternating, ROUNDS times, so both
# see the same load on a shared machine:   bench/before_after.sh [COMMIT] [ROUNDS]
# (default: b4d5d64, the last commit before the open engine; 3 rounds). Prints every table row
# with the tree it came from, then the median of the 'pairs' ratios per row. Run it with the
# project's environment active; FCTL_BENCH_ARGS replaces the overhead.py arguments.
set -euo pipefail
base=${1:-b4d5d64}
rounds=${2:-3}
here=$(cd "$(dirname "$0")/.." && pwd)
before=$(mktemp -d)
trap 'git -C "$here" worktree remove --force "$before" >/dev/null 2>&1 || true' EXIT
git -C "$here" worktree add --detach -q "$before" "$base"
args=(${FCTL_BENCH_ARGS:---robots 4,32,128 --modes kinematic,physics --physics-max 32 --repeats 3})
out=$(mktemp)
for round in $(seq "$rounds"); do
  for tree in before after; do
    dir=$here
    [ "$tree" = before ] && dir=$before
    (cd "$dir" && PYTHONPATH="$dir" python bench/overhead.py "${args[@]}" 2>/dev/null) \
      | { grep -E "^ +[0-9]+ \|" || true; } | sed "s/^/$tree round $round |/" | tee -a "$out"
  done
done
python - "$out" <<'PY'
import collections, statistics, sys
pairs = collections.defaultdict(list)
for line in open(sys.argv[1]):
    # "<tree> round R | N | mode | kernel | ticks | raw CPU | fctl CPU | ratio | pairs | ..."
    cells = [c.strip() for c in line.split("|")]
    if len(cells) > 8 and cells[1].isdigit() and cells[4].isdigit():
        pairs[(cells[1], cells[2], cells[3], cells[0].split()[0])].append(float(cells[8]))
print("\n    N | mode      | kernel | before: median pairs ratio | after")
for n, mode, kernel in sorted({k[:3] for k in pairs}, key=lambda k: (k[1], int(k[0]), k[2])):
    b, a = pairs[(n, mode, kernel, "before")], pairs[(n, mode, kernel, "after")]
    if b and a:
        print(f"{int(n):5d} | {mode:9s} | {kernel:6s} | {statistics.median(b):.2f} {b} | {statistics.median(a):.2f} {a}")
PY
