"""``bench all``: every benchmark of the package with its defaults; figures to ``--out``.

For each module NAME of ``ommp_ros1.bench`` (except this one) it runs
``bench NAME --json OUT/NAME.json``, keeps what the module prints in
``OUT/NAME.txt``, and finally writes ``OUT/README.md``: one Markdown table per
benchmark with every figure of its JSON (nested keys joined by dots), plus how
long it took and whether it failed. A benchmark that fails does not stop the
others. ``make bench`` runs ``python -m ommp_ros1 bench all --out bench/results``.
"""
from __future__ import annotations

import argparse
import contextlib
import importlib
import io
import json
import pkgutil
import sys
import time
import traceback
from pathlib import Path
from typing import Any, Dict, List, Tuple

HELP = "run every benchmark with its defaults; JSON + a Markdown table in --out"

_MAX_ROWS = 400  # figures per benchmark in the README table (the JSON has them all)


def register(parser: argparse.ArgumentParser) -> None:
    """Options of ``bench all``."""
    parser.add_argument("--out", default="bench/results", help="folder for NAME.json, NAME.txt, README.md")
    parser.add_argument("--only", nargs="+", default=None, metavar="NAME", help="run only these benchmarks")


def modules() -> List[Tuple[str, Any]]:
    """(name, module) of every benchmark but this one, sorted by name."""
    from .. import bench
    out = []
    for info in sorted(pkgutil.iter_modules(bench.__path__), key=lambda m: m.name):
        if info.name.startswith("_") or info.name == "all":
            continue
        out.append((info.name, importlib.import_module(f"{bench.__name__}.{info.name}")))
    return out


class _Tee(io.TextIOBase):
    """Writes to the terminal and keeps a copy."""

    def __init__(self, stream) -> None:
        self.stream, self.copy = stream, io.StringIO()

    def write(self, text: str) -> int:
        self.stream.write(text)
        self.copy.write(text)
        return len(text)

    def flush(self) -> None:
        self.stream.flush()


def run_one(name: str, module: Any, out: Path) -> Dict[str, Any]:
    """Run one benchmark with its defaults; returns {"name", "status", "wall_s", "error"}."""
    parser = argparse.ArgumentParser(prog=f"bench {name}")
    module.register(parser)
    json_path = out / f"{name}.json"
    if json_path.exists():
        json_path.unlink()  # never report a previous run's figures as this one's
    tee = _Tee(sys.stdout)
    t0 = time.perf_counter()
    status, error = "ok", ""
    try:
        args = parser.parse_args(["--json", str(json_path)])
        with contextlib.redirect_stdout(tee):
            code = module.run(args)
        if code:
            status = f"exit {code}"
    except SystemExit as err:  # argparse or the module refused
        status, error = "failed", f"exit {err.code}"
    except Exception as err:  # noqa: BLE001 - one benchmark's crash must not stop the others
        status, error = "failed", "".join(traceback.format_exception_only(type(err), err)).strip()
        traceback.print_exc()
    (out / f"{name}.txt").write_text(tee.copy.getvalue())
    return {"name": name, "status": status, "wall_s": round(time.perf_counter() - t0, 1), "error": error}


def flatten(doc: Any, prefix: str = "") -> List[Tuple[str, Any]]:
    """(dotted key, scalar) pairs of a JSON document, depth first."""
    if isinstance(doc, dict):
        pairs = []
        for key, value in doc.items():
            pairs += flatten(value, f"{prefix}.{key}" if prefix else str(key))
        return pairs
    if isinstance(doc, list):
        pairs = []
        for i, value in enumerate(doc):
            pairs += flatten(value, f"{prefix}[{i}]")
        return pairs
    return [(prefix, doc)]


def readme(results: List[Dict[str, Any]], out: Path) -> str:
    """The Markdown page: an overview table, then each benchmark's figures."""
    lines = ["# Benchmark results", "", "Written by `python -m ommp_ros1 bench all` (`make bench`); each "
             "benchmark's printout is in NAME.txt, its figures in NAME.json.", "",
             "| benchmark | status | wall [s] |", "| --- | --- | --- |"]
    lines += [f"| {r['name']} | {r['status']}{': ' + r['error'] if r['error'] else ''} | {r['wall_s']} |"
              for r in results]
    for r in results:
        path = out / f"{r['name']}.json"
        lines += ["", f"## {r['name']}", ""]
        if not path.exists():
            lines.append("No figures (the benchmark wrote no JSON).")
            continue
        pairs = flatten(json.loads(path.read_text()))
        lines += ["| figure | value |", "| --- | --- |"]
        lines += [f"| `{k}` | {v} |" for k, v in pairs[:_MAX_ROWS]]
        if len(pairs) > _MAX_ROWS:
            lines.append(f"| ... | {len(pairs) - _MAX_ROWS} more in {path.name} |")
    return "\n".join(lines) + "\n"


def run(args: argparse.Namespace) -> int:
    """Run the benchmarks one after the other and write the README."""
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    chosen = [(n, m) for n, m in modules() if args.only is None or n in args.only]
    unknown = sorted(set(args.only or ()) - {n for n, _ in modules()})
    if unknown:
        raise SystemExit(f"unknown benchmark(s) {', '.join(unknown)}; known: "
                         f"{', '.join(n for n, _ in modules())}")
    results = []
    for name, module in chosen:
        print(f"== bench {name}", flush=True)
        results.append(run_one(name, module, out))
        (out / "README.md").write_text(readme(results, out))
    print(f"results in {out}/README.md")
    return 0 if all(r["status"] == "ok" for r in results) else 1
