#!/usr/bin/env bash
# Every shipped mission on an older commit and on this checkout, their run files compared.
#
#   bash bench/compare_shipped.sh OLD_COMMIT kinematic|physics [DURATION] [MISSION_GLOB] [SIMULATOR]
#
# DURATION in seconds, a bare number (commits before issue 22 take no unit on --duration).
#
# e.g. `bash bench/compare_shipped.sh 42aaec0 physics 30 'missions/paper/*.mission'`, or a native
# 1,000-robot run of the swarm bench's mission: `python bench/swarm_scaling.py --write 1000
# /tmp/m.mission && bash bench/compare_shipped.sh c8a2ffa kinematic 5 /tmp/m.mission native`. The old
# commit is checked out (git worktree) under a temporary folder and run with PYTHONPATH pointing
# at it, from that folder, so both sides run their own fctl on their own mission, world and
# robot files. For each mission it prints which of trajectory.csv and events.jsonl differ byte
# for byte, and the keys of summary.json that differ once wall_time, versions.fctl_source and
# the checkout's own path (in file names and the mission's sha256 of used files) are set aside.
set -u
old=$1; mode=$2; duration=${3:-}; glob=${4:-missions/*/*.mission}; simulator=${5:-}
here=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
trap 'git -C "$here" worktree remove --force "$work/old" >/dev/null 2>&1; rm -rf "$work"' EXIT
git -C "$here" worktree add --detach "$work/old" "$old" >/dev/null 2>&1 || { echo "cannot check out $old"; exit 2; }
args=(--dynamics "$mode" --no-plots --quiet)
[ -n "$duration" ] && args+=(--duration "$duration")
[ -n "$simulator" ] && args+=(--simulator "$simulator")
cd "$here"
for mission in $glob; do
  name=$(echo "$mission" | tr '/' '_')
  (cd "$work/old" && PYTHONPATH="$work/old" python -m fctl run "$mission" --out "$work/a/$name" "${args[@]}" >/dev/null 2>"$work/a.err")
  ra=$?
  python -m fctl run "$mission" --out "$work/b/$name" "${args[@]}" >/dev/null 2>"$work/b.err"
  rb=$?
  differ=""
  for f in trajectory.csv events.jsonl; do
    cmp -s "$work/a/$name/$f" "$work/b/$name/$f" || differ="$differ $f"
  done
  summary=$(python - "$work/a/$name/summary.json" "$work/b/$name/summary.json" "$work/old" "$here" <<'PY'
import json, sys

def flat(x, p=""):
    if isinstance(x, dict):
        for k, v in x.items():
            yield from flat(v, f"{p}/{k}")
    else:
        yield p, x

try:
    old = json.loads(open(sys.argv[1]).read().replace(sys.argv[3], sys.argv[4]))
    new = json.loads(open(sys.argv[2]).read())
except (OSError, ValueError) as e:
    print(f"unreadable ({e.__class__.__name__})")
    sys.exit()
a, b = dict(flat(old)), dict(flat(new))
# mission_sha256 hashes a used file's path with its text: the two checkouts' paths differ.
skip = {"/wall_time", "/versions/fctl_source", "/mission_sha256"}
keys = sorted(k for k in a.keys() | b.keys() if k not in skip and a.get(k) != b.get(k))
print(" ".join(keys))
PY
)
  echo "$mission rc=$ra/$rb files:${differ:- same} summary:${summary:- same}"
done
