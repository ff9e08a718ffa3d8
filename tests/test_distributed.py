"""Campaigns on Dask (the dask extra, installed by ``make test``): the same table whatever the cluster and the
chunking, and nothing lost or counted twice through an interrupted client, a killed worker and a chunk
that raises."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time

import pandas as pd
import pytest

from pncag.campaign import CampaignConfig, run_campaign
from pncag.cli import main
from pncag.distributed import MANIFEST, read_manifest, read_table, run_distributed
from pncag.scenarios.encounter_model import bundled_model

pytestmark = pytest.mark.engine

N = 2400


def _cfg(chunk, n=N, seed=4):
    return CampaignConfig(model=str(bundled_model()), n=n, seed=seed, methods=("pncag",), chunk=chunk)


@pytest.fixture(scope="module")
def reference():
    """The campaign flown in this process, without Dask, in one chunk."""
    c = run_campaign(_cfg(N))
    return c.table.sort_values(["surveillance", "method", "encounter"], kind="stable").reset_index(drop=True)


def _equal(out, reference):
    got = read_table(out)
    assert got.shape == reference.shape
    pd.testing.assert_frame_equal(got[reference.columns], reference, check_exact=True)


def test_one_worker_or_two_and_any_chunk_size_give_the_same_table(tmp_path, reference):
    for workers, chunk in ((1, 1000), (2, 1000), (2, 1700)):
        out = tmp_path / f"w{workers}-c{chunk}"
        res = run_distributed(_cfg(chunk), out, workers=workers)
        _equal(out, reference)
        m = read_manifest(out)
        assert len(m["chunks"]) == -(-N // chunk) and "default_rng([seed, i])" in m["seed_scheme"]
        assert res["dashboard"].startswith("http") and res["running"].history


def test_a_chunk_that_raises_is_said_the_rest_kept_and_resume_redoes_it(tmp_path, capsys, monkeypatch, reference):
    out = tmp_path / "c"
    monkeypatch.setenv("PNCAG_FAIL_CHUNK", "1000")
    argv = ["campaign", "--n", str(N), "--seed", "4", "--methods", "pncag", "--chunk", "1000", "--workers", "2",
            "--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "the chunk of encounters 1000-1999 failed: RuntimeError: injected fault" in err
    assert "--resume" in err and "Traceback" not in err
    assert sorted(read_manifest(out)["chunks"]) == ["0", "2000"]
    monkeypatch.delenv("PNCAG_FAIL_CHUNK")
    assert main(["campaign", "--resume", str(out)]) == 0
    _equal(out, reference)


def test_resuming_with_other_parameters_is_refused(tmp_path, capsys):
    out = tmp_path / "r"
    run_distributed(_cfg(1200, n=1200), out, workers=1)
    assert main(["campaign", "--resume", str(out), "--seed", "9"]) == 2
    assert "seed = 9 where the manifest has 4" in capsys.readouterr().err
    assert main(["campaign", "--n", "1200", "--seed", "4", "--methods", "pncag", "--workers", "1", "--out", str(out)]) == 2
    assert f"expected a folder without a campaign in it (or --resume {out})" in capsys.readouterr().err


def test_sigint_to_the_client_keeps_every_finished_chunk_and_resume_carries_on(tmp_path, reference):
    out = tmp_path / "s"
    cmd = [sys.executable, "-m", "pncag", "campaign", "--n", str(N), "--seed", "4", "--methods", "pncag",
           "--chunk", "400", "--workers", "1", "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 240
    while time.time() < deadline:
        if (out / MANIFEST).is_file() and len(json.loads((out / MANIFEST).read_text())["chunks"]) >= 1:
            break
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 2, err
    assert "interrupted with" in err and f"--resume {out}" in err and "Traceback" not in err
    done = read_manifest(out)["chunks"]
    assert 1 <= len(done) < 6
    for c in done.values():  # every chunk the manifest names is whole
        assert len(pd.read_parquet(out / c["file"])) == c["rows"]
    assert main(["campaign", "--resume", str(out)]) == 0
    _equal(out, reference)


def test_a_worker_killed_during_a_chunk_has_its_chunk_redone(tmp_path, reference):
    from dask.distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")
    client = Client(cluster)
    out = tmp_path / "k"
    box = {}
    worker = threading.Thread(target=lambda: box.update(
        res=run_distributed(_cfg(600), out, scheduler=cluster.scheduler_address)))
    worker.start()
    killed = None
    deadline = time.time() + 120
    while killed is None and time.time() < deadline:
        busy = [w for w, tasks in client.processing().items() if tasks]
        if busy:
            pid = client.run(os.getpid, workers=[busy[0]])[busy[0]]
            os.kill(pid, signal.SIGKILL)
            killed = pid
        time.sleep(0.05)
    worker.join(timeout=300)
    client.close()
    cluster.close()
    assert killed is not None and "res" in box
    _equal(out, reference)
