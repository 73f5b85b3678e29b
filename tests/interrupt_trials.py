"""Real signals at random moments of a real run, each followed by a resume (the soak test of
"runs that lose nothing"; too long for ``make test``, which runs five such cases).

    python tests/interrupt_trials.py [--sigint 50] [--sigterm 20] [--workers 2] [--keep]

The run is ``isph-teach run dambreak --resolution 24 --t-end 0.6``. One uninterrupted run
gives the reference final state and the loop's duration T. Each trial starts the same run
into its own folder, waits until the folder's run.json exists (the run has started), sleeps
a uniformly random time in [0, T], sends the signal (in one trial of five a second SIGINT
follows 0.1 s later, i.e. while the results are being written), and then checks that:

* the exit status is 130 (SIGINT) or 143 (SIGTERM), and the last stderr line says where;
* summary.json says "interrupted" with the signal, the last snapshot is the stopping step
  and a checkpoint of that step exists and loads;
* ``isph-teach resume FOLDER`` exits 0 and its final x, y, ux, uy, p equal the reference's
  bit for bit.

A signal that comes after the run has finished (exit 0, completed) is tried again with half the
delay, so every trial ends in an interrupted run.
Prints one line per trial and the counts; exits 1 if any trial failed.
"""
import argparse
import concurrent.futures as cf
import glob
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np

RUN = ["run", "dambreak", "--resolution", "24", "--t-end", "0.6", "--quiet"]
CLI = [sys.executable, "-m", "isph_teach"]
ENV = dict(os.environ, NUMBA_NUM_THREADS="1")
FIELDS = ("x", "y", "ux", "uy", "p")


def final_snapshot(folder):
    return dict(np.load(sorted(glob.glob(os.path.join(folder, "snapshots", "*.npz")))[-1]))


def start(folder):
    p = subprocess.Popen(CLI + RUN + ["--out", folder], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=ENV)
    t0 = time.monotonic()
    while not os.path.exists(os.path.join(folder, "run.json")):
        if p.poll() is not None or time.monotonic() - t0 > 120:
            raise RuntimeError(f"the run into {folder} did not start: {p.stderr.read()}")
        time.sleep(0.01)
    return p


def trial(k, sig, delay, double, root, reference, tries=5):
    """One trial; a signal that came after the run had finished ("late") is tried again
    with half the delay, so that every trial ends in an interrupted run."""
    for attempt in range(tries):
        out = attempt_once(k, attempt, sig, delay, double, root, reference)
        if out[3] != "late":
            return out
        delay *= 0.5
    return out


def attempt_once(k, attempt, sig, delay, double, root, reference):
    folder = os.path.join(root, f"trial-{k:03d}-{attempt}")
    p = start(folder)
    time.sleep(delay)
    p.send_signal(sig)
    if double:
        time.sleep(0.1)
        p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=600)
    lines = err.strip().splitlines()
    name = signal.Signals(sig).name
    summary = json.load(open(os.path.join(folder, "summary.json")))
    if p.returncode == 0:
        ok = summary["status"] == "completed"
        return k, name, delay, "late" if ok else "FAILED (exit 0 but not completed)"
    problems = []
    if p.returncode != 128 + sig:
        problems.append(f"exit {p.returncode}")
    if not lines or not lines[-1].startswith(f"isph-teach: interrupted by {name}"):
        problems.append(f"last line {lines[-1:]}")
    if summary["status"] != "interrupted" or summary.get("stop_signal") != name:
        problems.append(f"summary {summary['status']} {summary.get('stop_signal')}")
    step = summary["steps"]
    if int(final_snapshot(folder)["step"]) != step:
        problems.append("last snapshot is not the stopping step")
    if not glob.glob(os.path.join(folder, "checkpoints", f"ckpt-*-{step:06d}.pkl.gz")):
        problems.append("no checkpoint of the stopping step")
    done = subprocess.run(CLI + ["resume", folder, "--quiet"], capture_output=True, text=True,
                          env=ENV)
    if done.returncode != 0:
        problems.append(f"resume exit {done.returncode}: {done.stderr.strip()[-200:]}")
    else:
        final = final_snapshot(folder)
        bad = [f for f in FIELDS if not np.array_equal(final[f], reference[f])]
        if bad:
            problems.append(f"resumed state differs in {bad}")
    verdict = "ok" if not problems else "FAILED: " + "; ".join(problems)
    return k, name, delay, f"{verdict} (stopped at step {step}" + (", double)" if double else ")")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sigint", type=int, default=50)
    ap.add_argument("--sigterm", type=int, default=20)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--keep", action="store_true", help="keep the trial folders")
    args = ap.parse_args(argv)
    root = tempfile.mkdtemp(prefix="interrupt-trials-")
    ref = os.path.join(root, "reference")
    t0 = time.monotonic()
    p = start(ref)
    t_started = time.monotonic()
    p.communicate()
    loop = time.monotonic() - t_started
    reference = final_snapshot(ref)
    print(f"reference run: {loop:.1f} s after it started (total {time.monotonic() - t0:.1f} s)")
    rng = random.Random(args.seed)
    plan = [(signal.SIGINT, rng.uniform(0, loop)) for _ in range(args.sigint)]
    plan += [(signal.SIGTERM, rng.uniform(0, loop)) for _ in range(args.sigterm)]
    counts = {}
    with cf.ThreadPoolExecutor(args.workers) as ex:
        futures = [ex.submit(trial, k, sig, d, k % 5 == 4, root, reference)
                   for k, (sig, d) in enumerate(plan)]
        for fut in cf.as_completed(futures):
            k, name, delay, verdict = fut.result()
            key = (name, verdict.split(" ")[0].rstrip(":"))
            counts[key] = counts.get(key, 0) + 1
            print(f"trial {k:3d} {name:<7} after {delay:5.2f} s: {verdict}", flush=True)
    print("counts:", ", ".join(f"{n} {v}: {c}" for (n, v), c in sorted(counts.items())))
    if not args.keep:
        shutil.rmtree(root)
    failed = sum(c for (_, v), c in counts.items() if v == "FAILED")
    print(f"{sum(counts.values()) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
