"""data/ stays curated: a manifest per result folder, under 6 MB, no reference data inside.

Every folder under data/ that holds files has a ``manifest.json`` naming the commit, the command
that remakes its files and the machine, and listing exactly the files present. No CSV under
data/ carries the experiment (or any other reference set): not as a named column, and not as an
unnamed copy of the SPHERIC Test 2 experiment interpolated at a table's times.

Standard library and numpy only. ``$ISPH_TEACH_DATA_DIR`` points the tests at another data
folder (default: the repository's data/); the reference data are looked for in
``$ISPH_TEACH_REFERENCE``, then in ``shared/reference`` beside the repository.
"""
import csv
import json
import os
import re
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("ISPH_TEACH_DATA_DIR") or REPO / "data").resolve()
MAX_BYTES = 6_000_000                       # "under 6 MB"
REQUIRED = ("commit", "command", "machine", "files")
SPHERIC2_EXPERIMENT = "spheric_test2_kleefsman2005_exp_P1-P8_H1-H4.csv"
REFERENCE_HEADER = re.compile(r"experiment|reference|exp_", re.IGNORECASE)
HASH = re.compile(r"^[0-9a-f]{40}$")


def _all_files():
    return sorted(p for p in DATA.rglob("*") if p.is_file())


def _result_folders():
    """Folders under data/ (data/ included) holding at least one file besides manifest.json."""
    folders = {p.parent for p in _all_files() if p.name != "manifest.json"}
    return sorted(folders)


def _rel(path):
    rel = path.relative_to(DATA).as_posix()
    return "data" if rel == "." else f"data/{rel}"


def _csv_rows(path):
    """Rows of a CSV, its leading '#' comment lines skipped (the bench CSVs have them)."""
    with open(path, newline="") as fh:
        lines = [line for line in fh if not line.startswith("#")]
    return list(csv.reader(lines))


def _strings(value):
    return [value] if isinstance(value, str) else list(value) if isinstance(value, list) else None


def test_data_folder_exists():
    assert DATA.is_dir(), f"no data folder at {DATA}"
    assert _result_folders(), f"no files under {DATA}"


def test_every_result_folder_has_a_complete_manifest():
    problems = []
    for folder in _result_folders():
        where = _rel(folder)
        path = folder / "manifest.json"
        if not path.is_file():
            problems.append(f"{where}: no manifest.json")
            continue
        try:
            m = json.loads(path.read_text())
        except ValueError as exc:
            problems.append(f"{where}/manifest.json: not JSON ({exc})")
            continue
        if not isinstance(m, dict):
            problems.append(f"{where}/manifest.json: not a JSON object")
            continue
        missing = [k for k in REQUIRED if k not in m]
        if missing:
            problems.append(f"{where}/manifest.json: missing {missing}")
            continue
        present = {p.name for p in folder.iterdir() if p.is_file() and p.name != "manifest.json"}
        files = m["files"]
        if not isinstance(files, dict) or not all(isinstance(v, str) and v.strip()
                                                  for v in files.values()):
            problems.append(f"{where}/manifest.json: 'files' must map each file to a description")
            continue
        listed = set(files)
        if listed - present:
            problems.append(f"{where}/manifest.json lists files that are not there: "
                            f"{sorted(listed - present)}")
        if present - listed:
            problems.append(f"{where}/manifest.json does not list: {sorted(present - listed)}")
        # commit: one 40-hex hash for the folder, or a map file -> commit (description allowed)
        commit = m["commit"]
        if isinstance(commit, str):
            if not HASH.match(commit):
                problems.append(f"{where}/manifest.json: commit {commit!r} is not a full hash")
        elif isinstance(commit, dict):
            if not commit or not all(isinstance(v, str) and v.strip() for v in commit.values()):
                problems.append(f"{where}/manifest.json: empty commit entries")
            unknown = set(commit) - listed
            if unknown:
                problems.append(f"{where}/manifest.json: commit names unlisted files "
                                f"{sorted(unknown)}")
            if listed - set(commit):
                problems.append(f"{where}/manifest.json: no commit for {sorted(listed - set(commit))}")
        else:
            problems.append(f"{where}/manifest.json: commit must be a string or a map")
        commands = _strings(m["command"])
        if not commands or not all(isinstance(c, str) and c.strip() for c in commands):
            problems.append(f"{where}/manifest.json: command must be a non-empty string or list "
                            f"of strings")
        else:
            # the bench suites default to runs/bench/: a command that refreshes a data folder
            # through them must name it
            for c in commands:
                if re.search(r"isph-teach bench|isph_teach\.bench", c) and \
                        f"--out {where}" not in c:
                    problems.append(f"{where}/manifest.json: bench command without "
                                    f"'--out {where}': {c}")
        if not isinstance(m["machine"], str) or not m["machine"].strip():
            problems.append(f"{where}/manifest.json: machine must be a non-empty string")
    assert not problems, "\n".join(problems)


