"""``pncag bench``: the compiled engine against the NumPy loop and scipy solve_ivp on the same encounters."""

from __future__ import annotations

from .common import CliError, print_json, say

NAME = "bench"
HELP = "the compiled engine against the NumPy loop and scipy solve_ivp on the same encounters (or a campaign's throughput)"


def add_arguments(p) -> None:
    p.add_argument("--n", type=int, default=None, help="encounters for the engine (default 100000)")
    p.add_argument("--decision-cost", metavar="A,B,...", nargs="?", const="pncag,mvp,vo,daidalus",
                   help="instead, the cost of one decision of each method (default pncag,mvp,vo,daidalus) in the "
                        "NumPy loop, on --n generated conflicts in 2-D and in 3-D (--n default 40 here), against "
                        "PNCAG's in the same run")
    p.add_argument("--campaign", metavar="A,B,...", nargs="?", const="pncag,pncag-margin,pncag-robust,mvp,vo",
                   help="instead, a campaign's throughput: encounters/s of each method (default pncag,pncag-margin,"
                        "pncag-robust,mvp,vo) with perfect and ADS-B surveillance, on the engine a campaign flies it "
                        "on and on the NumPy loop, on the same cor_v1 encounters (--n, default 2000); then the "
                        "unequipped flight and the engine's methods together, against one after the other")
    p.add_argument("--envs", action="store_true",
                   help="instead, environment steps/s of pncag/Encounter-v0 (one and vector environments) against "
                        "bluesky-gym's HorizontalCREnv-v0 on a comparable task, in this run (needs pncag[envs]; "
                        "bluesky-gym from pncag[learn])")
    p.add_argument("--seconds", type=float, default=10.0, help="with --envs: seconds timed per row (default 10)")
    p.add_argument("--json", action="store_true", help="print a JSON object")


def _decision_cost(args) -> None:
    from ..experiments.decision_cost import decision_cost
    from ..policies.registry import resolve_list

    names = [m.name for m in resolve_list(args.decision_cost, "compare", "--decision-cost")]
    r = decision_cost(names, 40 if args.n is None else args.n, progress=lambda msg: say(msg))
    if args.json:
        print_json(r)
        return
    print(f"machine: {r['machine']}; {r['n']} generated conflicts per dimension, NumPy closed loop")
    print("| method | dimension | decisions | us per decision | vs PNCAG | us per second of flight | vs PNCAG |")
    print("|---|---|---|---|---|---|---|")
    for q in r["rows"]:
        print(f"| {q['method']} | {q['dimension']}-D | {q['decisions']} | {q['us_per_decision']:.3g} | "
              f"{q['decision_vs_pncag']:.3g}x | {q['us_per_flight_second']:.3g} | {q['flight_second_vs_pncag']:.3g}x |")


def _campaign(args) -> None:
    from ..experiments.campaign.bench import campaign_bench
    from ..policies.registry import resolve_list

    names = [m.name for m in resolve_list(args.campaign, "campaign", "--campaign")]
    n = 2000 if args.n is None else args.n
    if n < 20:
        raise CliError(f"--n: expected at least 20 encounters, found {n}")
    r = campaign_bench(names, n=n, loop_n=n, progress=lambda msg: say(msg))
    if args.json:
        print_json(r)
        return
    print(f"machine: {r['machine']}, numba threads: {r['threads']}; cor_v1, seed {r['seed']}, 90 s at dt = 0.1 s")
    print(f"building the encounters: {r['build_per_s']:.3g}/s; tracking: "
          + ", ".join(f"{k} {v:.3g}/s" for k, v in r["track_per_s"].items()))
    print("| method | surveillance | engine | encounters/s on it | NumPy loop, encounters/s | engine speed-up |")
    print("|---|---|---|---|---|---|")
    for q in r["rows"]:
        engine = "—" if q["engine"] is None else f"{q['engine']} ({q['n_engine']})"
        rate = "—" if q["engine_per_s"] is None else f"{q['engine_per_s']:.3g}"
        speedup = "—" if q["speedup"] is None else f"{q['speedup']:.0f}x"
        print(f"| {q['method']} | {q['surveillance']} | {engine} | {rate} | {q['loop_per_s']:.3g} ({q['n_loop']}) | "
              f"{speedup} |")
    if r["shared"]:
        print()
        print("the unequipped flight and the engine's methods: together (the flight before each method first "
              "acts flown once), and one after the other")
        print("| methods | surveillance | together, encounters/s | one after the other | speed-up |")
        print("|---|---|---|---|---|")
        for q in r["shared"]:
            print(f"| {', '.join(q['methods'])} | {q['surveillance']} | {q['shared_per_s']:.3g} | "
                  f"{q['alone_per_s']:.3g} | {q['speedup']:.2f}x |")


