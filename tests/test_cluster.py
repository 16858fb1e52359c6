"""maneuver regress --cluster on a real dask.distributed scheduler with worker processes on this
machine (LocalCluster): nothing is mocked. docs/regression.md."""

from __future__ import annotations

import json
import os
import re
import signal
from pathlib import Path

import pytest

distributed = pytest.importorskip("distributed", reason="the cluster extra: pip install 'maneuver[cluster]'")

from maneuver.cli import main  # noqa: E402
from maneuver.regress import batch as b  # noqa: E402
from maneuver.regress.matrix import Matrix, RunGroup  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SEQ = f"""sequence "short coastdown"
vehicle "{ROOT / 'vehicles' / 'sedan_1600.toml'}"
vary tyre_pressure_bar in [1.9, 2.1, 2.3, 2.5, 2.7, 2.9]

step cd:
    shift neutral
    accelerate to 62 km/h
    coastdown from 60 km/h to 30 km/h in bands of 10 km/h
    check band_time within 10 %
"""


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=40) as c:
        yield c


@pytest.fixture(scope="module")
def local_batch(tmp_path_factory):
    d = tmp_path_factory.mktemp("local")
    (d / "study.mnv").write_text(SEQ, encoding="utf-8")
    # no results database: index.html's trends would tell the two batches apart
    assert main(["regress", str(d / "study.mnv"), "--out", str(d / "out"), "--workers", "1", "--quiet", "--no-db"]) == 0
    return d


def test_a_batch_on_the_cluster_gives_the_bytes_of_a_local_one(cluster, local_batch, tmp_path):
    out = tmp_path / "cluster"
    code = main(["regress", str(local_batch / "study.mnv"), "--out", str(out), "--cluster",
                 cluster.scheduler_address, "--quiet", "--no-db"])
    assert code == 0
    for name in ("batch.json", "junit.xml", "summary.txt", "index.html"):
        one, two = ((p / name).read_text() for p in (out, local_batch / "out"))
        if name == "index.html":  # its header names when the batch started, and the host: the rest is the same
            one, two = (re.sub(r"<p class='context'>.*?</p>", "", x) for x in (one, two))
        assert one == two, name
    timing = json.loads((out / "timing.json").read_text())
    assert timing["cluster"] == cluster.scheduler_address and len(timing["runs"]) == 6


def test_a_worker_killed_mid_batch_costs_only_its_unfinished_runs(cluster, local_batch, tmp_path):
    client = distributed.Client(cluster.scheduler_address)
    killed = []

    def kill_a_worker(i, n, rec):
        if not killed:  # the first run is back: the others are running or queued on both workers
            pid = sorted(client.run(os.getpid).values())[0]
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

    plan = b.expand(Matrix(runs=[RunGroup(sequences=[str(local_batch / "study.mnv")])]), local_batch)
    out = tmp_path / "killed"
    batch = b.run_batch(plan, b.BatchOptions(out=out, name="study", cluster=cluster.scheduler_address,
                                             progress=kill_a_worker))
    client.close()
    assert killed and batch["counts"] == {"passed": 6}
    # the runs that had to go again are the same runs: the same bytes as the local batch
    assert (out / "batch.json").read_bytes() == (local_batch / "out" / "batch.json").read_bytes()


def test_an_unreachable_scheduler_is_a_clear_error(tmp_path, capsys, local_batch, monkeypatch):
    from maneuver.regress import executors

    monkeypatch.setattr(executors, "CONNECT_TIMEOUT_S", 2.0)
    code = main(["regress", str(local_batch / "study.mnv"), "--out", str(tmp_path / "o"), "--cluster",
                 "tcp://127.0.0.1:9", "--quiet"])
    assert code == 2
    assert "cannot reach the Dask scheduler at tcp://127.0.0.1:9" in capsys.readouterr().err
