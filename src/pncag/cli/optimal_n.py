"""``pncag optimal-n``: optimal navigation constant: eqs. (33)-(34) and closed loop."""

from __future__ import annotations

from pathlib import Path

from ..experiments.reproduce import scenario_weight
from ..scenarios.cases import CASE_NAMES, paper_case
from ..scenarios.files import load_scenario
from ..sim.tuning import compare_optimal_gains
from ..model.options import DEFAULT_WEIGHT
from .common import print_json, say
from .options import add_guidance


NAME = "optimal-n"
HELP = "optimal navigation constant: eqs. (33)-(34) and closed loop"


def add_arguments(p) -> None:
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--case", choices=CASE_NAMES, help="one of the paper's cases")
    where.add_argument("file", type=Path, nargs="?", metavar="FILE.toml", help="a scenario file")
    add_guidance(p, ("weight", "safety_radius"), defaults={"weight": f"the file's, else {DEFAULT_WEIGHT:g}",
                                                           "safety_radius": "the file's, else 1000"})
    p.add_argument("--json", action="store_true", help="print a JSON object")


def run(args) -> None:
    if args.case is not None:
        scenario = paper_case(args.case)
        label = f"case {args.case}"
    else:
        scenario = load_scenario(args.file)
        label = str(args.file)
    K = args.weight
    if K is None:
        K = scenario_weight(scenario)
        K = DEFAULT_WEIGHT if K is None else K
    scenario = scenario.with_options(safety_radius=args.safety_radius)
    say(f"{label}: solving (33)-(34) and minimising the closed-loop cost (19) for K = {K:g} ...")
    g = compare_optimal_gains(scenario.encounter, K, scenario.guidance, scenario.navigation, scenario.simulation)
    out = {
        "N_paper": g.N_paper,
        "theta_f_rad": g.theta_f,
        "mu": g.mu,
        "N_direct": g.N_direct,
        "K": g.K,
        "N_closed_form": g.N_closed_form,
        "residual_33_34": g.residual,
        "xi_0_rad": g.xi_0,
        "cost_paper": g.cost_paper,
        "cost_direct": g.cost_direct,
        "cost_closed_form": g.cost_closed_form,
        "N_direct_on_bound": g.N_direct_on_bound,
    }
    if args.json:
        print_json(out)
        return
    print(f"{label}, K = {g.K:g}")
    print(f"  eqs. (33)-(34):   N = {g.N_paper:.6f}  theta_f = {g.theta_f:.6f} rad  mu = {g.mu:.6f}  residual = {g.residual:.1e}")
    if g.N_direct_on_bound:
        print(f"  closed-loop min:  none inside the search range; the cost still falls at its edge N = {g.N_direct:g}")
    else:
        print(f"  closed-loop min:  N = {g.N_direct:.6f}")
    print(f"  1 + 1/sqrt(1-K):  N = {g.N_closed_form:.6f}")
    print(f"  closed-loop cost (19): paper {g.cost_paper:.6g}, direct {g.cost_direct:.6g}, closed form {g.cost_closed_form:.6g}")
