"""The ``qdmp`` command: ``reproduce`` the paper's study, ``fit`` and ``rollout`` your own demos."""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from typing import Any, List, NoReturn, Optional

import numpy as np

from . import _core

__all__ = ["main"]


def _reproduce(args: argparse.Namespace) -> int:
    from .experiments import DEFAULT_SCENARIOS, SCENARIOS, Context, run_scenario
    from .report import write_report

    names = args.only or list(DEFAULT_SCENARIOS)
    unknown = [n for n in names if n not in SCENARIOS]
    if unknown:
        print(f"qdmp reproduce: unknown scenario {', '.join(unknown)}; choose from {', '.join(SCENARIOS)}",
              file=sys.stderr)
        return 2
    os.makedirs(args.out, exist_ok=True)
    ctx = Context(out=args.out)
    done = []
    start = time.perf_counter()
    for name in names:
        t0 = time.perf_counter()
        try:
            outcome = run_scenario(name, ctx)
        except RuntimeError as exc:
            print(f"[{name}] skipped: {exc}", flush=True)
            continue
        seconds = time.perf_counter() - t0
        done.append((name, SCENARIOS[name].__doc__ or name, outcome, seconds))
        print(f"[{name}] {len(outcome.records)} records, {len(outcome.figures)} figures, {seconds:.2f} s", flush=True)
    records = [r for _, _, o, _ in done for r in o.records]
    for r in records:
        r.setdefault("integrator", "rk4")  # every scenario runs qdmp's default scheme
    with open(os.path.join(args.out, "metrics.json"), "w", encoding="utf-8") as f:
        json.dump(records, f, indent=1)
    note = ("The embedded default demo (docs/demo.md): the paper's case-1 start and goal, a rotation axis that "
            "turns along the way, filtered recording noise, a recording that starts while already moving; "
            f"{len(ctx.demo.t)} samples over {ctx.demo.t[-1]:.2f} s. Every run is integrated with qdmp's default "
            "scheme, the classical Runge-Kutta method of order 4 (on the group for Ude's formulation), at the "
            "demo's sampling step; at dt = 1 ms it is within 1e-8 rad of the dt -> 0 solution "
            "(tests/cpp/test_integrator.cpp). Every fit uses qdmp's default regression, least squares over all "
            "kernels (ridge 1e-9); the paper's locally weighted regression is regression='lwr' (its accuracy at "
            "equal kernel count: bench/README.md).")
    write_report(os.path.join(args.out, "report.md"), done, note)
    from .report import claims

    for claim, measured, verdict in claims(records):
        print(f"  {verdict:>15}: {claim}")
    print(f"wrote {args.out}/metrics.json, {args.out}/report.md and the figures in {time.perf_counter() - start:.1f} s")
    return 0


def _fit(args: argparse.Namespace) -> int:
    from . import CartesianDMP, OrientationDMP, load_demo

    demos = [load_demo(path) for path in args.demo]
    with_positions = [d.y is not None for d in demos]
    cartesian = all(with_positions) and not args.orientation_only
    if any(with_positions) and not all(with_positions) and not args.orientation_only:
        raise ValueError("demo: some files have position columns and some do not "
                         "(give --orientation-only to fit the orientations alone)")
    kwargs = dict(n_kernels=args.kernels, alpha_z=args.alpha_z, formulation=args.formulation)
    ts, qs = [d.t for d in demos], [d.q for d in demos]
    several = len(demos) > 1
    if cartesian:
        ys = [d.y for d in demos]
        dmp = CartesianDMP(**kwargs).fit(ts, ys, qs) if several else CartesianDMP(**kwargs).fit(ts[0], ys[0], qs[0])
    else:
        dmp = OrientationDMP(**kwargs).fit(ts, qs) if several else OrientationDMP(**kwargs).fit(ts[0], qs[0])
    dmp.save(args.out)
    tau = dmp.model.position.tau if isinstance(dmp, CartesianDMP) else dmp.model.tau
    samples = " + ".join(str(len(t)) for t in ts)
    print(f"fitted a {type(dmp).__name__} ({args.formulation}, {args.kernels} kernels) on {len(demos)} "
          f"demo{'s' if several else ''} ({samples} samples), tau = {tau:.3f} s (of the first); wrote {args.out}")
    return 0


def _parse_quaternion(text: str) -> np.ndarray:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected w,x,y,z numbers, got {text!r}") from None
    if len(values) != 4:
        raise argparse.ArgumentTypeError(f"expected 4 numbers w,x,y,z, got {len(values)}")
    return np.array(values)


