"""Campaigns on Dask: chunked, resumable, the same numbers whatever the cluster.

:func:`run_distributed` cuts a campaign (:class:`~pncag.experiments.campaign.CampaignConfig`) into chunks of
consecutive encounters and flies each one as a ``dask.distributed`` task (:func:`pncag.experiments.campaign.fly_chunk`,
the in-process campaign's own chunk), on a ``LocalCluster`` of ``workers`` processes or on a running
scheduler. The client writes each chunk's rows as one Parquet file, atomically (a temporary name, then a
rename), and records it in the manifest, ``DIR/manifest.json``, itself rewritten atomically after every
chunk: the campaign's parameters, the seed scheme, the model file's SHA-256 and the chunks done.

* **Nothing lost, nothing counted twice.** A chunk is done when its file is complete and the manifest
  names it; an interrupted run (SIGINT, a crash) leaves every finished chunk, and
  ``pncag campaign --resume DIR`` flies only the others. A worker killed during a chunk loses that task;
  the scheduler runs it again on another worker (``distributed``'s own rescheduling). A chunk whose task
  raises is reported with its encounters and the error, the others go on, and the run ends with code 2:
  ``--resume`` redoes it.
* **The same numbers whatever the cluster.** Each encounter's random streams derive from the campaign's
  seed and the encounter's index alone (``default_rng([seed, index])`` for the encounter,
  ``default_rng([seed, index, 1])`` for its surveillance noise), never from the chunk or the worker; the
  final table sorted by encounter is the same, bit for bit, for any chunk size and any number of workers.
* **The client never holds the whole table**: one chunk at a time, and the running counts
  (:class:`RunningSummary`) from which the summary, the ratios and their intervals come
  (:func:`pncag.experiments.campaign.summarize_campaign` on the chunk files, read a column set at a time).
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import os
import re
import signal
import threading
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from . import CampaignConfig, fly_chunk, throughput
from ...core.errors import InputError
from ...output import write_atomic, write_text_atomic
from ...risk import count_interval

__all__ = ["MANIFEST", "SEED_SCHEME", "CampaignInterrupted", "ChunkFailed", "RunningSummary", "chunk_size",
           "config_from_manifest", "format_estimate", "nmac_rows", "read_manifest", "read_table", "run_distributed",
           "running_from_folder", "summarize_folder", "write_folder_report"]

MANIFEST = "manifest.json"
SEED_SCHEME = ("encounter i: numpy.random.default_rng([seed, i]); its surveillance noise: "
               "numpy.random.default_rng([seed, i, 1]); independent of the chunk and the worker")
#: Encounters per chunk. A Dask task costs about 4 ms here and a chunk of 2,500 encounters about 10 s with
#: ``pncag`` and ``mvp`` (0.4 s with PNCAG alone), so the scheduler's share is under 1 %; larger chunks are
#: slower per encounter, as the NumPy loop's arrays outgrow the caches (docs/campaign.md, "On a Dask cluster")
DEFAULT_CHUNK = 2_500
#: The local workers' Dask configuration. Dask's statistical profiler (a stack sample every 10 ms) and its
#: ``MALLOC_TRIM_THRESHOLD_`` of 64 KiB (memory handed back to the system eagerly, so the NumPy loop's
#: temporaries are mapped again and again) made a one-worker campaign 11 % slower than the in-process run;
#: without them it is 3.5 % slower (docs/campaign.md, "On a Dask cluster"). BLAS and
#: OpenMP stay at one thread per worker, as Dask sets them, and so do numba's kernels: a worker per core
#: runs the engine's ``prange`` on one thread, not on as many threads as there are cores in each of them.
#: The workers of a running scheduler keep their own.
#: Seconds to wait for a scheduler given by its address.
CONNECT_TIMEOUT_S = 10.0

LOCAL_WORKER_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.nanny.pre-spawn-environ": {"OMP_NUM_THREADS": 1, "MKL_NUM_THREADS": 1, "OPENBLAS_NUM_THREADS": 1,
                                            "NUMBA_NUM_THREADS": 1},
}
_FAIL_ENV = "PNCAG_FAIL_CHUNK"  # fault injection for the tests: a chunk starting here raises
_SLOW_ENV = "PNCAG_CHUNK_SLEEP"  # and every chunk waits this many seconds first (an interrupt finds work left)


def default_workers() -> int:
    """Local Dask workers where none are asked for: one per core."""
    return max(1, os.cpu_count() or 1)


def dask_available() -> bool:
    """Whether the dask extra is installed (``pip install 'pncag[dask]'``)."""
    import importlib.util

    return importlib.util.find_spec("distributed") is not None


_ADDRESS = re.compile(r"tcp://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9][A-Za-z0-9.\-]*):([0-9]{1,5})")


def check_scheduler_address(address: str) -> None:
    """A scheduler's address: ``tcp://HOST:PORT`` with a port in 1..65535 (TLS and in-process addresses need
    certificates or a scheduler in this process, which a command line does not set up)."""
    m = _ADDRESS.fullmatch(address)
    if m is None or not 1 <= int(m.group(2)) <= 65535:
        raise InputError(f"expected an address tcp://HOST:PORT with a port in 1..65535, found {address!r}")


class CampaignInterrupted(InputError):
    """The run was interrupted; the finished chunks are kept and ``--resume`` carries on."""


class ChunkFailed(InputError):
    """Some chunks' tasks raised; the others are kept and ``--resume`` redoes these."""


