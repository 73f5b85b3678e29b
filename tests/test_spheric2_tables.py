"""Side-by-side tables of committed SPHERIC Test 2 runs (isph_teach.studies.spheric2_tables)."""
import json
import os

import pytest

from isph_teach.studies.spheric2_tables import ROWS, table

DATA = os.path.join(os.path.dirname(__file__), "..", "data", "spheric2")


def test_a_table_has_a_column_per_run_and_dashes_for_what_a_summary_lacks(tmp_path):
    for name, extra in (("old", {}), ("new", {"min_fluid_distance_dx": 0.161})):
        (tmp_path / name).mkdir()
        (tmp_path / name / "summary.json").write_text(json.dumps(
            {"status": "completed", "steps": 10, "volume_change": 0.0354,
             "P3": {"noise_index": 621.3}, **extra}))
    lines = table([tmp_path / "old", tmp_path / "new"]).splitlines()
    assert lines[0] == "| | `old` | `new` |" and len(lines) == 2 + len(ROWS)
    row = {line.split(" | ")[0][2:]: line.split(" | ")[1:] for line in lines[2:]}
    assert row["closest fluid pair [dx]"] == ["-", "0.161 |"]
    assert row["volume change"] == ["+3.54%", "+3.54% |"]
    assert row["P3 noise index [Pa]"] == ["621", "621 |"]
    assert row["H1 / H3 / H4 RMS error [m]"] == ["-", "- |"]
    with pytest.raises(ValueError, match="1 labels for 2 folders"):
        table([tmp_path / "old", tmp_path / "new"], labels=["a"])


def test_the_committed_runs_make_a_table():
    text = table([os.path.join(DATA, "res64-mirror", "delta-isph"),
                  os.path.join(DATA, "res64", "delta-isph")])
    assert "| mirror corrections | 649553 | 0 |" in text
