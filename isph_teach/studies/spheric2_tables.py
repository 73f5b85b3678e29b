"""Side-by-side tables of committed SPHERIC Test 2 runs (``data/spheric2/<run>/summary.json``),
as in ``data/spheric2/README.md``: one column per run, one row per metric.

    from isph_teach.studies.spheric2_tables import table
    print(table(["data/spheric2/res32-mirror/delta-isph", "data/spheric2/delta-isph"]))

A metric a summary lacks (a run made before it existed; the experiment's errors without
``../shared/reference``) prints as "-".
"""
import json
import math
import os

# (label, path into summary.json, format)
ROWS = (
    ("outcome", ("status",), "{}"),
    ("reached [s]", ("t_end",), "{:.3f}"),
    ("steps", ("steps",), "{:d}"),
    ("PPE iterations mean / max", (("ppe_iterations_mean",), ("ppe_iterations_max",)),
     "{:.1f} / {:d}"),
    ("spatial pressure noise, mean over steps [rho g H]", ("pressure_noise_mean",), "{:.3f}"),
    ("mirror corrections", ("wall_corrections",), "{:d}"),
    ("wall contacts", ("wall_contacts",), "{:d}"),
    ("particles separated", ("particles_separated",), "{:d}"),
    ("closest fluid pair [dx]", ("min_fluid_distance_dx",), "{:.3g}"),
    ("volume change", ("volume_change",), "{:+.2%}"),
    ("P3 noise index [Pa]", ("P3", "noise_index"), "{:.0f}"),
    ("P1 noise index [Pa]", ("P1", "noise_index"), "{:.0f}"),
    ("P3 RMS error [Pa]", ("P3", "rms_error"), "{:.0f}"),
    ("P1 RMS error [Pa]", ("P1", "rms_error"), "{:.0f}"),
    ("H2 (wetted) RMS error [m]", ("H2", "rms_error"), "{:.4f}"),
    ("H2_top RMS error [m]", ("H2_top", "rms_error"), "{:.3f}"),
    ("H2 arrival lag [s]", ("H2", "arrival_lag"), "{:+.3f}"),
    ("H1 / H3 / H4 RMS error [m]", (("H1", "rms_error"), ("H3", "rms_error"), ("H4", "rms_error")),
     "{:.3f} / {:.3f} / {:.3f}"),
)


def _get(summary, path):
    v = summary
    for key in path:
        if not isinstance(v, dict) or key not in v:
            return None
        v = v[key]
    return v


def _cell(summary, path, fmt):
    paths = path if isinstance(path[0], tuple) else (path,)
    values = [_get(summary, p) for p in paths]
    if any(v is None or (isinstance(v, float) and math.isnan(v)) for v in values):
        return "-"
    return fmt.format(*values)


def load(folder):
    """The summary.json of a run folder."""
    with open(os.path.join(folder, "summary.json")) as fh:
        return json.load(fh)


def table(folders, labels=None):
    """A markdown table: a column per run folder (headed by ``labels``, default the folder
    names relative to their common parent), a row per metric of ``ROWS``."""
    folders = [os.fspath(f) for f in folders]
    if labels is None:
        base = os.path.commonpath([os.path.abspath(f) for f in folders])
        labels = [os.path.relpath(os.path.abspath(f), base) if len(folders) > 1
                  else os.path.basename(f) for f in folders]
    if len(labels) != len(folders):
        raise ValueError(f"{len(labels)} labels for {len(folders)} folders")
    summaries = [load(f) for f in folders]
    lines = ["| | " + " | ".join(f"`{x}`" for x in labels) + " |",
             "|---|" + "---|" * len(folders)]
    for label, path, fmt in ROWS:
        lines.append(f"| {label} | " + " | ".join(_cell(s, path, fmt) for s in summaries) + " |")
    return "\n".join(lines)