def chunk_size(n: int, workers: int, requested: int | None = None) -> int:
    """The chunk size: ``requested``, or :data:`DEFAULT_CHUNK` made smaller where that would leave a worker
    idle (at least four chunks per worker while a chunk keeps 1,000 encounters, or ``n``, or more)."""
    if requested is not None:
        return int(requested)
    per = math.ceil(n / max(4 * workers, 1))
    return int(max(1, min(DEFAULT_CHUNK, max(per, min(1000, n)))))


def _sha256(path: str) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


#: The parameters added since the first manifests, and what a manifest without them was flown with: the
#: sampler's earlier rules, and no method file.
_BEFORE_RULES = {"empty": "uniform", "zero_bins": "uniform", "method_files": []}


def _parameters(cfg: CampaignConfig) -> dict:
    p = asdict(cfg)
    p["model"] = str(Path(cfg.model).resolve())
    p["methods"] = list(cfg.methods)
    p["surveillance"] = list(cfg.surveillance)
    p["method_files"] = list(cfg.method_files)
    return p


def _write_json_atomic(path: Path, obj) -> None:
    write_text_atomic(path, json.dumps(obj, indent=2, allow_nan=False))


def read_manifest(out_dir: Path) -> dict:
    """The manifest of a campaign folder, or an :class:`~pncag.core.errors.InputError` naming what is wrong."""
    path = Path(out_dir) / MANIFEST
    if not path.is_file():
        raise InputError(f"{out_dir}: expected a campaign folder with {MANIFEST}, found none")
    try:
        manifest = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"{path}: expected a campaign manifest (JSON), found: {exc}") from None
    if not isinstance(manifest, dict):
        raise InputError(f"{path}: expected a campaign manifest (a JSON object), found {type(manifest).__name__} "
                         f"{json.dumps(manifest)[:40]}")
    for key in ("parameters", "chunks", "seed_scheme", "model_sha256"):
        if key not in manifest:
            raise InputError(f"{path}: expected the key {key!r} in the manifest, found none")
    if not isinstance(manifest["chunks"], dict):
        raise InputError(f"{path}: expected 'chunks' to be an object of chunks by their first encounter, found "
                         f"{type(manifest['chunks']).__name__}")
    return manifest


