"""``bench global`` runs on a small subset and writes the figures it prints (no timing asserted)."""
from __future__ import annotations

import json

from ommp_ros1.cli import main


def test_bench_global_writes_rows_clearances_and_tables(tmp_path, capsys):
    out = tmp_path / "g.json"
    assert main(["bench", "global", "--counts", "1,4", "--runs", "1", "--no-large", "--tables",
                 "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert [r["robots"] for r in doc["rows"]] == [1, 4]
    for row in doc["rows"]:
        assert row["planned"] == row["robots"] and not row["failed"]
        assert len(row["min_clearance_per_order_m"]) == 4
        # every order and the fitted curves keep the disc (0.35 m) off the obstacles
        assert min(row["min_clearance_per_order_m"]) >= 0.35 and row["min_clearance_curve_m"] >= 0.35
        assert row["total_s"] > 0 and row["ags_s"] > 0 and row["fit_s"] > 0
    assert set(doc["tables"]) == {"8", "32", "128", "512", "2048"}
    assert "warehouse" in capsys.readouterr().out
