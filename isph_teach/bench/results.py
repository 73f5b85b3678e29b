"""Writing a suite's results: a CSV whose ``#`` header lines name the commit, the command and
the machine, and ``machine.json`` beside it (one place for every suite)."""
import csv
import json
import os


def header(title, machine, argv, machine_note=""):
    """The three standard header lines (without the leading '# ')."""
    return [f"isph_teach {title}; commit {machine['commit']}",
            f"command: python -m isph_teach.bench {' '.join(argv)}",
            f"machine: {machine['cpu']}, {machine['cores']} cores"
            + (f"; {machine_note}" if machine_note else "")]


def fmt(v):
    """A CSV cell: floats to 6 significant digits, text on one line."""
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, str):
        return v.replace("\n", " ")
    return v


def write_csv(path, columns, rows, header_lines=()):
    with open(path, "w", newline="") as fh:
        for line in header_lines:
            fh.write(f"# {line}\n")
        w = csv.writer(fh)
        w.writerow(columns)
        for r in rows:
            w.writerow([fmt(r.get(c, "")) for c in columns])
    return path


def write_machine(out_dir, machine):
    with open(os.path.join(out_dir, "machine.json"), "w") as fh:
        json.dump(machine, fh, indent=1)
