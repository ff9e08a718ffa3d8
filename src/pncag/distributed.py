"""Campaigns on Dask: chunked, resumable, the same numbers whatever the cluster.

:func:`run_distributed` cuts a campaign (:class:`~pncag.campaign.CampaignConfig`) into chunks of
consecutive encounters and flies each one as a ``dask.distributed`` task (:func:`pncag.campaign.fly_chunk`,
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
  (:func:`pncag.campaign.summarize_campaign` on the chunk files, read a column set at a time).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from .campaign import CampaignConfig, fly_chunk, throughput
from .core.errors import InputError
from .risk import count_interval

__all__ = ["MANIFEST", "SEED_SCHEME", "CampaignInterrupted", "ChunkFailed", "RunningSummary", "chunk_size",
           "read_manifest", "read_table", "run_distributed"]

MANIFEST = "manifest.json"
SEED_SCHEME = ("encounter i: numpy.random.default_rng([seed, i]); its surveillance noise: "
               "numpy.random.default_rng([seed, i, 1]); independent of the chunk and the worker")
#: Encounters per chunk: a Dask task costs about 2 ms here, a chunk of this many about a second per
#: method on the engine and a minute on the NumPy loop
DEFAULT_CHUNK = 20_000
_FAIL_ENV = "PNCAG_FAIL_CHUNK"  # fault injection for the tests: a chunk starting here raises


class CampaignInterrupted(InputError):
    """The run was interrupted; the finished chunks are kept and ``--resume`` carries on."""


class ChunkFailed(InputError):
    """Some chunks' tasks raised; the others are kept and ``--resume`` redoes these."""


def chunk_size(n: int, workers: int, requested: int | None = None) -> int:
    """The chunk size: ``requested``, or :data:`DEFAULT_CHUNK` made smaller where that would leave a worker
    idle (at least four chunks per worker while a chunk keeps 1,000 encounters or more)."""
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


def _parameters(cfg: CampaignConfig) -> dict:
    p = asdict(cfg)
    p["model"] = str(Path(cfg.model).resolve())
    p["methods"] = list(cfg.methods)
    p["surveillance"] = list(cfg.surveillance)
    return p


def _write_json_atomic(path: Path, obj) -> None:
    tmp = path.with_name(path.name + f".part-{os.getpid()}")
    tmp.write_text(json.dumps(obj, indent=2, allow_nan=False))
    tmp.replace(path)


def read_manifest(out_dir: Path) -> dict:
    """The manifest of a campaign folder, or an :class:`~pncag.core.errors.InputError` naming what is wrong."""
    path = Path(out_dir) / MANIFEST
    if not path.is_file():
        raise InputError(f"{out_dir}: expected a campaign folder with {MANIFEST}, found none")
    try:
        manifest = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise InputError(f"{path}: expected a campaign manifest (JSON), found: {exc}") from None
    for key in ("parameters", "chunks", "seed_scheme", "model_sha256"):
        if key not in manifest:
            raise InputError(f"{path}: expected the key {key!r} in the manifest, found none")
    return manifest


def check_resume(manifest: dict, cfg: CampaignConfig, out_dir: Path) -> None:
    """Refuse to resume with other parameters than the manifest's (or another model file)."""
    want = _parameters(cfg)
    have = manifest["parameters"]
    diff = [k for k in sorted(set(want) | set(have)) if want.get(k) != have.get(k)]
    if diff:
        k = diff[0]
        raise InputError(f"{Path(out_dir) / MANIFEST}: expected the campaign's parameters to resume it, found "
                         f"{k} = {want.get(k)!r} where the manifest has {have.get(k)!r}"
                         + (f" (and {len(diff) - 1} more)" if len(diff) > 1 else ""))
    sha = _sha256(cfg.model)
    if sha != manifest["model_sha256"]:
        raise InputError(f"{cfg.model}: expected the model file the campaign started with (SHA-256 "
                         f"{manifest['model_sha256'][:12]}...), found another ({sha[:12]}...)")


def config_from_manifest(out_dir: Path) -> CampaignConfig:
    """The configuration a campaign folder was started with."""
    p = dict(read_manifest(out_dir)["parameters"])
    p["methods"] = tuple(p["methods"])
    p["surveillance"] = tuple(p["surveillance"])
    return CampaignConfig(**p)


def _chunk_task(cfg: CampaignConfig, start: int, n: int):
    """One chunk on a worker: its rows and the seconds per stage. The model is read once per process."""
    if os.environ.get(_FAIL_ENV) == str(start):
        raise RuntimeError(f"injected fault in the chunk starting at encounter {start}")
    model = _model(cfg.model)
    timing: dict = {}
    table = fly_chunk(cfg, model, start, n, timing)
    return table, timing


_MODELS: dict = {}


def _model(path: str):
    if path not in _MODELS:
        from .scenarios.encounter_model import read_model

        _MODELS[path] = read_model(path)
    return _MODELS[path]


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
    manifest = read_manifest(out_dir)
    files = [Path(out_dir) / c["file"] for c in sorted(manifest["chunks"].values(), key=lambda c: c["start"])]
    if not files:
        raise InputError(f"{out_dir}: expected at least one finished chunk, found none")
    table = pd.concat([pd.read_parquet(f, columns=columns) for f in files], ignore_index=True)
    keys = [k for k in ("surveillance", "method", "encounter") if k in table.columns]
    return table.sort_values(keys, kind="stable").reset_index(drop=True)


