"""The local NLP's solvers: their options, and the jit-compiled libraries and their cache.

``make_solver`` gives the CasADi solver of one built NLP; with ``solver.jit`` the
NLP's functions are generated as C and compiled once per problem (``cache_dir``),
shared by every process that starts with the same problem.
"""
from __future__ import annotations

import fcntl
import logging
import math
import os
import subprocess
from pathlib import Path

import casadi as ca

from ..errors import SolverFailed
from .config import LocalPlannerConfig

LOG = logging.getLogger(__name__)
OPT_FLAG = "-O2"  # measured 16 % faster solves than -O1 at K = 10; compiles ~1.6x longer (once, cached)


def solver_options(name: str, equality: list, config: LocalPlannerConfig) -> dict:
    sc = config.solver
    limit = config.horizon.solve_time_limit_s
    if name == "fatrop":
        return {"expand": True, "print_time": False, "structure_detection": "auto",
                "equality": equality, "debug": False,
                "fatrop": {"print_level": 0, "max_iter": sc.max_iter, "mu_init": 1e-2,
                           "bound_push": 1e-4, "bound_frac": 1e-4, "tolerance": sc.tolerance,
                           "tol_acceptable": 1e-3, "acceptable_iter": 3}}
    ipopt = {"print_level": 0, "sb": "yes", "max_iter": sc.max_iter, "tol": sc.tolerance,
             "mu_strategy": "adaptive", "warm_start_init_point": "yes",
             "acceptable_tol": 1e-3, "acceptable_iter": 3}
    # An infinite limit (the simulator's deterministic budget) leaves only max_iter:
    # a wall-clock stop would make a solve's outcome depend on the machine's load.
    if math.isfinite(limit):
        ipopt["max_wall_time"] = limit
    return {"expand": True, "print_time": False, "ipopt": ipopt}


def make_solver(name: str, nlp: dict, equality: list, config: LocalPlannerConfig, key: str):
    opts = solver_options(name, equality, config)
    if not config.solver.jit or name != config.solver.name:  # the rarely used fallback is not compiled
        return ca.nlpsol(f"local_{name}", name, nlp, opts)
    library = _compiled(name, nlp, opts, key, config)
    opts.pop("expand")
    return ca.nlpsol(f"local_{name}", name, str(library), opts)


def cache_dir(config: LocalPlannerConfig) -> Path:
    """Directory that holds the compiled NLP libraries."""
    if config.solver.cache_dir:
        return Path(config.solver.cache_dir)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "ommp_ros1"


def _compiled(name: str, nlp: dict, opts: dict, key: str, config: LocalPlannerConfig) -> Path:
    """Generate C for the NLP's functions and compile it once; later calls reuse the library.

    The code is generated from a solver of the same plugin, since each plugin
    asks for its own set of derivative functions. A lock file makes the robots
    of a fleet that start together compile each library once between them.
    """
    folder = cache_dir(config)
    library = folder / f"local_nlp_{key}.so"
    if library.exists():
        return library
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / f"local_nlp_{key}.lock", "w", encoding="utf-8") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes
        if not library.exists():  # another process may have built it while we waited
            LOG.info("compiling the local NLP into %s (once; later starts reuse it)", library)
            _build_library(name, nlp, opts, folder, key, library)
    return library


def _build_library(name: str, nlp: dict, opts: dict, folder: Path, key: str, library: Path) -> None:
    gen = ca.nlpsol("gen", name, nlp, opts)
    source = folder / f"local_nlp_{key}_{os.getpid()}.c"
    here = os.getcwd()
    os.chdir(folder)  # CasADi writes generated code into the working directory only
    try:
        gen.generate_dependencies(source.name, {"with_header": False})
    finally:
        os.chdir(here)
    tmp = library.with_suffix(f".{os.getpid()}.so")
    cmd = ["gcc", OPT_FLAG, "-fPIC", "-shared", str(source), "-o", str(tmp), "-lm"]
    try:
        subprocess.run(cmd, check=True, capture_output=True, timeout=1200)
    except (OSError, subprocess.SubprocessError) as err:
        raise SolverFailed(f"cannot compile the local NLP ({source}): {err}", "jit") from err
    finally:
        source.unlink(missing_ok=True)
    os.replace(tmp, library)  # atomic: a reader never sees half a library