def _envs(args) -> None:
    import math

    if not (math.isfinite(args.seconds) and 0.1 <= args.seconds <= 600):
        raise CliError(f"--seconds: expected a time in [0.1, 600] s, found {args.seconds:g}")
    try:
        from ..envs.bench import run_env_benchmark
    except ImportError as exc:
        raise CliError(f"--envs: expected the environments' extra (pip install 'pncag[envs]'), found {exc}") from None
    r = run_env_benchmark(args.seconds, progress=lambda msg: say(msg))
    if args.json:
        print_json(r)
        return
    print(f"machine: {r['machine']}; {r['task']}; {r['seconds']:g} s a row")
    if "note" in r["reference"]:
        print(f"reference: {r['reference']['note']}")
    print("| environment | steps/s | simulated s per s | steps vs bluesky-gym |\n|---|---|---|---|")
    for q in r["rows"]:
        ratio = "—" if q["vs_reference"] is None else f"{q['vs_reference']:.3g}x"
        print(f"| {q['what']} | {q['steps_per_s']:.3g} | {q['sim_s_per_s']:.3g} | {ratio} |")


def run(args) -> None:
    from ..experiments.bench import run_benchmark

    chosen = [name for name, on in (("--campaign", args.campaign is not None),
                                    ("--decision-cost", args.decision_cost is not None), ("--envs", args.envs)) if on]
    if len(chosen) > 1:
        raise CliError(f"{', '.join(chosen)}: expected one of them, found {len(chosen)}")
    if args.envs:
        _envs(args)
        return
    if args.decision_cost is not None:
        _decision_cost(args)
        return
    if args.campaign is not None:
        _campaign(args)
        return
    if args.n is None:
        args.n = 100_000
    if args.n < 20:
        raise CliError(f"--n: expected at least 20 encounters, found {args.n}")
    # reference subsets: 20 loop and 3 solve_ivp encounters at the default --n, fewer for small runs
    r = run_benchmark(args.n, loop_subset=max(2, min(20, args.n // 5000)), ivp_subset=max(1, min(3, args.n // 30000)),
                      progress=lambda msg: say(msg))
    if args.json:
        print_json(r)
        return
    print(f"machine: {r['machine']}, numba threads: {r['threads']}")
    print(f"engine compile (or cache load): {r['compile_or_load_s']:.2f} s")
    print("| simulator | encounters | encounter-steps/s | engine speed-up |\n|---|---|---|---|")
    print(f"| batched engine (numba) | {r['n_engine']} | {r['engine_steps_per_s']:.3g} | 1 |")
    print(f"| NumPy closed loop, one encounter at a time | {r['n_loop']} | {r['loop_steps_per_s']:.3g} | {r['speedup_vs_loop']:.0f}x |")
    print(f"| scipy solve_ivp per encounter | {r['n_solve_ivp']} | {r['solve_ivp_steps_per_s']:.3g} | {r['speedup_vs_solve_ivp']:.0f}x |")
    print()
    print("| 3-D (cylinder 1000 m x 137.16 m) | encounters | encounter-steps/s | engine speed-up |\n|---|---|---|---|")
    print(f"| batched engine (numba), 3-D | {r['n_engine']} | {r['engine_3d_steps_per_s']:.3g} | 1 |")
    print(f"| NumPy closed loop, 3-D, side by side | {r['n_loop']} | {r['loop_3d_steps_per_s']:.3g} | {r['speedup_3d_vs_loop']:.0f}x |")
    print(f"3-D engine / 2-D engine, this run: {r['engine_3d_vs_2d']:.2f}; protection volumes entered in 3-D: "
          f"{r['engine_3d_los']} of {r['n_engine']}")
    print()
    print("| encounter model (cor_v1, ADS-B tracks) | encounters | encounters/s | engine speed-up |\n|---|---|---|---|")
    print(f"| engine on sampled trajectories | {r['n_model_engine']} | {r['model_engine_encounters_per_s']:.3g} | 1 |")
    print(f"| NumPy closed loop, side by side | {r['n_model_loop']} | {r['model_loop_encounters_per_s']:.3g} | "
          f"{r['speedup_model_vs_loop']:.0f}x |")
    print(f"peak RSS: {r['peak_rss_mb']:.0f} MB")
