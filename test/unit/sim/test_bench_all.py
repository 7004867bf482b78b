"""``bench all``: runs a benchmark with its defaults, keeps JSON and printout, writes the table."""
from __future__ import annotations

import json
import types

from ommp_ros1.bench import all as bench_all


def fake(fail: bool = False):
    def register(parser):
        parser.add_argument("--json")
        parser.add_argument("--runs", type=int, default=3)

    def run(args):
        print(f"runs {args.runs}")
        if fail:
            raise RuntimeError("broken bench")
        with open(args.json, "w") as stream:
            json.dump({"median_ms": 1.5, "cases": {"a": {"ok": True}}, "list": [1, 2]}, stream)
        return 0
    return types.SimpleNamespace(HELP="fake", register=register, run=run)


def test_one_benchmark_runs_with_its_defaults_and_is_tabled(tmp_path, capsys):
    ok = bench_all.run_one("fake", fake(), tmp_path)
    bad = bench_all.run_one("broken", fake(fail=True), tmp_path)
    assert ok["status"] == "ok" and bad["status"] == "failed" and "broken bench" in bad["error"]
    assert (tmp_path / "fake.txt").read_text() == "runs 3\n"
    page = bench_all.readme([ok, bad], tmp_path)
    assert "| fake | ok |" in page and "| broken | failed: RuntimeError: broken bench |" in page
    assert "| `median_ms` | 1.5 |" in page and "| `cases.a.ok` | True |" in page and "| `list[1]` | 2 |" in page
    assert "No figures" in page.split("## broken")[1]


def test_every_benchmark_module_is_found_but_not_itself():
    names = [name for name, _ in bench_all.modules()]
    assert {"sim", "deadlock"} <= set(names) and "all" not in names
    assert all(not n.startswith("_") for n in names)
