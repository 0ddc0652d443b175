"""Runners injected into batches by the tests: fast, deterministic, and able to fail on demand.

They run in the batch's worker processes, so they live in a module the workers can import
(pytest puts this folder on ``sys.path``). A parameter ``fail`` picks the failure:
``mission`` (a mission error, exit status 2), ``kill`` (the worker SIGKILLs itself),
``raise`` (the runner raises), ``flaky`` (killed on the first attempt only), ``hang`` (sleeps).
"""

from __future__ import annotations

import json
import os
import signal
import struct
import time
import zlib
from pathlib import Path

from fctl.batch.plan import RunSpec
from fctl.run import RunOutcome


def tiny_png(width: int = 8, height: int = 6, rgb: tuple[int, int, int] = (40, 120, 200)) -> bytes:
    """A valid PNG of one colour, without matplotlib: enough for an <img> to decode."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        return (
            struct.pack(">I", len(data))
            + kind
            + data
            + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
        )

    raw = b"".join(b"\x00" + bytes(rgb) * width for _ in range(height))
    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(raw))
        + chunk(b"IEND", b"")
    )


def _log_call(run_dir: Path, run_id: str) -> None:
    # out_root/calls.log: one line per execution, so tests can tell which runs ran.
    with open(run_dir.parents[1] / "calls.log", "a", encoding="utf-8") as fh:
        fh.write(run_id + "\n")


def fake_runner(spec: RunSpec, run_dir: Path) -> RunOutcome:
    """Writes a run directory whose numbers depend only on the parameters and the seed."""
    _log_call(run_dir, spec.run_id)
    params = dict(spec.parameters)
    fail = params.get("fail", "")
    if fail == "mission":
        return RunOutcome("usage_error", None, {}, f"{spec.mission}:3:9: error: fail: not a valid value")
    if fail == "kill":
        os.kill(os.getpid(), signal.SIGKILL)
    if fail == "raise":
        raise RuntimeError("the fake runner was asked to raise")
    if fail == "hang":
        time.sleep(60)
    if fail == "flaky":
        marker = run_dir.parent / f".{run_dir.name}.tried"
        if not marker.exists():
            marker.write_text("1")
            os.kill(os.getpid(), signal.SIGKILL)
    numbers = [float(v) for v in params.values() if v.replace(".", "", 1).isdigit()]
    seed = spec.seed or 0
    err = 0.1 * sum(numbers) + 0.01 * seed
    rows = ["t,robot,target,x,y\n"] + [
        f"{k * 0.05!r},{r},{r - 1},{err * k!r},{seed * 0.5!r}\n" for k in range(5) for r in (1, 2)
    ]
    (run_dir / "trajectory.csv").write_text("".join(rows))
    (run_dir / "events.jsonl").write_text(
        json.dumps({"t": 0.1, "robot": 2, "kind": "transition", "to": "serial"}) + "\n"
    )
    summary = {
        "complete": True,
        "collisions": int(err > 1.0),
        "min_robot_distance": 0.5 + err,
        "min_obstacle_distance": None,
        "lost_count": seed,
        "final_errors": {
            "2": {"d": -err, "beta": 0.1, "gamma": 0.0, "position": err},
            "3": {"d": err, "beta": 0.0, "gamma": 0.2, "position": 2 * err},
        },
        "switches": {"1": 0, "2": 1, "3": 2},
        "mode_time": {"2": {"parallel": 1.0, "serial": 1.0}, "3": {"parallel": 2.0}},
        "seed": seed,
        "wall_time": 0.01,
        "mission_sha256": spec.mission_sha256,
        "parameters": params,
    }
    (run_dir / "summary.json").write_text(json.dumps(summary))
    if spec.plots:
        for name in ("trajectory", "errors"):
            (run_dir / f"{name}.png").write_bytes(tiny_png())
    return RunOutcome("ok", run_dir, summary)


def node_runner(spec: RunSpec, run_dir: Path) -> RunOutcome:
    """The real mission runner, run on whichever Ray node the task landed on, logged to
    ``out_root/nodes.log``; on any node but the head (named in ``out_root/head_node.txt``) it
    first waits for ``out_root/release``, which no test writes: it stays in flight until its
    node is killed (or 120 s pass)."""
    import ray

    from fctl.batch.worker import mission_runner

    root = run_dir.parents[1]
    node = ray.get_runtime_context().get_node_id()
    with open(root / "nodes.log", "a", encoding="utf-8") as fh:
        fh.write(f"{spec.run_id} {node}\n")
    if node != (root / "head_node.txt").read_text().strip():
        deadline = time.monotonic() + 120
        while not (root / "release").exists() and time.monotonic() < deadline:
            time.sleep(0.05)
    return mission_runner(spec, run_dir)


def modules_runner(spec: RunSpec, run_dir: Path) -> RunOutcome:
    """``fake_runner``, first noting in ``out_root/modules.log`` whether its worker started
    with matplotlib imported (what the fork server preloaded)."""
    import sys

    with open(run_dir.parents[1] / "modules.log", "a", encoding="utf-8") as fh:
        fh.write(f"{'matplotlib' in sys.modules}\n")
    return fake_runner(spec, run_dir)
