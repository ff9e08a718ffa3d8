"""What one Dask task costs on this machine, against what one campaign chunk costs: the basis of the default
chunk size (``pncag.distributed.chunk_size``, docs/campaign.md "On a Dask cluster").

    python tools/dask_task_cost.py [--tasks 2000] [--workers 2] [--encounters 2000]
    python tools/dask_task_cost.py --sweep 1000,2500,5000,10000,20000

Submits ``--tasks`` tasks that do nothing the way ``run_distributed`` submits its chunks (``submit`` then
``as_completed``, one thread per worker process) and times them, then flies one chunk of ``--encounters``
encounters of the bundled model with ``pncag`` and ``mvp`` on the same cluster; prints JSON with the cost per
task, the cost per encounter and the scheduler's share of a chunk of the default size. ``--sweep`` instead
flies one chunk of each size in this process (``pncag.campaign.fly_chunk``, after a warm-up) and prints a
JSON line per size with its encounters per second, overall and per stage.
"""

from __future__ import annotations

import argparse
import json
import time


def _nothing(i: int) -> int:
    return i


def main() -> None:
    from dask.distributed import Client, LocalCluster, as_completed

    from pncag.campaign import CampaignConfig
    from pncag.distributed import DEFAULT_CHUNK, _chunk_task
    from pncag.scenarios.encounter_model import bundled_model

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", type=int, default=2000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--encounters", type=int, default=2000)
    ap.add_argument("--sweep", metavar="N,N,...", help="chunk sizes to fly in this process")
    a = ap.parse_args()
    if a.sweep:
        sweep([int(x) for x in a.sweep.split(",")])
        return
    with LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=40) as cluster, Client(cluster) as client:
        for f in as_completed([client.submit(_nothing, -i - 1, pure=False) for i in range(50)]):  # warm
            f.result()
        t0 = time.perf_counter()
        for f in as_completed([client.submit(_nothing, i, pure=False) for i in range(a.tasks)]):
            f.result()
        per_task = (time.perf_counter() - t0) / a.tasks
        cfg = CampaignConfig(model=str(bundled_model()), n=a.encounters, seed=7, methods=("pncag", "mvp"),
                             chunk=a.encounters)
        client.submit(_chunk_task, cfg, 0, 200, pure=False).result()  # the workers' model and compiled code
        t1 = time.perf_counter()
        client.submit(_chunk_task, cfg, 0, a.encounters, pure=False).result()
        per_encounter = (time.perf_counter() - t1) / a.encounters
    print(json.dumps({
        "workers": a.workers, "tasks": a.tasks, "task_ms": round(1e3 * per_task, 3),
        "chunk_encounters": a.encounters, "encounter_ms_pncag_mvp": round(1e3 * per_encounter, 3),
        "scheduler_share_of_a_default_chunk": per_task / (per_task + DEFAULT_CHUNK * per_encounter),
    }, indent=2))


def sweep(sizes: list[int]) -> None:
    from pncag.campaign import CampaignConfig, fly_chunk
    from pncag.scenarios.encounter_model import bundled_model, read_model

    model = read_model(bundled_model())

    def cfg(n):
        return CampaignConfig(model=str(bundled_model()), n=n, seed=7, methods=("pncag", "mvp"), chunk=n)

    fly_chunk(cfg(200), model, 0, 200, {})  # compiled code and caches
    for n in sizes:
        timing: dict = {}
        t0 = time.perf_counter()
        fly_chunk(cfg(n), model, 0, n, timing)
        wall = time.perf_counter() - t0
        print(json.dumps({"chunk": n, "wall_s": round(wall, 2), "encounters_per_s": round(n / wall, 1),
                          **{k: round(n / v, 1) for k, v in timing.items() if v > 0}}), flush=True)


if __name__ == "__main__":
    main()
