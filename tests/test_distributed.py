"""Campaigns on Dask (the dask extra, installed by ``make test``): the same table whatever the cluster and the
chunking, and nothing lost or counted twice through an interrupted client, a killed worker and a chunk
that raises."""

from __future__ import annotations

import json
import shutil
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pncag.experiments.campaign import CampaignConfig, run_campaign
from pncag.cli import main
from pncag.experiments.campaign.runner import DEFAULT_CHUNK, MANIFEST, chunk_size, read_manifest, read_table, run_distributed
from pncag.scenarios.encounter_model import bundled_model

pytestmark = pytest.mark.engine

N = 2400
N_LONG = 7500  # chunks of 1,000 and of 7,000


def _cfg(chunk, n=N, seed=4):
    return CampaignConfig(model=str(bundled_model()), n=n, seed=seed, methods=("pncag",), chunk=chunk)


def _sorted(table):
    return table.sort_values(["surveillance", "method", "encounter"], kind="stable").reset_index(drop=True)


@pytest.fixture(scope="module")
def reference():
    """The campaign flown in this process, without Dask, in one chunk."""
    return _sorted(run_campaign(_cfg(N)).table)


def _equal(out, reference):
    got = read_table(out)
    assert got.shape == reference.shape
    pd.testing.assert_frame_equal(got[reference.columns], reference, check_exact=True)