def check_chunks(manifest: dict, cfg: CampaignConfig, out_dir: Path, say=None) -> list[str]:
    """Every chunk the manifest lists, held against the campaign (``--resume``): its entry (first encounter,
    count, file name inside ``chunks/``, rows) must be the one the campaign's chunking gives, or the resume is
    refused with the chunk's name. A chunk whose file is missing, unreadable, cut short, or holds other
    encounters than its own is dropped from the manifest, to be flown again. Returns the dropped chunks'
    descriptions."""
    path = Path(out_dir) / MANIFEST
    starts = set(range(0, cfg.n, cfg.chunk))
    per_encounter = len(cfg.methods) * len(cfg.surveillance)
    dropped = []
    for key, c in list(manifest["chunks"].items()):
        where = f"{path}: chunk {key!r}"
        if not isinstance(c, dict):
            raise InputError(f"{where}: expected an object with start, n, file and rows, found {type(c).__name__}")
        start = c.get("start")
        if not (isinstance(start, int) and not isinstance(start, bool) and str(start) == key and start in starts):
            raise InputError(f"{where}: expected a first encounter among the campaign's chunks (0, {cfg.chunk:,}, "
                             f"... below n = {cfg.n:,}) equal to its key, found {start!r}")
        n = min(cfg.chunk, cfg.n - start)
        if c.get("n") != n or isinstance(c.get("n"), bool) or not isinstance(c.get("n"), int):
            raise InputError(f"{where}: expected n = {n} encounters (the campaign's chunking), found {c.get('n')!r}")
        name = f"chunks/chunk-{start:010d}.parquet"
        if c.get("file") != name:
            raise InputError(f"{where}: expected the file {name} inside the folder, found {c.get('file')!r}")
        rows = n * per_encounter
        if c.get("rows") != rows:
            raise InputError(f"{where}: expected {rows} rows ({n} encounters, {per_encounter} runs each), found "
                             f"{c.get('rows')!r}")
        problem = _chunk_problem(Path(out_dir) / name, start, n, rows)
        if problem is not None:
            del manifest["chunks"][key]
            dropped.append(f"{name} ({problem})")
            if say is not None:
                say(f"campaign: {name} {problem}: its encounters {start}-{start + n - 1} are flown again")
    return dropped


