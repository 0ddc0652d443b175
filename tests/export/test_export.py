"""``fctl export``: each format read back and compared with trajectory.csv."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from fctl.cli import main
from fctl.results.sensed_log import SensedLog

HEADER = "t,robot,target,x,y,theta,v,omega,mode,d,beta,gamma,d_meas,beta_meas,lost,d0,beta0,obstacle"


@pytest.fixture
def run_dir(tmp_path: Path) -> Path:
    """Three robots over 6 ticks, two modes, one transition, a sensed log of two casts."""
    d = tmp_path / "run"
    d.mkdir()
    lines = [HEADER]
    for k in range(6):
        t = 0.25 * k
        for rid in (1, 2, 3):
            x, y, th = 0.1 * k + 0.01 * rid, -0.7 * rid + 0.003 * k * k, 0.2 * rid - 0.05 * k
            mode = "serial" if rid == 3 and k >= 3 else "parallel"
            rel = "0,0,0,0,0,0,0,0" if rid == 1 else f"{0.8 + 0.001 * k!r},{0.1!r},{-0.02 * k!r},0.81,0.1,{int(k == 2)},0.8,0.0"
            lines.append(f"{t!r},{rid},{rid - 1},{x!r},{y!r},{th!r},0.1,0.01,{mode},{rel},{1.5 - 0.1 * rid!r}")
    (d / "trajectory.csv").write_text("\n".join(lines) + "\n")
    events = [{"t": 0.75, "robot": 3, "kind": "transition", "from": "parallel", "to": "serial", "guard": "for 0.75s"},
              {"t": 1.0, "robot": 2, "kind": "collision", "with": "obstacle", "distance": -0.01}]  # fmt: skip
    (d / "events.jsonl").write_text("".join(json.dumps(e) + "\n" for e in events))
    (d / "scene.json").write_text(json.dumps({"name": "x", "modes": ["parallel", "serial"], "robot": {"radius": 0.1}}))
    (d / "summary.json").write_text(json.dumps({"complete": True}))
    log = SensedLog(d, robot_ids=[1, 2, 3])
    for t in (0.0, 0.5):
        centres = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
        angles = np.array([-0.5, 0.0, 0.5])
        u = np.stack([np.cos(angles), np.sin(angles)], 1)
        starts = (centres[:, None, :] + 0.1 * u[None]).reshape(-1, 2)
        ends = (centres[:, None, :] + 1.5 * u[None]).reshape(-1, 2)
        log.add(t, starts, ends, np.linspace(0.2, 1.0, 9), [(2, 1, 1), (3, 2, 0)])
    log.close()
    return d


def csv_rows(run_dir: Path) -> list[dict[str, str]]:
    with (run_dir / "trajectory.csv").open(newline="") as fh:
        return list(csv.DictReader(fh))


def test_parquet_round_trip(run_dir: Path) -> None:
    import pyarrow.parquet as pq

    assert main(["export", str(run_dir), "--format", "parquet"]) == 0
    table = pq.read_table(run_dir / "trajectory.parquet")
    rows = csv_rows(run_dir)
    assert table.column_names == list(rows[0])
    assert table.num_rows == len(rows)
    back = table.to_pylist()
    for got, want in zip(back, rows, strict=True):
        for name, text in want.items():
            if name == "mode":
                assert got[name] == text
            else:
                assert got[name] == float(text), (name, got[name], text)
    assert json.loads(table.schema.metadata[b"fctl.scene"])["modes"] == ["parallel", "serial"]


def test_npz_round_trip(run_dir: Path) -> None:
    assert main(["export", str(run_dir), "--format", "npz", "-o", str(run_dir / "a.npz")]) == 0
    with np.load(run_dir / "a.npz") as z:
        names = list(z["mode_names"])
        for r in csv_rows(run_dir):
            k = int(np.flatnonzero(z["t"] == float(r["t"]))[0])
            i = int(np.flatnonzero(z["robots"] == int(r["robot"]))[0])
            for name in ("x", "y", "theta", "d", "beta", "gamma", "lost", "obstacle"):
                assert z[name][k, i] == float(r[name])
            assert names[z["mode"][k, i]] == r["mode"]
            assert z["target"][k, i] == int(r["target"])


def test_mcap_round_trip_with_foxglove_schemas(run_dir: Path) -> None:
    from mcap.reader import make_reader

    assert main(["export", str(run_dir), "--format", "mcap"]) == 0
    with (run_dir / "run.mcap").open("rb") as fh:
        reader = make_reader(fh)
        messages = [(s, c, json.loads(m.data), m.log_time) for s, c, m in reader.iter_messages()]
    by_topic: dict[str, list] = {}
    for schema, channel, data, log_time in messages:
        assert channel.message_encoding == "json" and schema.encoding == "jsonschema"
        assert schema.name.startswith("foxglove.")
        by_topic.setdefault(channel.topic, []).append((schema.name, data, log_time))
    assert {t: v[0][0] for t, v in by_topic.items()} == {
        "/world": "foxglove.SceneUpdate",
        "/robots": "foxglove.PosesInFrame",
        "/tf": "foxglove.FrameTransforms",
        "/trails": "foxglove.SceneUpdate",
        "/scan": "foxglove.LaserScan",
        "/events": "foxglove.Log",
    }
    rows = csv_rows(run_dir)
    times = sorted({float(r["t"]) for r in rows})
    robots = by_topic["/robots"]
    assert [lt for _, _, lt in robots] == [round(t * 1e9) for t in times]
    for (_, msg, _), t in zip(robots, times, strict=True):
        want = [r for r in rows if float(r["t"]) == t]
        assert len(msg["poses"]) == len(want)
        for pose, r in zip(msg["poses"], want, strict=True):
            assert pose["position"]["x"] == float(r["x"]) and pose["position"]["y"] == float(r["y"])
            q = pose["orientation"]
            yaw = math.atan2(2 * q["w"] * q["z"], 1 - 2 * q["z"] ** 2)
            assert yaw == pytest.approx(float(r["theta"]), abs=1e-12)
    logs = [d for _, d, _ in by_topic["/events"]]
    assert logs[0]["message"] == "R3: parallel -> serial (for 0.75s)" and logs[0]["level"] == 2
    assert logs[1]["level"] == 4 and "collision" in logs[1]["message"]
    # Laser scans: one per robot per cast, ranges from the fan's centre to each hit.
    scans = [d for _, d, _ in by_topic["/scan"]]
    assert len(scans) == 6
    first = scans[0]
    assert first["pose"]["position"]["x"] == pytest.approx(0.0, abs=1e-6)
    fractions = np.linspace(0.2, 1.0, 9)[:3]
    # sensed.npz keeps fractions to 1/65535 of a ray (half a step of 1.4 m) and points as float32.
    np.testing.assert_allclose(first["ranges"], 0.1 + fractions * 1.4, rtol=0, atol=0.5 * 1.4 / 65535 + 1e-6)
    assert first["end_angle"] == pytest.approx(1.0, abs=1e-6)


def test_unknown_format_and_missing_run_exit_2(run_dir: Path, tmp_path: Path, capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["export", str(run_dir), "--format", "hdf5"])
    assert exc.value.code == 2
    assert main(["export", str(tmp_path / "none"), "--format", "npz"]) == 2
    assert "no such run directory" in capsys.readouterr().err
