"""Command line: ``isph-teach run SCENE ...``, ``isph-teach compare SCENE ...``,
``isph-teach scenes`` (a thin layer over :func:`isph_teach.run`). Bad input exits with status 2 and one line saying what and why."""
import argparse
import math
import os
import signal
import sys
import warnings

from .pressure.volume_correction import FORMS as VOLUME_FORMS
from .scenes import SCENES
from .schemes import SCHEMES, make_scheme
from .schemes.timestep import TimeStepRule
from .schemes.wall_contact import ALLOWED as CONTACT_ALLOWED, allowed_distance as contact_allowed
from .simulation.errors import SimulationError
from .simulation.run_folder import check_run_folder, default_run_folder
from .solvers.linear import METHODS, PRECONDITIONERS, SolverSettings

SUMMARY_KEYS = ("steps", "t_end", "dt_mean", "wall_seconds", "us_per_particle_step",
                "ppe_iterations_mean", "ppe_iterations_max", "ppe_failures", "pressure_noise",
                "volume_change", "max_divergence")


class UsageError(Exception):
    pass


def _number(name, accept, wanted):
    """An argparse type: a float that ``accept`` takes, else "NAME must be WANTED"."""
    def parse(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not accept(v):
            raise argparse.ArgumentTypeError(f"{name} must be {wanted}, got {text!r}")
        return v
    return parse


def _positive(name):
    return _number(name, lambda v: math.isfinite(v) and v > 0, "a positive number")


def _fraction(name):
    return _number(name, lambda v: 0 <= v <= 1, "a number in [0, 1]")


def _nonneg(name):
    return _number(name, lambda v: math.isfinite(v) and v >= 0, "a number >= 0")


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.exit(2, f"isph-teach: error: {message}\n")


def build_parser():
    p = _Parser(prog="isph-teach", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run one scene under one scheme")
    r.add_argument("scene", help=f"one of: {', '.join(SCENES)}")
    r.add_argument("--scheme", default="delta-isph", help=f"one of: {', '.join(SCHEMES)}")
    r.add_argument("--resolution", type=_positive("--resolution"), required=True,
                   help="particles per reference length (see 'isph-teach scenes')")
    r.add_argument("--t-end", type=_positive("--t-end"), required=True, help="simulated time [s]")
    r.add_argument("--delta", type=_nonneg("--delta"), help="delta-ISPH PPE diffusion, eq. (11)")
    r.add_argument("--alpha", type=_nonneg("--alpha"), help="delta-ISPH momentum diffusion, eq. (8)")
    g = r.add_mutually_exclusive_group()
    g.add_argument("--dt", type=_positive("--dt"), help="fixed time step [s]")
    g.add_argument("--cfl", type=_positive("--cfl"), help="advective constant C_u of the dt rule")
    r.add_argument("--shifting", choices=("on", "off"),
                   help="particle shifting (default: the scheme's, or the scene's recommendation)")
    r.add_argument("--shifting-coefficient", type=float, metavar="A",
                   help="A in dr = -A h |u| dt grad C (default 2, or the scene's)")
    r.add_argument("--shifting-correct-velocity", choices=("on", "off"),
                   help="Taylor-correct the velocity of a shifted particle")
    r.add_argument("--volume-correction", type=_fraction("--volume-correction"), default=None,
                   metavar="BETA", help="relaxed density invariance in the pressure equation, "
                   "the fraction of a particle's volume error corrected per reference step (default: "
                   "the scene's recommendation, else 0: off, the paper's scheme)")
    r.add_argument("--volume-correction-form", choices=VOLUME_FORMS, default="per-time",
                   help="per-time: BETA per reference step 0.3 sigma/U, which a smaller step "
                   "does not make stiffer (default); per-step: BETA of the volume error per "
                   "step taken")
    r.add_argument("--pair-separation", type=_fraction("--pair-separation"), default=None,
                   metavar="DX", help="push fluid particles closer than this many dx to "
                   "another particle apart after each step (default: the scene's "
                   "recommendation, else 0: off, the paper's scheme; 0.5: pairs only)")
    r.add_argument("--wall-contact", type=_number("--wall-contact", contact_allowed,
                                                   CONTACT_ALLOWED), default=None,
                   metavar="DX", help="no fluid particle ends a step closer than this many dx "
                   "to a wall particle (default: the scene's recommendation, else 0: off, the "
                   "paper's scheme; e.g. 0.75)")
    r.add_argument("--solver", choices=METHODS, default="auto", help="pressure solver")
    r.add_argument("--preconditioner", choices=PRECONDITIONERS, default="auto")
    r.add_argument("--rtol", type=_positive("--rtol"), default=1e-8,
                   help="relative tolerance of the pressure solve")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scene parameter (repeatable)")
    r.add_argument("--snapshot-every", type=_positive("--snapshot-every"),
                   help="simulated seconds between snapshots (default t_end/10)")
    r.add_argument("--checkpoint-every", type=_positive("--checkpoint-every"), metavar="SECONDS",
                   help="write a restartable checkpoint every SECONDS of simulated time")
    r.add_argument("--maxiter", type=int, default=2000,
                   help="iterations of one pressure solve before it counts as failed")
    r.add_argument("--max-ppe-failures", type=int, default=5,
                   help="stop after this many unconverged pressure solves")
    r.add_argument("--keep-checkpoints", type=int, default=3, metavar="N",
                   help="keep the newest N checkpoints of the run (default 3)")
    r.add_argument("--out", help="output folder (default runs/SCENE-SCHEME-RES-DATE-TIME, "
                   "a new one for every run)")
    r.add_argument("--overwrite", action="store_true",
                   help="clear --out first if it holds another run's results (without it "
                   "such a folder is refused)")
    r.add_argument("--quiet", action="store_true", help="no progress bar, summary only")
    c = sub.add_parser("resume", help="continue a run from its latest checkpoint")
    c.add_argument("path", help="run directory (or one checkpoint file)")
    c.add_argument("--t-end", type=_positive("--t-end"), help="new end time [s] (default: the run's)")
    c.add_argument("--out", help="output folder (default: the run folder)")
    c.add_argument("--overwrite", action="store_true",
                   help="clear --out first if it holds another run's results")
    c.add_argument("--quiet", action="store_true", help="no progress bar, summary only")
    sub.add_parser("scenes", help="list scenes and their parameters")
    sub.add_parser("bench", help="benchmarks and scans (see 'isph-teach bench --help')",
                   add_help=False)
    c = sub.add_parser("compare", help="run one scene under several schemes, side-by-side "
                       "figures and tables")
    c.add_argument("scene", help="spheric2")
    c.add_argument("--schemes", default="isph,delta-isph,brookshaw-isph",
                   help="comma-separated schemes")
    c.add_argument("--resolution", type=_positive("--resolution"), required=True)
    c.add_argument("--t-end", type=_positive("--t-end"), required=True, help="simulated time [s]")
    c.add_argument("--field-times", default=None,
                   help="times [s] of the pressure-field figures (comma-separated; default "
                   "0.5,0.9,2,4 s, those up to --t-end)")
    c.add_argument("--rtol", type=_positive("--rtol"), default=1e-8)
    c.add_argument("--solver", choices=METHODS, default="auto", help="pressure solver")
    c.add_argument("--preconditioner", choices=PRECONDITIONERS, default="jacobi")
    c.add_argument("--reuse", action="store_true",
                   help="redraw from the runs saved in OUT/<scheme>/result.pkl, do not run")
    c.add_argument("--ppe-study", action="store_true",
                   help="also count PPE iterations of every system on the same particle "
                   "configurations (equal rtol and preconditioner)")
    c.add_argument("--out", required=True, help="output directory")
    c.add_argument("--quiet", action="store_true")
    return p


def _times(text):
    try:
        out = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UsageError(f"--field-times must be comma-separated numbers, got {text!r}") from None
    if not out or any(not math.isfinite(v) or v < 0 for v in out):
        raise UsageError(f"--field-times must be numbers >= 0, got {text!r}")
    return out


def cmd_compare(args):
    from .studies.compare import COMPARABLE, compare, parse_schemes
    if args.scene not in COMPARABLE:
        raise UsageError(f"compare supports {', '.join(COMPARABLE)}, got {args.scene!r}")
    try:
        schemes = parse_schemes(args.schemes)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.field_times is None:
        from .studies.compare import DEFAULT_FIELD_TIMES
        times = [v for v in DEFAULT_FIELD_TIMES if v <= args.t_end] or [args.t_end]
    else:
        times = _times(args.field_times)
    bad = [v for v in times if v > args.t_end]
    if bad:
        raise UsageError(f"--field-times {bad} are after --t-end {args.t_end:g}")
    try:
        results, files = compare(args.scene, schemes, args.resolution, args.t_end, args.out,
                                 field_times=times, reuse=args.reuse, rtol=args.rtol,
                                 preconditioner=args.preconditioner, method=args.solver,
                                 progress=not args.quiet)
    except (ValueError, FileNotFoundError) as exc:
        raise UsageError(str(exc)) from None
    if args.ppe_study:
        from .studies.pressure_iterations import write_ppe_study
        files += write_ppe_study(results, args.out, rtol=args.rtol)
    for r in results:
        s = r.summary()
        print(f"{r.scheme.describe():<34} steps {s['steps']}  wall {s['wall_seconds']:.0f} s  "
              f"PPE it mean {s['ppe_iterations_mean']:.1f} max {s['ppe_iterations_max']}  "
              f"failures {s['ppe_failures']}")
    for f in files:
        print(f"wrote {f}")
    return 0


def _parse_sets(items, scene_cls):
    out = {}
    valid = scene_cls.parameters()
    for item in items:
        if "=" not in item:
            raise UsageError(f"--set expects KEY=VALUE, got {item!r}")
        key, value = item.split("=", 1)
        key = key.strip()
        if key not in valid:
            raise UsageError(f"unknown parameter {key!r} for scene {scene_cls.name!r}; "
                             f"valid: {', '.join(sorted(valid))}")
        out[key] = value
    return out


def cmd_scenes():
    from .scenes import make_scene
    for name, cls in SCENES.items():
        print(f"{name}: {cls.summary}")
        print(f"  resolution = particles per {cls.reference_length}")
        for key, p in cls.parameters().items():
            default = "auto" if p.default is None else p.default
            print(f"  {key:<14} default {default!s:<10} [{p.unit}]  {p.doc}")
        scene = make_scene(name, 16)
        recommended = {s: scene.recommended_treatment(s) for s in SCHEMES}
        if any(recommended.values()):
            print("  options it recommends where unset (0 to switch one off):")
            for s, options in recommended.items():
                text = ", ".join(f"{k.replace('_', '-')} {v:g}" for k, v in options.items())
                print(f"    {s:<14} {text or 'none'}")
        print()
    return 0


def cmd_run(args):
    from .scenes import make_scene
    from .simulation.loop import run
    if args.scene not in SCENES:
        raise UsageError(f"unknown scene {args.scene!r}; choose one of {', '.join(SCENES)}")
    if args.scheme not in SCHEMES:
        raise UsageError(f"unknown scheme {args.scheme!r}; choose one of {', '.join(SCHEMES)}")
    params = _parse_sets(args.set, SCENES[args.scene])
    try:
        scene = make_scene(args.scene, args.resolution, **params)
        if args.maxiter < 1:
            raise ValueError(f"--maxiter must be >= 1, got {args.maxiter}")
        solver = SolverSettings(method=args.solver, preconditioner=args.preconditioner,
                                rtol=args.rtol, maxiter=args.maxiter)
        shifting = None if args.shifting is None else args.shifting == "on"
        correct = (None if args.shifting_correct_velocity is None
                   else args.shifting_correct_velocity == "on")
        # delta / alpha left at None take the scheme's default (0 where it has no such term)
        scheme = make_scheme(args.scheme, delta=args.delta, alpha=args.alpha, shifting=shifting,
                             shifting_coefficient=args.shifting_coefficient,
                             shifting_correct_velocity=correct,
                             volume_correction=args.volume_correction,
                             volume_correction_form=args.volume_correction_form,
                             pair_separation=args.pair_separation,
                             wall_contact=args.wall_contact,
                             solver=solver).resolved(scene)
        rule = TimeStepRule(dt=args.dt) if args.dt else TimeStepRule(
            **({"cfl": args.cfl} if args.cfl else {}))
        if args.max_ppe_failures < 1:
            raise ValueError(f"--max-ppe-failures must be >= 1, got {args.max_ppe_failures}")
        if args.keep_checkpoints < 1:
            raise ValueError(f"--keep-checkpoints must be >= 1, got {args.keep_checkpoints}")
        out = (default_run_folder(args.scene, args.scheme, args.resolution)
               if args.out is None else args.out)
        check_run_folder(out, overwrite=args.overwrite, where="isph-teach run", name="--out",
                         flag="--overwrite")
    except (ValueError, TypeError) as exc:
        raise UsageError(str(exc)) from None
    if not args.quiet:
        print(f"running {scene.name} at resolution {scene.resolution:g} under "
              f"{scheme.describe()} to t = {args.t_end:g} s -> {out}", file=sys.stderr)
    with warnings.catch_warnings():
        if args.quiet:
            warnings.simplefilter("ignore", RuntimeWarning)
        warnings.filterwarnings("ignore", message="run interrupted")   # _report says it
        result = run(scene, scheme, t_end=args.t_end, timestep=rule, out_dir=out,
                     overwrite=args.overwrite, snapshot_every=args.snapshot_every,
                     progress=not args.quiet, checkpoint_every=args.checkpoint_every,
                     keep_checkpoints=args.keep_checkpoints,
                     max_ppe_failures=args.max_ppe_failures)
    return _report(result)


def cmd_resume(args):
    from .simulation.checkpoint import CheckpointError
    from .simulation.loop import prepare_resume
    if not os.path.exists(args.path):
        raise UsageError(f"{args.path!r} does not exist; give a run folder (one written with "
                         f"--checkpoint-every, or an interrupted one) or one of its "
                         f"checkpoints/ckpt-*.pkl.gz files")
    terms = dict(where="isph-teach resume", t_end="--t-end", out_dir="--out",
                 overwrite="--overwrite")
    try:
        # every problem with the checkpoints, --t-end and --out, before running
        loop, out = prepare_resume(args.path, args.t_end, args.out, args.overwrite, terms)
    except (FileNotFoundError, CheckpointError, ValueError, TypeError) as exc:
        raise UsageError(str(exc)) from None
    with warnings.catch_warnings():
        if args.quiet:
            warnings.simplefilter("ignore", RuntimeWarning)
        warnings.filterwarnings("ignore", message="run interrupted")
        result = loop.go(out, not args.quiet)
    return _report(result)


def _report(result):
    scheme = result.scheme
    s = result.summary()
    print(f"{s['scene']} / {scheme.describe()} / resolution {s['resolution']:g}: "
          f"{s['n_fluid']} fluid + {s['n_wall']} wall particles")
    for key in SUMMARY_KEYS + tuple(k for k in s if k not in SUMMARY_KEYS and k.endswith("error")):
        if key in s:
            v = s[key]
            print(f"  {key:<22} {v:.4g}" if isinstance(v, float) else f"  {key:<22} {v}")
    print(f"wrote {os.path.join(result.out_dir, 'summary.json')}")
    if result.interrupted:
        sys.stdout.flush()
        print(f"isph-teach: interrupted by {result.stop_signal} at t = {result.state.t:.6g} s "
              f"(step {result.state.step}); results and a checkpoint of that state in "
              f"{result.out_dir}; continue with: isph-teach resume {result.out_dir}",
              file=sys.stderr)
        return 143 if result.stop_signal == "SIGTERM" else 130
    return 0


def main(argv=None):
    as_program = argv is None
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["bench"]:
        from .bench.__main__ import main as bench_main
        return bench_main(argv[1:])
    args = build_parser().parse_args(argv)
    from .simulation.stop_signals import SIGNALS, StopRequest
    # a signal before or after the time loop ends nothing halfway; as a program, once the
    # command is done the signals are ignored (SIG_IGN survives the interpreter's own
    # shutdown, a Python handler does not), so a late Ctrl-C cannot kill it as it exits
    stop = StopRequest().__enter__()
    try:
        return _command(args)
    finally:
        if as_program:
            for s in SIGNALS:
                signal.signal(s, signal.SIG_IGN)
        else:
            stop.__exit__(None, None, None)


def _command(args):
    try:
        if args.command == "scenes":
            return cmd_scenes()
        if args.command == "resume":
            return cmd_resume(args)
        if args.command == "compare":
            return cmd_compare(args)
        return cmd_run(args)
    except UsageError as exc:
        print(f"isph-teach: error: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # a failed run: the summary on disk says "failed"
        if isinstance(exc, SimulationError):
            saved = getattr(exc, "last_good_snapshot", None)
            where = f"; last good state saved in {saved}" if saved else ""
            print(f"isph-teach: run failed: {exc}{where}", file=sys.stderr)
            return 1
        raise


if __name__ == "__main__":
    sys.exit(main())
