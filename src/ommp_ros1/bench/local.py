"""``bench local``: solve times of the local NLP in closed loop, shipped set-up vs Ipopt.

For K = 0, 2, 5, 10 higher-priority neighbours, an ego robot drives a 20 m
straight path in open space while K neighbours cross it on straight lines
(random crossing point, time, angle and speed per episode, the same episodes
for every solver). Their predicted trajectories are exact and always in the
NLP (R is set beyond the scene, so the K-slot NLP is solved every time); the
ego's own plant is the simulator's. Each solve is warm-started from the
previous one, as in the node. Per solver and K it prints the solve time
median / p95 / max [ms] over all solves (CPU time of the solving thread, so
that other work on a shared machine does not count; wall-clock alongside, with
the number of solves later than the 0.2 s limit), the success rate (converged
and every constraint kept; the wall-clock limit is lifted for the run), the smallest planned distance
to any neighbour [m] (d0 = 0.65 m), the smallest executed distance at 5 ms,
and the median time of the rest of ``step`` (input preparation).

``--json FILE`` writes ``{"shipped": NAME, "solvers": {NAME: {"K": {"median_ms",
"p95_ms", "max_ms", "success", "min_distance_m"}}}}``.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import time
from pathlib import Path
from typing import Dict, List

import numpy as np

from ..config import from_dict, load_yaml
from ..local_planner.config import LocalPlannerConfig
from ..local_planner.controller import WheelCommandSource
from ..local_planner.cylinders import segment_distance
from ..local_planner.model import simulate
from ..local_planner.plan import SOLVED
from ..local_planner.planner import LocalPlanner
from ..local_planner.priority import TrajectoryObstacle
from ..local_planner.reference import ReferencePath

HELP = "local NLP solve times in closed loop for K = 0, 2, 5, 10 neighbours, shipped set-up vs Ipopt"

_COUNTS = (0, 2, 5, 10)
_YAML = Path(__file__).resolve().parents[3] / "config" / "local_planner.yaml"  # the nodes' set-up
_PATH = np.array([[0.0, 0.0], [20.0, 0.0]])


def register(parser: argparse.ArgumentParser) -> None:
    """Options of ``bench local``."""
    parser.add_argument("--episodes", type=int, default=2, help="episodes per K and solver (default 2)")
    parser.add_argument("--duration", type=float, default=10.0, help="seconds per episode (default 10)")
    parser.add_argument("--counts", type=int, nargs="+", default=list(_COUNTS), help="neighbour counts K")
    parser.add_argument("--no-jit", action="store_true",
                        help="skip the jit set-up (its first run compiles each NLP, ~1 min per K)")
    parser.add_argument("--seed", type=int, default=1, help="episode seed (default 1)")
    parser.add_argument("--json", metavar="FILE", help="write the figures as JSON")


def _neighbours(rng: np.random.Generator, count: int, duration: float) -> List[dict]:
    """Straight-line crossers: where and when they cross the ego's path, heading, speed."""
    out = []
    for _ in range(count):
        angle = rng.uniform(np.radians(25), np.radians(155)) * rng.choice([-1.0, 1.0])
        out.append({"cross": np.array([rng.uniform(3.0, 17.0), 0.0]), "t": rng.uniform(1.0, duration - 1.0),
                    "dir": np.array([np.cos(angle), np.sin(angle)]), "speed": rng.uniform(0.4, 1.2)})
    return out


def _position(n: dict, t: np.ndarray) -> np.ndarray:
    return n["cross"][None] + (np.asarray(t) - n["t"])[:, None] * n["speed"] * n["dir"][None]


def _episode(config: LocalPlannerConfig, movers: List[dict], duration: float) -> Dict[str, list]:
    """One closed-loop episode; returns per-solve figures."""
    planner = LocalPlanner(config, None, "ego")
    source = WheelCommandSource(config)
    reference = ReferencePath.from_arrays(_PATH)
    state, now = np.zeros(5), 0.0
    h = config.horizon
    ticks = int(round(h.control_hz / h.solve_hz))
    out: Dict[str, list] = {"solve": [], "wall": [], "rest": [], "ok": [], "planned": [], "executed": []}
    for _ in range(int(round(duration * h.solve_hz))):
        times = now + h.step_s * np.arange(h.matching_points + 1)
        obstacles = [TrajectoryObstacle(f"n{i}", times, _position(m, times), config.model.robot_radius_m, 1e6)
                     for i, m in enumerate(movers)]
        start = time.perf_counter()
        plan = planner.step(now, state, reference, obstacles)
        total = time.perf_counter() - start
        out["solve"].append(plan.extra.get("cpu_s", plan.solve_time_s))
        out["wall"].append(plan.solve_time_s)
        out["rest"].append(total - plan.solve_time_s)
        out["ok"].append(plan.status == SOLVED)
        if plan.status == SOLVED and obstacles:
            out["planned"].append(min(float(np.min(segment_distance(
                (plan.states[:, :2] - o.xy)[:-1], (plan.states[:, :2] - o.xy)[1:]))) for o in obstacles))
        source.set_plan(plan)
        for _ in range(ticks):
            vr, vl = source.command(now)
            state = simulate(state, vr, vl, 1.0 / h.control_hz, config.model)
            now += 1.0 / h.control_hz
            if movers:
                here = np.array([_position(m, np.array([now]))[0] for m in movers])
                out["executed"].append(float(np.min(np.hypot(*(here - state[:2]).T))))
    return out