def _chunk_problem(file: Path, start: int, n: int, rows: int) -> str | None:
    """What is wrong with a chunk file, or None: missing, unreadable, the wrong number of rows, or other
    encounters than ``start .. start + n - 1``, each ``rows // n`` times."""
    import pyarrow.parquet as pq

    if not file.is_file():
        return "is missing"
    try:
        enc = pq.read_table(file, columns=["encounter"]).column("encounter").to_numpy()
    except Exception as exc:  # noqa: BLE001 - any unreadable file: pyarrow raises several types
        return f"cannot be read ({type(exc).__name__})"
    if len(enc) != rows:
        return f"holds {len(enc)} rows where {rows} were written"
    counts = np.bincount(enc - start, minlength=n) if len(enc) and enc.min() >= start else None
    if counts is None or len(counts) != n or np.any(counts != rows // n):
        return f"holds other encounters than {start}-{start + n - 1}"
    return None


def check_resume(manifest: dict, cfg: CampaignConfig, out_dir: Path) -> None:
    """Refuse to resume with other parameters than the manifest's (or another model file)."""
    want = _parameters(cfg)
    have = {**_BEFORE_RULES, **manifest["parameters"]}
    # the model is compared by its SHA-256, not its path: a campaign folder may move to another machine
    diff = [k for k in sorted(set(want) | set(have)) if k != "model" and want.get(k) != have.get(k)]
    if diff:
        k = diff[0]
        raise InputError(f"{Path(out_dir) / MANIFEST}: expected the campaign's parameters to resume it, found "
                         f"{k} = {want.get(k)!r} where the manifest has {have.get(k)!r}"
                         + (f" (and {len(diff) - 1} more)" if len(diff) > 1 else ""))
    sha = _sha256(cfg.model)
    if sha != manifest["model_sha256"]:
        raise InputError(f"{cfg.model}: expected the model file the campaign started with (SHA-256 "
                         f"{manifest['model_sha256'][:12]}...), found another ({sha[:12]}...)")


def config_from_manifest(out_dir: Path, model: str | None = None) -> CampaignConfig:
    """The configuration a campaign folder was started with; ``model`` replaces the model file's path (the
    same file elsewhere: :func:`check_resume` compares its SHA-256)."""
    path = Path(out_dir) / MANIFEST
    p = read_manifest(out_dir)["parameters"]
    if not isinstance(p, dict):
        raise InputError(f"{path}: expected the campaign's parameters as an object, found {type(p).__name__}")
    p = {**_BEFORE_RULES, **p}
    for key in ("n", "seed", "chunk"):
        if key in p and (isinstance(p[key], bool) or not isinstance(p[key], int)):
            raise InputError(f"{path}: expected the parameter {key!r} to be a whole number, found {p[key]!r}")
    if model is not None:
        p["model"] = str(model)
    elif not isinstance(p.get("model"), str) or not Path(p["model"]).is_file():
        raise InputError(f"{path}: expected the campaign's model file {p.get('model')}, found no such file "
                         f"(give --model with the same file)")
    try:
        for key in ("methods", "surveillance", "method_files"):
            if key in p:
                p[key] = tuple(p[key])
        return CampaignConfig(**p)
    except (TypeError, ValueError, InputError) as exc:
        raise InputError(f"{path}: expected a campaign's parameters, found: {exc}") from None


def _chunk_task(cfg: CampaignConfig, start: int, n: int):
    """One chunk on a worker: its rows and the seconds per stage. The model is read once per process."""
    if os.environ.get(_FAIL_ENV) == str(start):
        raise RuntimeError(f"injected fault in the chunk starting at encounter {start}")
    if os.environ.get(_SLOW_ENV):
        time.sleep(float(os.environ[_SLOW_ENV]))
    model = _model(cfg.model)
    timing: dict = {}
    table = fly_chunk(cfg, model, start, n, timing)
    return table, timing


_MODELS: dict = {}


def _model(path: str):
    if path not in _MODELS:
        from ...scenarios.encounter_model import read_model

        _MODELS[path] = read_model(path)
    return _MODELS[path]


#: the columns the running estimate of the risk ratio counts
RUNNING_COLUMNS = ["method", "surveillance", "nmac", "nmac_unequipped"]


@dataclass
class RunningSummary:
    """The counts of a campaign so far, per (method, surveillance): enough for the risk ratio and its
    interval after every chunk (:func:`pncag.risk.count_interval`), never the table."""

    counts: dict = field(default_factory=dict)
    history: list = field(default_factory=list)

    def add(self, table: pd.DataFrame) -> None:
        for (m, s), g in table.groupby(["method", "surveillance"], sort=False):
            c = self.counts.setdefault((m, s), {"n": 0, "nmac": 0, "nmac_unequipped": 0})
            c["n"] += len(g)
            c["nmac"] += int(g["nmac"].sum())
            c["nmac_unequipped"] += int(g["nmac_unequipped"].sum())

    def snapshot(self) -> list[dict]:
        """The risk ratio with its 95 % interval of each method now, recorded in :attr:`history`."""
        rows = []
        for (m, s), c in self.counts.items():
            n, ke, ku = c["n"], c["nmac"], c["nmac_unequipped"]
            (lo, hi), _ = count_interval(ke, ku, n)
            rows.append({"method": m, "surveillance": s, "encounters": n,
                         "risk_ratio": ke / ku if ku else math.nan, "lo": lo, "hi": hi})
        self.history.extend(rows)
        return rows


def read_table(out_dir: Path, columns=None) -> pd.DataFrame:
    """The per-encounter table of a campaign folder (every chunk file the manifest names), sorted by
    surveillance, method and encounter; ``columns`` reads only those."""
    files = _chunk_files(out_dir)
    table = pd.concat([pd.read_parquet(f, columns=columns) for f in files], ignore_index=True)
    keys = [k for k in ("surveillance", "method", "encounter") if k in table.columns]
    return table.sort_values(keys, kind="stable").reset_index(drop=True)


def run_distributed(cfg: CampaignConfig, out_dir: Path, *, workers: int = 2, scheduler: str | None = None,
                    resume: bool = False, progress: Callable[[int, int, float, list], None] | None = None,
                    say: Callable[[str], None] | None = None, command: str | None = None) -> dict:
    """Fly ``cfg`` on Dask into ``out_dir`` (see the module docs); returns ``{"manifest", "running",
    "wall_s", "encounters_per_s", "dashboard", "worker_peak_rss_mb", "encounters_flown"}`` of this run (the
    manifest holds the seconds per stage over every run).

    ``progress(encounters_done, encounters_total, rate, estimate)`` after every chunk, ``estimate`` the running
    risk ratios with their intervals (:meth:`RunningSummary.snapshot`); ``say`` gets the dashboard's address
    and the failures. ``command``, the command line that started the campaign, goes in the manifest (the
    report's), and those that resumed it in its list of runs.
    """
    try:
        from dask.distributed import as_completed
    except ImportError as exc:  # pragma: no cover - the dask extra is installed by make test
        raise ImportError(f"campaign on Dask: expected the optional dask extra (pip install 'pncag[dask]'), "
                          f"found: {exc}") from None
    out_dir = Path(out_dir)
    manifest_path = out_dir / MANIFEST
    if resume:
        manifest = read_manifest(out_dir)
        check_resume(manifest, cfg, out_dir)
        if check_chunks(manifest, cfg, out_dir, say):
            _write_json_atomic(manifest_path, manifest)
    else:
        if manifest_path.exists():
            raise InputError(f"{out_dir}: expected a folder without a campaign in it (or --resume {out_dir}), "
                             f"found {MANIFEST}")
        manifest = {"version": 1, "parameters": _parameters(cfg), "seed_scheme": SEED_SCHEME,
                    "model_sha256": _sha256(cfg.model), "command": command, "chunks": {},
                    "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    starts = list(range(0, cfg.n, cfg.chunk))
    todo = [s for s in starts if str(s) not in manifest["chunks"]]
    running = RunningSummary()
    for f in _sorted_chunk_files(out_dir, manifest):  # what earlier runs finished
        running.add(pd.read_parquet(f, columns=RUNNING_COLUMNS))
    done = sum(c["n"] for c in manifest["chunks"].values())
    if done and running.counts:
        running.snapshot()
    failed: list[str] = []
    worker_peak_mb: list[float] = []
    t0 = time.perf_counter()
    flown = 0
    dashboard = None
    if todo:
        cluster = client = None
        try:
            cluster, client = _connect(workers, scheduler)
            # the folder is written only once the cluster is there: a scheduler that cannot be reached
            # leaves nothing behind
            (out_dir / "chunks").mkdir(parents=True, exist_ok=True)
            if not resume:
                _write_json_atomic(manifest_path, manifest)
            dashboard = client.dashboard_link
            if say is not None:
                say(f"campaign: Dask dashboard at {dashboard}")
            futures = {client.submit(_chunk_task, cfg, s, min(cfg.chunk, cfg.n - s),
                                     key=f"pncag-chunk-{s}-{cfg.seed}", retries=0, pure=False): s for s in todo}
            for fut in as_completed(futures):
                s = futures[fut]
                n = min(cfg.chunk, cfg.n - s)
                try:
                    table, chunk_timing = fut.result()
                except Exception as exc:  # noqa: BLE001 - a chunk's task raised: said, the others go on
                    failed.append(f"encounters {s}-{s + n - 1}: {type(exc).__name__}: {exc}")
                    if say is not None:
                        say(f"campaign: the chunk of encounters {s}-{s + n - 1} failed: {type(exc).__name__}: "
                            f"{exc}")
                    continue
                name = f"chunks/chunk-{s:010d}.parquet"
                # written under a hidden temporary name, which pyarrow's dataset reader skips in DIR/chunks
                write_atomic(out_dir / name, lambda tmp, table=table: table.to_parquet(tmp, index=False))
                manifest["chunks"][str(s)] = {"start": s, "n": n, "file": name, "rows": int(len(table))}
                timing = manifest.setdefault("timing", {})  # seconds per stage over every run's chunks
                for k, v in chunk_timing.items():
                    timing[k] = timing.get(k, 0.0) + v
                _write_json_atomic(manifest_path, manifest)
                running.add(table[RUNNING_COLUMNS])
                estimate = running.snapshot()
                del table
                done += n
                flown += n
                if progress is not None:
                    progress(done, cfg.n, flown / max(time.perf_counter() - t0, 1e-9), estimate)
            try:
                worker_peak_mb = sorted(client.run(_peak_rss_mb).values())
            except Exception:  # noqa: BLE001 - a measurement only; a worker may have left
                worker_peak_mb = []
        except KeyboardInterrupt:
            if not manifest_path.exists():
                raise CampaignInterrupted(f"{out_dir}: interrupted while the Dask cluster started, before "
                                          f"anything was written") from None
            _record_run(manifest, manifest_path, flown, time.perf_counter() - t0, command, workers, scheduler, [])
            kept = sum(c["n"] for c in manifest["chunks"].values())  # the manifest's count, whatever was under way
            raise CampaignInterrupted(f"{out_dir}: interrupted with {len(manifest['chunks'])} of {len(starts)} "
                                      f"chunks done ({kept:,} of {cfg.n:,} encounters), each kept whole; "
                                      f"pncag campaign --resume {out_dir} carries on") from None
        finally:
            _close_quietly(client, cluster)
    wall = time.perf_counter() - t0
    if failed:
        _record_run(manifest, manifest_path, flown, wall, command, workers, scheduler, worker_peak_mb)
        raise ChunkFailed(f"{out_dir}: {len(failed)} of {len(starts)} chunks failed ({'; '.join(failed[:3])}"
                          + ("; ..." if len(failed) > 3 else "") + f"); the other chunks are kept: "
                          f"pncag campaign --resume {out_dir} redoes these")
    if flown or "finished" not in manifest:
        manifest["finished"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    _record_run(manifest, manifest_path, flown, wall, command, workers, scheduler, worker_peak_mb)
    return {"manifest": manifest, "running": running, "wall_s": wall,
            "encounters_per_s": flown / wall if flown and wall > 0 else None, "dashboard": dashboard,
            "worker_peak_rss_mb": worker_peak_mb, "encounters_flown": flown}


def _connect(workers: int, scheduler: str | None):
    """A local cluster of ``workers`` processes, or a client of ``scheduler``: ``(cluster or None, client)``.
    The local workers ignore SIGINT (a Ctrl-C in a terminal reaches the whole process group: the client
    alone handles it) and log only critical messages (a task's failure reaches the client with its
    future)."""
    from dask.distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            return None, Client(scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"--scheduler: expected a Dask scheduler that answers at {scheduler} within "
                             f"{CONNECT_TIMEOUT_S:g} s, found none ({type(exc).__name__}: {exc})") from None
    import dask.config

    # the workers and multiprocessing's resource tracker inherit this as they start (restored below)
    warnings_before = os.environ.get("PYTHONWARNINGS")
    os.environ.setdefault("PYTHONWARNINGS", "ignore::UserWarning:multiprocessing.resource_tracker")
    cluster = None
    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.getsignal(signal.SIGINT) if main_thread else None
    # the worker processes start with SIGINT ignored, as it is here while they start: an ignored signal stays
    # ignored across exec, and Python keeps it so. (A Ctrl-C in those seconds is not seen by the client either;
    # the next one is.) Workers started later, after one is lost, ignore it once the plugin reaches them.
    if main_thread:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        try:
            with dask.config.set(LOCAL_WORKER_CONFIG):
                cluster = LocalCluster(n_workers=int(workers), threads_per_worker=1, processes=True,
                                       dashboard_address=":0", silence_logs=logging.CRITICAL)
        finally:
            if main_thread:
                signal.signal(signal.SIGINT, previous)
            if warnings_before is None:
                os.environ.pop("PYTHONWARNINGS", None)
        client = Client(cluster)
        client.register_plugin(_ignore_sigint_plugin(), name="pncag-ignore-sigint")
        return cluster, client
    except BaseException:
        _close_quietly(None, cluster)
        raise


def _ignore_sigint_plugin():
    from distributed.diagnostics.plugin import WorkerPlugin

    class IgnoreSigint(WorkerPlugin):
        """A worker plugin: the worker ignores SIGINT. A Ctrl-C in a terminal reaches the whole process
        group; the client alone handles it, and closes the workers."""

        def setup(self, worker) -> None:
            import threading

            if threading.current_thread() is threading.main_thread():
                signal.signal(signal.SIGINT, signal.SIG_IGN)

    return IgnoreSigint()


def _close_quietly(client, cluster) -> None:
    """Close the client and the local cluster; a Ctrl-C meanwhile is ignored until they are closed."""
    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.getsignal(signal.SIGINT) if main_thread else None
    if main_thread:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    finally:
        if main_thread:
            signal.signal(signal.SIGINT, previous)


def _record_run(manifest: dict, path: Path, flown: int, wall: float, command, workers, scheduler, peaks) -> None:
    """Add a run that flew chunks to the manifest's ``runs`` (its encounters, wall time, command, workers and
    their peak memory), and write the manifest."""
    if flown:
        manifest.setdefault("runs", []).append({
            "encounters": flown, "wall_s": round(wall, 3), "command": command,
            "workers": None if scheduler else int(workers), "scheduler": scheduler, "worker_peak_rss_mb": peaks})
    _write_json_atomic(path, manifest)


def _peak_rss_mb() -> float:
    """This process's peak resident memory [MB] (on a worker, through ``Client.run``)."""
    import resource
    import sys

    kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return round(kb / (1024 * 1024 if sys.platform == "darwin" else 1024), 1)


#: the columns the summary reads, one (method, surveillance) group at a time
SUMMARY_COLUMNS = ["method", "surveillance", "encounter", "weight", "nmac", "nmac_unequipped", "lowc",
                   "lowc_unequipped", "los", "los_unequipped", "effort_mps", "delay_s", "avoidance_entries"]
#: the columns of the separation figure, read for the encounters that were NMACs unequipped
SEPARATION_COLUMNS = ["method", "surveillance", "encounter", "nmac_unequipped", "min_horizontal_separation_m",
                      "min_h_unequipped_m"]


def _sorted_chunk_files(out_dir: Path, manifest: dict) -> list[Path]:
    """The chunk files the manifest names, in the encounters' order."""
    return [Path(out_dir) / c["file"] for c in sorted(manifest["chunks"].values(), key=lambda c: c["start"])]


def _chunk_files(out_dir: Path) -> list[Path]:
    """The chunk files of a campaign folder, in the encounters' order; at least one."""
    files = _sorted_chunk_files(out_dir, read_manifest(out_dir))
    if not files:
        raise InputError(f"{out_dir}: expected at least one finished chunk, found none")
    return files


def summarize_folder(out_dir: Path, cfg: CampaignConfig) -> list[dict]:
    """:func:`pncag.experiments.campaign.summarize_campaign` of a campaign folder, read one (method, surveillance)
    group and :data:`SUMMARY_COLUMNS` at a time: the same records as the whole table's, in the same order,
    while the client holds one group's columns, never the table."""
    import pyarrow.dataset as ds

    from . import summarize_campaign

    data = ds.dataset([str(f) for f in _chunk_files(out_dir)], format="parquet")
    out = []
    for surveillance in cfg.surveillance:
        for method in cfg.methods:
            flt = (ds.field("method") == method) & (ds.field("surveillance") == surveillance)
            group = data.to_table(columns=SUMMARY_COLUMNS, filter=flt).to_pandas()
            out.extend(summarize_campaign(group, seed=cfg.seed))
            del group
    return out


def nmac_rows(out_dir: Path) -> pd.DataFrame:
    """The rows of the encounters that were NMACs unequipped (:data:`SEPARATION_COLUMNS`), for the
    separation figure."""
    import pyarrow.dataset as ds

    data = ds.dataset([str(f) for f in _chunk_files(out_dir)], format="parquet")
    return data.to_table(columns=SEPARATION_COLUMNS, filter=ds.field("nmac_unequipped")).to_pandas()


def running_from_folder(out_dir: Path) -> list[dict]:
    """The running estimate of the risk ratio, chunk after chunk in the encounters' order (the figure of
    the report): the same whatever the cluster, the order the chunks finished in and the resumes."""
    running = RunningSummary()
    for f in _chunk_files(out_dir):
        running.add(pd.read_parquet(f, columns=RUNNING_COLUMNS))
        running.snapshot()
    return running.history


def format_estimate(rows: list[dict]) -> str:
    """``method (surveillance) RR [lo, hi]`` for each running estimate, for the progress lines."""
    def one(r):
        if not math.isfinite(r["risk_ratio"]):
            return f"{r['method']} ({r['surveillance']}) RR -"
        hi = f"{r['hi']:.3f}" if math.isfinite(r["hi"]) else "inf"
        return f"{r['method']} ({r['surveillance']}) RR {r['risk_ratio']:.3f} [{r['lo']:.3f}, {hi}]"
    return "; ".join(one(r) for r in rows)


def write_folder_report(out_dir: Path, cfg: CampaignConfig, res: dict,
                        command: str | None = None) -> tuple[list[Path], list[dict]]:
    """The report of a campaign folder after :func:`run_distributed`: the in-process campaign's figures,
    ``summary.json`` and ``report.md`` (:func:`pncag.experiments.campaign.write_report`), with the running estimate of
    the risk ratio against the encounters flown, and how it ran (workers, chunks, rate, memory). Returns the
    files written and the summary (:func:`summarize_folder`)."""
    from . import campaign_margins, write_report

    out_dir = Path(out_dir)
    manifest = res["manifest"]
    summary = summarize_folder(out_dir, cfg)
    runs = manifest.get("runs", [])
    wall = sum(r["wall_s"] for r in runs)
    rate = sum(r["encounters"] for r in runs) / wall if wall > 0 else None
    client_mb = _peak_rss_mb()
    worker_mb = max((m for r in runs for m in r.get("worker_peak_rss_mb", [])), default=None)
    where = "; ".join(f"{r['encounters']:,} encounters in {r['wall_s']:.1f} s on "
                      + (f"{r['workers']} local workers" if r["workers"] else f"the scheduler {r['scheduler']}")
                      for r in runs) or "no run recorded"
    run_lines = [
        "## How it ran",
        "",
        f"On Dask (`pncag.experiments.campaign.runner`): {len(manifest['chunks'])} chunks of {cfg.chunk:,} encounters, one task "
        f"and one Parquet file each (`chunks/`), listed in `manifest.json`. Runs: {where}"
        + (f"; {rate:,.0f} encounters per second overall." if rate else "."),
        "",
        f"Peak resident memory: the client {client_mb:,.0f} MB"
        + (f", the largest worker {worker_mb:,.0f} MB" if worker_mb else "")
        + ". The client holds one chunk's rows at a time, then one (method, surveillance) group's "
        f"{len(SUMMARY_COLUMNS)} summary columns, never the whole table.",
        "",
        f"Seed scheme: {manifest['seed_scheme']}.",
        "",
    ]
    extra = {"dask": {"chunks": len(manifest["chunks"]), "chunk": cfg.chunk, "runs": runs,
                      "encounters_per_s": rate, "client_peak_rss_mb": client_mb, "worker_peak_rss_mb": worker_mb}}
    command = manifest.get("command") or command  # the command that started it, where the manifest has it
    resumed = [r["command"] for r in runs[1:] if r.get("command")]
    if resumed:
        run_lines[2:2] = ["Resumed with " + ", ".join(f"`{c}`" for c in resumed) + ".", ""]
    names = write_report(out_dir, cfg, summary, nmac_rows(out_dir), margins=campaign_margins(cfg),
                         throughput=throughput(cfg, manifest["timing"]) if manifest.get("timing") else {},
                         elapsed_s=wall,
                         command=command, running=running_from_folder(out_dir), run_lines=run_lines, extra=extra)
    return [out_dir / n for n in names], summary
