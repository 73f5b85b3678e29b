"""The lesson series as a whole: eleven numbered notebooks, each with the anatomy of a lesson,
stored executed, with nbval markers as cell tags (the notebooks themselves run under nbval in
``make test``)."""
import json
import pathlib

import pytest

NOTEBOOKS = pathlib.Path(__file__).resolve().parents[1] / "notebooks"
LESSONS = ("00_quickstart", "01_projection", "02_adjoint_operators", "03_checkerboarding",
           "04_delta_term", "05_ppe_iterations", "06_speed_vs_accuracy",
           "07_stability_at_the_extremes", "08_spheric2", "09_your_own_scheme",
           "10_walls_and_pairs")


def test_the_series_is_complete_and_nothing_else_is_in_it():
    assert sorted(p.stem for p in NOTEBOOKS.glob("*.ipynb")) == sorted(LESSONS)


def _cells(name):
    return json.loads((NOTEBOOKS / f"{name}.ipynb").read_text())["cells"]


@pytest.mark.parametrize("name", LESSONS)
def test_a_lesson_has_objectives_an_exercise_with_its_answer_and_asserts(name):
    cells = _cells(name)
    text = "\n".join("".join(c["source"]) for c in cells if c["cell_type"] == "markdown")
    code = ["".join(c["source"]) for c in cells if c["cell_type"] == "code"]
    assert "objectives" in text.lower()
    assert "<details>" in text                       # a worked answer, collapsed
    assert any("assert " in c for c in code)         # a claim computed live that can fail
    assert "import isph_teach" in "\n".join(code) or "from isph_teach" in "\n".join(code)
    for bad in ("METHOD-NOTES", "shared/", "Done-when"):
        assert bad not in text + "\n".join(code), f"{name} points outside the repository"


@pytest.mark.parametrize("name", LESSONS)
def test_a_lesson_is_stored_executed_with_its_markers_as_tags(name):
    for c in _cells(name):
        if c["cell_type"] != "code":
            continue
        src = "".join(c["source"])
        assert "NBVAL" not in src, f"{name}: a test marker in the teaching code"
        for t in c.get("metadata", {}).get("tags", []):
            assert not t.startswith("nbval") or t in (
                "nbval-ignore-output", "nbval-check-output", "nbval-skip",
                "nbval-raises-exception"), t
        assert c["execution_count"] is not None, f"{name}: a cell stored unexecuted"
        assert not [o for o in c["outputs"] if o["output_type"] == "error"], name


DRAWS = ("plt.subplots(", "explore(", "_figure(")


@pytest.mark.parametrize("name", LESSONS)
def test_a_cell_that_draws_stores_its_figure(name):
    """A stored lesson shows its figures (one executed with MPLBACKEND=Agg stores none, only
    ``<Figure ...>`` text): every code cell that makes a figure holds an image."""
    for k, c in enumerate(_cells(name)):
        src = "".join(c["source"]) if c["cell_type"] == "code" else ""
        if any(d in src for d in DRAWS):
            assert any("image/png" in o.get("data", {}) for o in c["outputs"]), \
                f"{name}, cell {k}: draws a figure but stores no image " \
                "(re-execute without MPLBACKEND=Agg)"