def _setups(base: LocalPlannerConfig, jit: bool) -> Dict[str, LocalPlannerConfig]:
    """fatrop with and without jit, and Ipopt; no fallback solver, so each is measured alone."""
    def with_solver(**kw):
        return dataclasses.replace(base, solver=dataclasses.replace(base.solver, fallback="", **kw))

    setups = {}
    if jit:
        setups["fatrop-jit"] = with_solver(name="fatrop", jit=True)
    setups["fatrop"] = with_solver(name="fatrop", jit=False)
    setups["ipopt"] = with_solver(name="ipopt", jit=False)
    return setups


def _name(config: LocalPlannerConfig) -> str:
    return config.solver.name + ("-jit" if config.solver.jit else "")


def _figures(runs: List[Dict[str, list]]) -> dict:
    solve = np.array([v for r in runs for v in r["solve"]]) * 1e3
    wall = np.array([v for r in runs for v in r["wall"]]) * 1e3
    planned = [v for r in runs for v in r["planned"]]
    executed = [v for r in runs for v in r["executed"]]
    return {"median_ms": float(np.median(solve)), "p95_ms": float(np.percentile(solve, 95)),
            "max_ms": float(np.max(solve)), "success": float(np.mean([v for r in runs for v in r["ok"]])),
            "min_distance_m": float(min(planned)) if planned else None,  # None: no neighbour (K = 0)
            "_executed_m": float(min(executed)) if executed else None,
            "_rest_ms": float(np.median([v for r in runs for v in r["rest"]]) * 1e3), "_solves": int(solve.size),
            "_wall_median_ms": float(np.median(wall)), "_wall_p95_ms": float(np.percentile(wall, 95)),
            "_late": int(np.sum(wall > LocalPlannerConfig().horizon.solve_time_limit_s * 1e3))}


def _m(value) -> str:
    return f"{'-':>8}" if value is None else f"{value:>7.3f}m"


def run(args: argparse.Namespace) -> int:
    """Run the benchmark and print its figures."""
    logging.getLogger("ommp_ros1.local_planner").setLevel(logging.ERROR)
    base = from_dict(LocalPlannerConfig, load_yaml(_YAML), "local_planner") if _YAML.exists() \
        else LocalPlannerConfig()
    setups = _setups(base, not args.no_jit)
    results: Dict[str, Dict[str, dict]] = {name: {} for name in setups}
    print(f"shipped set-up ({_YAML.name if _YAML.exists() else 'defaults'}): {_name(base)}")
    print(f"N = {base.horizon.matching_points}, {args.episodes} episode(s) of {args.duration:.0f} s per K; "
          f"d0 = {2 * base.model.robot_radius_m + base.barrier.margin_m:.2f} m")
    print("solve times are the solving thread's CPU time (the machine may be shared); wall-clock in brackets")
    print(f"{'solver':>12} {'K':>3} {'solves':>6} {'median':>8} {'p95':>8} {'max':>8} {'success':>8} "
          f"{'planned':>8} {'executed':>8} {'rest':>6} {'(wall median / p95, late)':>26}")
    for k in args.counts:
        rng = np.random.default_rng(args.seed + 1000 * k)
        episodes = [_neighbours(rng, k, args.duration) for _ in range(args.episodes)]
        for name, cfg in setups.items():
            bar = dataclasses.replace(cfg.barrier, radius_m=1e3, max_obstacles=max(k, 0), slot_buckets=(k,))
            # No wall-clock limit here: on a shared machine other work would turn good
            # solves into "late" ones; lateness against 0.2 s is counted on its own.
            hor = dataclasses.replace(cfg.horizon, solve_time_limit_s=1e3)
            cfg_k = dataclasses.replace(cfg, barrier=bar, horizon=hor)
            fig = _figures([_episode(cfg_k, movers, args.duration) for movers in episodes])
            results[name][str(k)] = fig
            print(f"{name:>12} {k:>3} {fig['_solves']:>6} {fig['median_ms']:>6.2f}ms {fig['p95_ms']:>6.2f}ms "
                  f"{fig['max_ms']:>6.1f}ms {fig['success'] * 100:>7.1f}% {_m(fig['min_distance_m'])} "
                  f"{_m(fig['_executed_m'])} {fig['_rest_ms']:>4.1f}ms "
                  f"({fig['_wall_median_ms']:>6.2f} / {fig['_wall_p95_ms']:>6.2f} ms, {fig['_late']})", flush=True)
    shipped = _name(base) if _name(base) in results else "fatrop"
    for k in args.counts:
        for name in results:
            if name != "ipopt":
                ratio = results["ipopt"][str(k)]["median_ms"] / results[name][str(k)]["median_ms"]
                print(f"K = {k:>2}: Ipopt median / {name} median = {ratio:.2f}")
    if args.json:
        clean = {n: {k: {f: v for f, v in fig.items() if not f.startswith("_")} for k, fig in per.items()}
                 for n, per in results.items()}
        with open(args.json, "w", encoding="utf-8") as stream:
            json.dump({"shipped": shipped, "solvers": clean}, stream, indent=2)
    return 0