def test_data_is_under_6_mb():
    sizes = {p: p.stat().st_size for p in _all_files()}
    total = sum(sizes.values())
    biggest = sorted(sizes.items(), key=lambda kv: -kv[1])[:5]
    assert total < MAX_BYTES, (
        f"data/ holds {total} bytes (limit {MAX_BYTES}); biggest: "
        + ", ".join(f"{_rel(p.parent)}/{p.name} {s}" for p, s in biggest))


def test_no_csv_column_is_named_after_reference_data():
    problems = []
    for path in sorted(DATA.rglob("*.csv")):
        rows = _csv_rows(path)
        if not rows:
            continue
        bad = [h for h in rows[0] if REFERENCE_HEADER.search(h)]
        if bad:
            problems.append(f"{_rel(path.parent)}/{path.name}: columns {bad}")
    assert not problems, "reference data in data/:\n" + "\n".join(problems)


def _reference_dir():
    candidates = []
    if os.environ.get("ISPH_TEACH_REFERENCE"):
        candidates.append(Path(os.environ["ISPH_TEACH_REFERENCE"]))
    candidates.append(Path(__file__).resolve().parents[1].parent / "shared" / "reference")
    for d in candidates:
        if (d / SPHERIC2_EXPERIMENT).is_file():
            return d
    return None


def _load_experiment(path):
    rows = _csv_rows(path)
    names = [h.strip() for h in rows[0]]
    values = np.array([[float(c) for c in r] for r in rows[1:] if r], float)
    return names, values


def _round_significant(x, digits=6):
    """x rounded to ``digits`` significant digits (what a '%.6g' table cell holds)."""
    x = np.asarray(x, float)
    out = x.copy()
    nz = np.isfinite(x) & (x != 0)
    scale = 10.0 ** (digits - 1 - np.floor(np.log10(np.abs(x[nz]))))
    out[nz] = np.round(x[nz] * scale) / scale
    return out


def test_no_spheric2_table_holds_the_experiment():
    ref = _reference_dir()
    if ref is None:
        pytest.skip("reference data not found: put shared/reference beside the repository or "
                    "set ISPH_TEACH_REFERENCE")
    names, exp = _load_experiment(ref / SPHERIC2_EXPERIMENT)
    te = exp[:, 0]
    # every gauge and probe of the experiment (the tables hold H2 and P3; the others cost nothing)
    series = {n: exp[:, j] for j, n in enumerate(names) if re.match(r"^[PH]\d", n)}
    assert {"H2_m", "P3_Pa"} <= set(series), f"unexpected experiment columns {names}"
    tables = sorted((DATA / "spheric2").rglob("spheric2_*.csv")) if (DATA / "spheric2").is_dir() \
        else []
    problems = []
    for path in tables:
        rows = _csv_rows(path)
        if not rows:
            continue
        header, body = rows[0], [r for r in rows[1:] if r]
        try:
            t = np.array([float(r[0]) for r in body])
        except ValueError:
            continue                       # not a time series (no time in the first column)
        for j, col in enumerate(header[1:], start=1):
            try:
                v = np.array([float(r[j]) if j < len(r) and r[j].strip() else np.nan
                              for r in body])
            except ValueError:
                continue                   # a text column
            m = np.isfinite(v)
            if m.sum() < 10:
                continue
            for name, s in series.items():
                e = np.interp(t[m], te, s)
                same = (np.isclose(v[m], e, rtol=1e-6, atol=0.0)
                        | np.isclose(v[m], _round_significant(e), rtol=1e-6, atol=0.0))
                if same.mean() >= 0.99:
                    problems.append(f"{_rel(path.parent)}/{path.name} column {col!r} is the "
                                    f"experiment's {name} ({same.mean():.1%} of its rows)")
    assert not problems, "experiment data in data/:\n" + "\n".join(problems)
