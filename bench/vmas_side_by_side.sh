#!/usr/bin/env bash
# fctl's learning environments against VMAS on this machine, in one run (bench/env_throughput.py):
#
#   bench/vmas_side_by_side.sh [env_throughput.py's arguments, e.g. --envs 1,16,64,256,1024 --repeats 3]
#
# VMAS is a benchmark peer, never a dependency of fctl: it lives in a virtual environment of its
# own, FCTL_VMAS_VENV (default ~/.cache/fctl-bench/vmas-venv), made here on first use with the
# machine's python3 (FCTL_VMAS_BASE_PYTHON): torch 2.13.0's CPU wheel first (pip takes it from
# this machine's disk, /opt/wheels; an unpinned torch would pull a CUDA build of several GB), then
# vmas 1.5.2 constrained to that torch. VMAS's side is ../shared/perf/vmas/bench_vmas.py, run by
# path. Run this with the project's environment active: its python runs fctl.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
venv=${FCTL_VMAS_VENV:-$HOME/.cache/fctl-bench/vmas-venv}
base=${FCTL_VMAS_BASE_PYTHON:-python3}
vpy=$venv/bin/python
if ! "$vpy" -c "import vmas, torch" >/dev/null 2>&1; then
  echo "setting VMAS up in $venv" >&2
  "$base" -m venv "$venv"
  "$vpy" -m pip install --quiet torch==2.13.0
  pins=$(mktemp)
  trap 'rm -f "$pins"' EXIT
  echo "torch==2.13.0" >"$pins"
  "$vpy" -m pip install --quiet -c "$pins" vmas==1.5.2
fi
# A CUDA build would make this a different benchmark (and the set-up several GB): refuse it.
"$vpy" -c "import sys, torch, vmas; sys.exit(f'torch {torch.__version__} is a CUDA build') if torch.version.cuda else print(f'# VMAS {vmas.__version__}, torch {torch.__version__} (CPU)', file=sys.stderr)"
cd "$here"
exec python bench/env_throughput.py --vmas-python "$vpy" "$@"