def _rollout(args: argparse.Namespace) -> int:
    from . import CartesianDMP, load
    from .data import DEMO_COLUMNS

    dmp = load(args.model)
    if isinstance(dmp, CartesianDMP):
        tr = dmp.rollout(dt=args.dt, tau=args.tau, q_goal=args.goal)
        table = np.hstack([tr.t[:, None], tr.q, tr.y])
        header = ",".join(DEMO_COLUMNS) + ",wx,wy,wz"
        table = np.hstack([table, tr.omega])
    elif hasattr(dmp, "formulation"):
        tr = dmp.rollout(dt=args.dt, tau=args.tau, goal=args.goal)
        table = np.hstack([tr.t[:, None], tr.q, tr.omega])
        header = ",".join(DEMO_COLUMNS[:5]) + ",wx,wy,wz"
    else:
        print("qdmp rollout: position-only models are not supported by this command", file=sys.stderr)
        return 2
    np.savetxt(args.out, table, delimiter=",", header=header, comments="", fmt="%.10g")
    print(f"wrote {len(tr.t)} samples to {args.out}")
    if args.plot:
        from . import quat
        from .plots import STYLE, plot_components

        goal = dmp.q_goal if isinstance(dmp, CartesianDMP) else dmp.goal  # the run's goal, hemisphere-aligned
        plot_components(args.plot, f"rollout of {os.path.basename(args.model)}", "e",
                        [("DMP", tr.t, quat.error(goal, tr.q), STYLE["error"])])
        print(f"wrote {args.plot}")
    return 0


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit status 2) and the defaults in the help."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", argparse.ArgumentDefaultsHelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        print(f"{self.prog}: {message} (see --help)", file=sys.stderr)
        sys.exit(2)


def _joined_negative_values(argv: List[str]) -> List[str]:
    """``--goal -1,0,0,0`` as ``--goal=-1,0,0,0``: argparse takes a value that
    starts with '-' for an option, unless it is joined to its option."""
    out: List[str] = []
    i = 0
    while i < len(argv):
        a = argv[i]
        if a.startswith("--") and "=" not in a and i + 1 < len(argv) and len(argv[i + 1]) > 1 \
                and argv[i + 1][0] == "-" and (argv[i + 1][1].isdigit() or argv[i + 1][1] == "."):
            out.append(f"{a}={argv[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def _parser() -> argparse.ArgumentParser:
    from . import __version__

    p = _Parser(prog="qdmp", description="Cartesian DMPs with a correct quaternion formulation.")
    p.add_argument("--version", action="version", version=f"qdmp {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    r = sub.add_parser("reproduce", help="run the paper's simulation study: figures, metrics.json, report.md")
    r.add_argument("--out", default="results", help="output folder (default: results)")
    r.add_argument("--only", nargs="+", metavar="SCENARIO", help="run only these scenarios")
    r.set_defaults(func=_reproduce)
    f = sub.add_parser("fit", help="fit a DMP to one demo file or several (CSV or NPY: t,qw,qx,qy,qz[,x,y,z])")
    f.add_argument("demo", nargs="+", help="demo file(s): CSV with a header t,qw,qx,qy,qz[,x,y,z], or NPY; "
                   "several files are demos of one motion, learnt as one model (its start, goal and tau: the first's)")
    f.add_argument("--out", required=True, help="model file to write (JSON)")
    f.add_argument("--formulation", choices=("error", "ude"), default="error",
                   help="orientation formulation: the quaternion-error DMP or Ude et al.'s")
    f.add_argument("--kernels", type=int, default=60, help=f"Gaussian kernels per component (1..{_core.MAX_KERNELS})")
    f.add_argument("--alpha-z", type=float, default=60.0, help="alpha_z gain (beta_z = alpha_z / 4)")
    f.add_argument("--orientation-only", action="store_true", help="ignore position columns")
    f.set_defaults(func=_fit)
    o = sub.add_parser("rollout", help="roll out a saved model to CSV")
    o.add_argument("model", help="model file (JSON) written by qdmp fit or dmp.save")
    o.add_argument("--goal", type=_parse_quaternion, help="new orientation goal w,x,y,z")
    o.add_argument("--tau", type=float, help="new duration tau [s] (default: the trained one)")
    o.add_argument("--dt", type=float, default=1e-3, help="integration and output step [s]")
    o.add_argument("--out", required=True, help="CSV file to write")
    o.add_argument("--plot", help="also write the error trajectory as a PNG")
    o.set_defaults(func=_rollout)
    return p


def main(argv: Optional[List[str]] = None) -> int:
    """The command line; bad input is one line on stderr and exit status 2, never a traceback."""
    args = _parser().parse_args(_joined_negative_values(sys.argv[1:] if argv is None else list(argv)))
    try:
        return args.func(args)
    except (ValueError, OSError, RuntimeError) as exc:
        print(f"qdmp {args.command}: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
