"""Ray beyond one node: a batch over a two-node cluster (``ray.cluster_utils.Cluster``, both
nodes on this machine) survives the loss of a node mid-batch through --retries, and writes the
results.csv of a single-node batch."""

from __future__ import annotations

import csv
import logging
import os
from pathlib import Path

import pytest

from fctl.batch import plan_batch, run_batch

ray = pytest.importorskip("ray", reason="ray is not installed (pip install 'fctl[ray]')")
cluster_utils = pytest.importorskip("ray.cluster_utils")

# Columns that measure the machine, the retry or the grouping, not the run: a run lost with its node was
# attempted twice on the cluster and once on one node.
NOT_COMPARED = {"run_wall_time", "wall_time", "attempts", "group", "group_size"}


def rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        return [{k: v for k, v in r.items() if k not in NOT_COMPARED} for r in csv.DictReader(fh)]


def test_a_batch_survives_losing_a_node(tiny_mission: Path, tmp_path: Path) -> None:
    specs = plan_batch([tiny_mission], {"serial.d0": ["0.6", "0.9"]}, (0, 1), plots=False)
    single = run_batch(specs, tmp_path / "single", jobs=1, aggregate_plots=False)
    assert [r.status for r in single.records] == ["ok"] * 4

    # One CPU per node: two runs at a time must use both nodes.
    cluster = cluster_utils.Cluster(initialize_head=True, head_node_args={"num_cpus": 1})
    victim = cluster.add_node(num_cpus=1)
    here = str(Path(__file__).parent)
    path = os.pathsep.join(p for p in (here, os.environ.get("PYTHONPATH", "")) if p)
    out = tmp_path / "cluster"
    out.mkdir()
    try:
        ray.init(
            address=cluster.address,
            logging_level=logging.WARNING,
            log_to_driver=False,
            runtime_env={"env_vars": {"PYTHONPATH": path}},
        )
        cluster.wait_for_nodes()
        head = ray.get_runtime_context().get_node_id()
        (out / "head_node.txt").write_text(head)
        from batch_fakes import node_runner

        killed: list[str] = []

        def kill_when_busy(done: int, failed: int, total: int) -> None:
            # Called by the batch between polls: once a run is in flight on the other node,
            # that node goes down with it (its raylet and workers killed, as in a crash).
            log = out / "nodes.log"
            if killed or not log.exists():
                return
            elsewhere = [line.split() for line in log.read_text().splitlines() if not line.endswith(head)]
            if elsewhere:
                killed.append(elsewhere[0][1])
                cluster.remove_node(victim, allow_graceful=False)

        result = run_batch(
            specs,
            out,
            backend="ray",
            retries=2,
            runner=node_runner,
            progress=kill_when_busy,
            aggregate_plots=False,
        )
    finally:
        ray.shutdown()
        cluster.shutdown()

    assert killed, "a run was in flight on the second node, and the node was killed"
    nodes = {line.split()[1] for line in (out / "nodes.log").read_text().splitlines()}
    assert nodes == {head, killed[0]}, "the batch spread over both nodes"
    assert [r.status for r in result.records] == ["ok"] * 4
    assert max(r.attempts for r in result.records) == 2, "the lost run was retried"
    assert rows(result.results_csv) == rows(single.results_csv)
    for spec in specs:
        for name in ("trajectory.csv", "events.jsonl"):
            assert (out / spec.run_id / name).read_bytes() == (tmp_path / "single" / spec.run_id / name).read_bytes()