def run_distributed(cfg: CampaignConfig, out_dir: Path, *, workers: int = 2, scheduler: str | None = None,
                    resume: bool = False, progress: Callable[[int, int, float], None] | None = None,
                    say: Callable[[str], None] | None = None) -> dict:
    """Fly ``cfg`` on Dask into ``out_dir`` (see the module docs); returns ``{"manifest", "running",
    "timing", "wall_s", "encounters_per_s", "dashboard"}``.

    ``progress(encounters_done, encounters_total, rate)`` after every chunk; ``say`` gets the dashboard's
    address and the failures.
    """
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError as exc:  # pragma: no cover - the dask extra is installed by make test
        raise ImportError(f"campaign on Dask: expected the optional dask extra (pip install 'pncag[dask]'), "
                          f"found: {exc}") from None
    out_dir = Path(out_dir)
    (out_dir / "chunks").mkdir(parents=True, exist_ok=True)
    manifest_path = out_dir / MANIFEST
    if resume:
        manifest = read_manifest(out_dir)
        check_resume(manifest, cfg, out_dir)
    else:
        if manifest_path.exists():
            raise InputError(f"{out_dir}: expected a folder without a campaign in it (or --resume {out_dir}), "
                             f"found {MANIFEST}")
        manifest = {"version": 1, "parameters": _parameters(cfg), "seed_scheme": SEED_SCHEME,
                    "model_sha256": _sha256(cfg.model), "chunk": int(cfg.chunk), "chunks": {},
                    "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
        _write_json_atomic(manifest_path, manifest)
    starts = list(range(0, cfg.n, cfg.chunk))
    todo = [s for s in starts if str(s) not in manifest["chunks"]]
    running = RunningSummary()
    for c in sorted(manifest["chunks"].values(), key=lambda c: c["start"]):  # what earlier runs finished
        running.add(pd.read_parquet(out_dir / c["file"], columns=["method", "surveillance", "nmac",
                                                                  "nmac_unequipped"]))
    done = sum(c["n"] for c in manifest["chunks"].values())
    if done and running.counts:
        running.snapshot()
    timing: dict = {}
    failed: list[str] = []
    t0 = time.perf_counter()
    flown = 0
    cluster = None
    if scheduler is None:
        cluster = LocalCluster(n_workers=int(workers), threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=40)
        client = Client(cluster)
    else:
        client = Client(scheduler)
    dashboard = client.dashboard_link
    if say is not None:
        say(f"campaign: Dask dashboard at {dashboard}")
    try:
        futures = {client.submit(_chunk_task, cfg, s, min(cfg.chunk, cfg.n - s), key=f"pncag-chunk-{s}-{cfg.seed}",
                                 retries=0, pure=False): s for s in todo}
        for fut in as_completed(futures):
            s = futures[fut]
            n = min(cfg.chunk, cfg.n - s)
            try:
                table, chunk_timing = fut.result()
            except Exception as exc:  # noqa: BLE001 - a chunk's task raised: said, the others go on
                failed.append(f"encounters {s}-{s + n - 1}: {type(exc).__name__}: {exc}")
                if say is not None:
                    say(f"campaign: the chunk of encounters {s}-{s + n - 1} failed: {type(exc).__name__}: {exc}")
                continue
            name = f"chunks/chunk-{s:010d}.parquet"
            tmp = out_dir / (name + f".part-{os.getpid()}")
            table.to_parquet(tmp, index=False)
            tmp.replace(out_dir / name)
            manifest["chunks"][str(s)] = {"start": s, "n": n, "file": name, "rows": int(len(table))}
            _write_json_atomic(manifest_path, manifest)
            running.add(table[["method", "surveillance", "nmac", "nmac_unequipped"]])
            running.snapshot()
            for k, v in chunk_timing.items():
                timing[k] = timing.get(k, 0.0) + v
            del table
            done += n
            flown += n
            if progress is not None:
                progress(done, cfg.n, flown / max(time.perf_counter() - t0, 1e-9))
    except KeyboardInterrupt:
        raise CampaignInterrupted(f"{out_dir}: interrupted with {len(manifest['chunks'])} of {len(starts)} chunks "
                                  f"done ({done:,} of {cfg.n:,} encounters), each kept whole; "
                                  f"pncag campaign --resume {out_dir} carries on") from None
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    wall = time.perf_counter() - t0
    if failed:
        raise ChunkFailed(f"{out_dir}: {len(failed)} of {len(starts)} chunks failed ({'; '.join(failed[:3])}"
                          + ("; ..." if len(failed) > 3 else "") + f"); the other chunks are kept: "
                          f"pncag campaign --resume {out_dir} redoes these")
    manifest["finished"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    _write_json_atomic(manifest_path, manifest)
    return {"manifest": manifest, "running": running, "timing": timing, "wall_s": wall,
            "encounters_per_s": flown / wall if wall > 0 else None, "dashboard": dashboard,
            "throughput": throughput(cfg, timing) if timing else None}