def test_one_worker_or_two_and_chunks_of_1000_or_7000_give_the_same_table(tmp_path):
    reference = _sorted(run_campaign(_cfg(N_LONG, n=N_LONG)).table)
    for workers, chunk in ((1, 1000), (2, 1000), (2, 7000)):
        out = tmp_path / f"w{workers}-c{chunk}"
        res = run_distributed(_cfg(chunk, n=N_LONG), out, workers=workers)
        _equal(out, reference)
        m = read_manifest(out)
        assert len(m["chunks"]) == -(-N_LONG // chunk) and "default_rng([seed, i])" in m["seed_scheme"]
        assert res["dashboard"].startswith("http") and len(res["running"].history) == len(m["chunks"])
        assert m["runs"][0]["encounters"] == N_LONG and len(m["runs"][0]["worker_peak_rss_mb"]) == workers
        # a plain read of the chunk folder (pyarrow's dataset) is the same table
        pd.testing.assert_frame_equal(_sorted(pd.read_parquet(out / "chunks")), reference, check_exact=True)


def test_the_default_command_runs_on_dask_and_reports_what_the_in_process_run_reports(tmp_path, capsys):
    args = ["campaign", "--n", "600", "--seed", "5", "--methods", "pncag,mvp", "--surveillance", "perfect,adsb",
            "--json", "--chunk", "200"]
    assert main([*args, "--out", str(tmp_path / "dask")]) == 0
    out, err = capsys.readouterr()
    on_dask = json.loads(out)
    assert "Dask dashboard at http" in err and "campaign on Dask (" in err
    assert "600 of 600 encounters" in err and "pncag (perfect) RR" in err  # the running estimate, as it goes
    assert main([*args, "--out", str(tmp_path / "here"), "--in-process"]) == 0
    here = json.loads(capsys.readouterr().out)
    assert on_dask == here  # the same records, from the chunk files one group at a time
    d = tmp_path / "dask"
    full_dask = json.loads((d / "summary.json").read_text())
    full_here = json.loads((tmp_path / "here" / "summary.json").read_text())
    assert full_dask["methods"] == full_here["methods"] and full_dask["margins"] == full_here["margins"]
    report = (d / "report.md").read_text()
    assert "| pncag | adsb |" in report and "## How it ran" in report and "3 chunks of 200" in report
    assert "![The running estimate of the risk ratio" in report and "Peak resident memory: the client" in report
    for name in ("ratios.png", "effort.png", "delay.png", "separation_nmac.png", "running_risk.png"):
        assert (d / name).stat().st_size > 10_000
    running = full_dask["running"]  # chunk after chunk in the encounters' order
    assert [r["encounters"] for r in running if r["method"] == "pncag" and r["surveillance"] == "adsb"] == [
        200, 400, 600]
    pd.testing.assert_frame_equal(read_table(d), _sorted(pd.read_parquet(tmp_path / "here" / "results.parquet")),
                                  check_exact=True)
    # the report again from a finished campaign, nothing flown; and a folder holding one is not overwritten
    before = (d / "manifest.json").read_text()
    assert main(["campaign", "--resume", str(d), "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == on_dask and (d / "manifest.json").read_text() == before
    assert main([*args, "--out", str(tmp_path / "here")]) == 2
    assert "found " + str(tmp_path / "here" / "results.parquet") + " (an in-process campaign's)" in (
        capsys.readouterr().err)
    assert main([*args, "--out", str(d), "--in-process"]) == 2
    assert f"expected a folder without a Dask campaign in it, found {d / 'manifest.json'}" in capsys.readouterr().err


def test_without_the_dask_extra_the_campaign_flies_in_process_and_says_so(tmp_path, capsys, monkeypatch):
    import pncag.cli.campaign as C

    monkeypatch.setattr(C, "_dask_available", lambda: False)
    assert main(["campaign", "--n", "30", "--seed", "1", "--methods", "pncag", "--out", str(tmp_path / "a")]) == 0
    err = capsys.readouterr().err
    assert "the dask extra is not installed (pip install 'pncag[dask]'): flying in this process" in err
    assert (tmp_path / "a" / "results.parquet").is_file() and not (tmp_path / "a" / MANIFEST).exists()
    assert main(["campaign", "--n", "30", "--methods", "pncag", "--workers", "2", "--out", str(tmp_path / "b")]) == 2
    assert "expected the optional dask extra (pip install 'pncag[dask]')" in capsys.readouterr().err
    assert not (tmp_path / "b").exists()


def test_a_campaign_folder_moved_elsewhere_resumes_with_its_model_given_again(tmp_path, capsys):
    import shutil

    model = tmp_path / "cor.txt"
    shutil.copy(bundled_model(), model)
    out = tmp_path / "m"
    cfg = CampaignConfig(model=str(model), n=1200, seed=4, methods=("pncag",), chunk=600)
    assert run_distributed(cfg, out, workers=1)["encounters_flown"] == 1200
    moved = tmp_path / "elsewhere.txt"
    model.rename(moved)
    assert main(["campaign", "--resume", str(out)]) == 2
    assert f"expected the campaign's model file {model}, found no such file (give --model" in capsys.readouterr().err
    assert main(["campaign", "--resume", str(out), "--model", str(moved)]) == 0
    other = tmp_path / "other.txt"
    other.write_text(bundled_model().read_text() + "\n")
    assert main(["campaign", "--resume", str(out), "--model", str(other)]) == 2
    assert "expected the model file the campaign started with (SHA-256" in capsys.readouterr().err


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
    report = (out / "report.md").read_text()  # the command that started it, and the one that resumed it
    assert f"Command: `pncag {' '.join(argv)}`" in report and f"Resumed with `pncag campaign --resume {out}`" in report


def test_resuming_with_other_parameters_is_refused(tmp_path, capsys):
    out = tmp_path / "r"
    run_distributed(_cfg(1200, n=1200), out, workers=1)
    assert main(["campaign", "--resume", str(out), "--seed", "9"]) == 2
    assert "seed = 9 where the manifest has 4" in capsys.readouterr().err
    assert main(["campaign", "--n", "1200", "--seed", "4", "--methods", "pncag", "--workers", "1", "--out", str(out)]) == 2
    assert f"expected a folder without a campaign in it (or --resume {out})" in capsys.readouterr().err


def _sigint_as_from_a_terminal() -> None:
    """In the child before it runs: SIGINT unblocked and at its default disposition, whatever the test process
    hands down (a signal mask and an ignored SIGINT are inherited through exec; libraries loaded by earlier
    tests in the same process may have set either)."""
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _inherited_sigint() -> str:
    """What a child of this process inherits for SIGINT (its disposition and whether it is blocked), for the
    failure message."""
    probe = ("import signal; print(signal.getsignal(signal.SIGINT), "
             "signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, []))")
    return subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True).stdout


def test_sigint_to_the_client_keeps_every_finished_chunk_and_resume_carries_on(tmp_path, reference):
    out = tmp_path / "s"
    cmd = [sys.executable, "-m", "pncag", "campaign", "--n", str(N), "--seed", "4", "--methods", "pncag",
           "--chunk", "400", "--workers", "1", "--out", str(out)]
    env = {**os.environ, "PNCAG_CHUNK_SLEEP": "1.5"}  # each chunk waits first: the interrupt finds chunks left
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            preexec_fn=_sigint_as_from_a_terminal)
    deadline = time.time() + 240
    while time.time() < deadline:
        if (out / MANIFEST).is_file() and len(json.loads((out / MANIFEST).read_text())["chunks"]) >= 1:
            break
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    for _ in range(4):  # as a user presses Ctrl-C again if the first one went unseen
        try:
            _, err = proc.communicate(timeout=3)
            break
        except subprocess.TimeoutExpired:
            proc.send_signal(signal.SIGINT)
    else:
        _, err = proc.communicate(timeout=120)
    assert proc.returncode == 2, (err, _inherited_sigint())
    assert "interrupted with" in err and f"--resume {out}" in err and "Traceback" not in err
    done = read_manifest(out)["chunks"]
    assert 1 <= len(done) < 6
    for c in done.values():  # every chunk the manifest names is whole
        assert len(pd.read_parquet(out / c["file"])) == c["rows"]
    assert main(["campaign", "--resume", str(out)]) == 0
    _equal(out, reference)


def test_a_worker_killed_during_a_chunk_has_its_chunk_redone(tmp_path, reference, monkeypatch):
    from dask.distributed import Client, LocalCluster

    monkeypatch.setenv("PNCAG_CHUNK_SLEEP", "1.0")  # the workers inherit it: each chunk lasts long enough to kill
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


@given(n=st.integers(1, 10**8), workers=st.integers(1, 64))
def test_the_default_chunk_keeps_every_worker_busy_without_tiny_chunks(n, workers):
    c = chunk_size(n, workers)
    assert min(1000, n) <= c <= DEFAULT_CHUNK
    if n >= 4 * workers * 1000:  # room for four chunks per worker of 1,000 or more
        assert -(-n // c) >= 4 * workers
    assert chunk_size(n, workers, requested=7) == 7


def test_the_default_chunk_on_the_documented_cases():
    assert chunk_size(1_000_000, 2) == 2500 and chunk_size(10_000, 2) == 1250 and chunk_size(600, 2) == 600


def test_the_running_figure_draws_each_method_and_survives_zero_estimates():
    from pncag.output.figures import plot_running_risk

    history = [{"method": m, "surveillance": "perfect", "encounters": n, "risk_ratio": rr, "lo": 0.0, "hi": hi}
               for m, rows in (("pncag", [(1000, 0.0, float("inf")), (2000, 0.02, 0.5), (3000, 0.01, 0.2)]),
                               ("mvp", [(1000, 0.05, 0.9), (2000, 0.03, 0.4), (3000, 0.03, 0.2)]))
               for n, rr, hi in rows]
    fig = plot_running_risk(history)
    ax = fig.axes[0]
    assert ax.get_yscale() == "log" and ax.get_xscale() == "log"
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["pncag (perfect): 0.010", "mvp (perfect): 0.030"]
    assert 0 < ax.get_ylim()[0] <= 0.005


def test_the_local_workers_run_without_the_profiler_and_the_eager_malloc_trim_on_one_thread(monkeypatch):
    import dask.config
    from dask.distributed import Client, LocalCluster

    from pncag.experiments.campaign.runner import LOCAL_WORKER_CONFIG

    # a LocalCluster of Dask's default configuration, earlier in this process, leaves the variable in os.environ
    monkeypatch.delenv("MALLOC_TRIM_THRESHOLD_", raising=False)
    with dask.config.set(LOCAL_WORKER_CONFIG):
        cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0")
    with cluster, Client(cluster) as client:
        seen = client.run(lambda: (os.environ.get("MALLOC_TRIM_THRESHOLD_"), os.environ.get("OMP_NUM_THREADS"),
                                   dask.config.get("distributed.worker.profile.enabled"),
                                   __import__("numba").get_num_threads()))
    assert list(seen.values()) == [(None, "1", False, 1)]  # numba's kernels on one thread per worker


def test_a_short_campaign_without_an_nmac_writes_its_report(tmp_path):
    """No NMAC unequipped: no risk ratio to draw, and the report is written all the same (on resume too)."""
    out = tmp_path / "short"
    assert main(["campaign", "--n", "5", "--methods", "pncag", "--workers", "1", "--out", str(out)]) == 0
    assert (out / "report.md").is_file() and (out / "running_risk.png").is_file()
    assert main(["campaign", "--resume", str(out)]) == 0


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished campaign folder of 4 chunks of 120 encounters."""
    out = tmp_path_factory.mktemp("finished") / "c"
    run_distributed(_cfg(120, n=480), out, workers=1)
    return out


def _edit_manifest(**change):
    def edit(d, m):
        for k, v in change.items():
            if k == "parameters":
                m["parameters"].update(v)
            elif k == "chunk0":
                m["chunks"]["0"].update(v)
            else:
                m[k] = v
        (d / MANIFEST).write_text(json.dumps(m))
    return edit


def _chunk_file(d, m, start="120"):
    return d / m["chunks"][start]["file"]


REFUSED = [
    ("null", lambda d, m: (d / MANIFEST).write_text("null"), "expected a campaign manifest (a JSON object), found NoneType"),
    ("number", lambda d, m: (d / MANIFEST).write_text("42"), "expected a campaign manifest (a JSON object), found int 42"),
    ("chunks as a list", lambda d, m: _edit_manifest(chunks=list(m["chunks"].values()))(d, m),
     "expected 'chunks' to be an object of chunks by their first encounter, found list"),
    ("n of 480.0", _edit_manifest(parameters={"n": 480.0}), "expected the parameter 'n' to be a whole number, found 480.0"),
    ("n below the chunks done", _edit_manifest(parameters={"n": 200}),
     "chunk '120': expected n = 80 encounters (the campaign's chunking), found 120"),
    ("a path outside the folder", _edit_manifest(chunk0={"file": "../elsewhere.parquet"}),
     "chunk '0': expected the file chunks/chunk-0000000000.parquet inside the folder, found '../elsewhere.parquet'"),
    ("rows edited", _edit_manifest(chunk0={"rows": 7}), "chunk '0': expected 120 rows (120 encounters, 1 runs each)"),
]


@pytest.mark.parametrize("name, edit, message", REFUSED, ids=[r[0] for r in REFUSED])
def test_resume_refuses_a_manifest_that_does_not_hold(tmp_path, finished, capsys, name, edit, message):
    d = tmp_path / "c"
    shutil.copytree(finished, d)
    edit(d, json.loads((d / MANIFEST).read_text()))
    before = {p: p.read_bytes() for p in d.rglob("*") if p.is_file()}
    assert main(["campaign", "--resume", str(d)]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err, err
    assert {p: p.read_bytes() for p in d.rglob("*") if p.is_file()} == before


REDONE = [
    ("a chunk without its file", lambda d, m: _chunk_file(d, m).unlink(), "is missing"),
    ("a cut chunk file", lambda d, m: _chunk_file(d, m).write_bytes(_chunk_file(d, m).read_bytes()[:500]),
     "cannot be read (ArrowInvalid)"),
    ("an empty chunk file", lambda d, m: _chunk_file(d, m).write_bytes(b""), "cannot be read (ArrowInvalid)"),
    ("another chunk's file", lambda d, m: shutil.copy(_chunk_file(d, m, "0"), _chunk_file(d, m)),
     "holds other encounters than 120-239"),
]


@pytest.mark.parametrize("name, edit, message", REDONE, ids=[r[0] for r in REDONE])
def test_resume_flies_a_damaged_chunk_again(tmp_path, finished, capsys, name, edit, message):
    d = tmp_path / "c"
    shutil.copytree(finished, d)
    edit(d, json.loads((d / MANIFEST).read_text()))
    assert main(["campaign", "--resume", str(d)]) == 0
    err = capsys.readouterr().err
    assert f"chunks/chunk-0000000120.parquet {message}: its encounters 120-239 are flown again" in err, err
    pd.testing.assert_frame_equal(read_table(d), read_table(finished), check_exact=True)


def test_the_workers_fly_the_methods_of_a_method_file(tmp_path, capsys):
    """A method file's variant reaches the Dask workers (each reads the file again), is flown as its
    options say, and a resume keeps the file."""
    methods = tmp_path / "methods.toml"
    methods.write_text('[methods.pncag-n5]\nbase = "pncag"\noptions = {nav_constant = 5.0}\n')
    out = tmp_path / "f"
    argv = ["campaign", "--n", "240", "--seed", "4", "--methods", "pncag,pncag-n5", "--method-file", str(methods),
            "--chunk", "120", "--workers", "2", "--out", str(out)]
    assert main(argv) == 0
    t = read_table(out)
    assert list(dict.fromkeys(t["method"])) == ["pncag", "pncag-n5"]
    # flown in this process, pncag at N = 5 is what the workers flew under the variant's name
    direct = run_campaign(CampaignConfig(model=str(bundled_model()), n=240, seed=4, methods=("pncag",),
                                         nav_constant=5.0, chunk=240)).table
    mine = t[t["method"] == "pncag-n5"].sort_values("encounter")
    np.testing.assert_array_equal(mine["min_separation_m"].to_numpy(),
                                  direct.sort_values("encounter")["min_separation_m"].to_numpy())
    assert not np.array_equal(mine["min_separation_m"].to_numpy(),
                              t[t["method"] == "pncag"].sort_values("encounter")["min_separation_m"].to_numpy())
    assert read_manifest(out)["parameters"]["method_files"] == [str(methods.resolve())]
    capsys.readouterr()
    assert main(["campaign", "--resume", str(out)]) == 0  # finished: the report written again, the file read again
