"""The ``qdmp`` command: ``reproduce`` the paper's study, ``fit`` and ``rollout`` your own demos."""

from __future__ import annotations

import argparse
import os
import sys
import time
from typing import Any, List, NoReturn, Optional, Tuple

import numpy as np

from . import _core, _files

__all__ = ["main"]


def _reproduce(args: argparse.Namespace) -> int:
    from .paper import reproduce

    start = time.perf_counter()
    demo = _demo(args.demo, args) if args.demo else None
    if demo is None and (args.topic or args.time_column or args.time_unit != "s"):
        raise ValueError("demo: --topic, --time-column and --time-unit go with --demo FILE")
    result = reproduce(args.out, demo, name=args.demo, only=args.only, log=lambda line: print(line, flush=True))
    for claim, _, verdict in result.claims:
        print(f"  {verdict.split(' (')[0]:>15}: {claim}" + (f" ({verdict.split(' (', 1)[1]}" if " (" in verdict else ""))
    print(f"wrote {args.out}/metrics.json, {args.out}/report.md and the figures in {time.perf_counter() - start:.1f} s")
    return 0


def _demo(path: str, args: argparse.Namespace) -> Any:
    """One demo file, or the poses of ``--topic`` in a ROS bag."""
    from .data import from_rosbag, load_demo

    if args.topic is not None:
        if args.time_column is not None or args.time_unit != "s":
            raise ValueError("time_column: --time-column and --time-unit are for files; a bag's stamps are its own")
        return from_rosbag(path, args.topic, frame=args.frame, child_frame=args.child_frame)
    if args.frame is not None or args.child_frame is not None:
        raise ValueError("frame: --frame and --child-frame pick a transform of a ROS bag's --topic")
    return load_demo(path, time_column=args.time_column, time_unit=args.time_unit)


def _fit(args: argparse.Namespace) -> int:
    from . import CartesianDMP, OrientationDMP

    demos = [_demo(path, args) for path in args.demo]
    with_positions = [d.y is not None for d in demos]
    cartesian = all(with_positions) and not args.orientation_only
    if any(with_positions) and not all(with_positions) and not args.orientation_only:
        raise ValueError("demo: some files have position columns and some do not "
                         "(give --orientation-only to fit the orientations alone)")
    if args.rhythmic:
        return _fit_rhythmic(args, demos, cartesian)
    if args.period is not None:
        raise ValueError("period: --period goes with --rhythmic")
    args.kernels = _core.DEFAULT_KERNELS if args.kernels is None else args.kernels
    args.alpha_z = _core.Gains().alpha_z if args.alpha_z is None else args.alpha_z
    kwargs = dict(n_kernels=args.kernels, alpha_z=args.alpha_z, formulation=args.formulation)
    limits = dict(ude_max_amplification=args.ude_max_amplification, ude_max_deviation=args.ude_max_deviation)
    ts, qs = [d.t for d in demos], [d.q for d in demos]
    several = len(demos) > 1
    if cartesian:
        ys = [d.y for d in demos]
        dmp = (CartesianDMP(**kwargs).fit(ts, ys, qs, **limits) if several
               else CartesianDMP(**kwargs).fit(ts[0], ys[0], qs[0], **limits))
    else:
        dmp = (OrientationDMP(**kwargs).fit(ts, qs, **limits) if several
               else OrientationDMP(**kwargs).fit(ts[0], qs[0], **limits))
    dmp.save(args.out)
    tau = dmp.model.position.tau if isinstance(dmp, CartesianDMP) else dmp.model.tau
    samples = " + ".join(str(len(t)) for t in ts)
    for path, d in zip(args.demo, demos):
        if d.ignored:
            print(f"{path}: left out the columns {', '.join(d.ignored)}")
    name = type(dmp).__name__
    print(f"fitted {'an' if name[0] in 'AEIOU' else 'a'} {name} ({args.formulation}, {args.kernels} kernels) on {len(demos)} "
          f"demo{'s' if several else ''} ({samples} samples), tau = {tau:.3f} s (of the first); wrote {args.out}")
    return 0


def _fit_rhythmic(args: argparse.Namespace, demos: List[Any], cartesian: bool) -> int:
    from .rhythmic import DEFAULT_RHYTHMIC_ALPHA_Z, RhythmicCartesianDMP, RhythmicOrientationDMP

    if args.formulation != "error":
        raise ValueError("formulation: a rhythmic DMP has the error formulation only (docs/rhythmic.md)")
    kind = RhythmicCartesianDMP if cartesian else RhythmicOrientationDMP
    dmp: Any = kind(n_kernels=_core.RHYTHMIC_KERNELS if args.kernels is None else args.kernels,
                    alpha_z=DEFAULT_RHYTHMIC_ALPHA_Z if args.alpha_z is None else args.alpha_z)
    ts, qs = [d.t for d in demos], [d.q for d in demos]
    one = len(demos) == 1
    if cartesian:
        ys = [d.y for d in demos]
        dmp.fit(ts[0] if one else ts, ys[0] if one else ys, qs[0] if one else qs, period=args.period)
    else:
        dmp.fit(ts[0] if one else ts, qs[0] if one else qs, period=args.period)
    dmp.save(args.out)
    for path, d in zip(args.demo, demos):
        if d.ignored:
            print(f"{path}: left out the columns {', '.join(d.ignored)}")
    how = "given" if args.period is not None else "estimated"
    samples = " + ".join(str(len(t)) for t in ts)
    print(f"fitted a {kind.__name__} ({dmp.n_kernels} kernels) on {len(demos)} recording{'' if one else 's'} "
          f"({samples} samples), period = {dmp.model.period:.4f} s ({how}, of the first); wrote {args.out}")
    return 0


def _numbers(what: str, count: Optional[int] = None) -> Any:
    """An argparse type: comma-separated numbers (``count`` of them when given)."""
    def parse(text: str) -> np.ndarray:
        try:
            values = [float(v) for v in text.split(",")]
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what} numbers, got {text!r}") from None
        if count is not None and len(values) != count:
            raise argparse.ArgumentTypeError(f"expected {count} numbers {what}, got {len(values)}")
        return np.array(values)
    return parse


def _names(prefix: str, values: np.ndarray) -> str:
    return ",".join(f"{prefix}{k}" for k in range(values.shape[1]))


def _rollout(args: argparse.Namespace) -> int:
    from . import CartesianDMP, OrientationDMP, PositionDMP, load
    from .rhythmic import RhythmicCartesianDMP, RhythmicOrientationDMP, RhythmicPositionDMP

    dmp = load(args.model)
    rhythmic = isinstance(dmp, (RhythmicPositionDMP, RhythmicOrientationDMP, RhythmicCartesianDMP))
    for given, name in ((args.goal, "goal"), (args.goal_position, "goal_position"), (args.tau, "tau")):
        if rhythmic and given is not None:
            raise ValueError(f"{name}: a rhythmic model has an anchor and a period, not a goal or a tau "
                             f"(--period, --time-scale, --cycles, --duration)")
    for given, name in ((args.period, "period"), (args.cycles, "cycles"), (args.duration, "duration")):
        if not rhythmic and given is not None:
            raise ValueError(f"{name}: --{name} is for rhythmic models (--tau or --time-scale here)")
    if isinstance(dmp, OrientationDMP) and args.goal_position is not None:
        raise ValueError("goal_position: this model has no position part (it is an OrientationDMP)")
    if isinstance(dmp, PositionDMP) and args.goal is not None:
        raise ValueError("goal: this model has no orientation part (it is a PositionDMP); use --goal-position")
    if (args.demo or args.plot_frames) and not args.plot:
        raise ValueError("plot: --demo and --plot-frames go with --plot FILE")
    if args.plot_frames and not isinstance(dmp, (CartesianDMP, RhythmicCartesianDMP)):
        raise ValueError("plot_frames: needs a Cartesian model (positions and orientations)")
    columns: List[Tuple[str, np.ndarray]]
    tr: Any
    if rhythmic:
        tr = dmp.rollout(dt=args.dt, duration=args.duration, cycles=args.cycles, period=args.period,
                         time_scale=args.time_scale)
        columns = [("t", tr.t)]
        if hasattr(tr, "y"):
            columns += [("x,y,z" if tr.y.shape[1] == 3 else _names("y", tr.y), tr.y)]
        if hasattr(tr, "q"):
            columns += [("qw,qx,qy,qz", tr.q), ("wx,wy,wz", tr.omega)]
        else:
            columns += [(_names("yd", tr.yd), tr.yd)]
    elif isinstance(dmp, CartesianDMP):
        tr = dmp.rollout(dt=args.dt, tau=args.tau, time_scale=args.time_scale, y_goal=args.goal_position,
                         q_goal=args.goal)
        columns = [("t", tr.t), ("x,y,z" if tr.y.shape[1] == 3 else _names("y", tr.y), tr.y),
                   ("qw,qx,qy,qz", tr.q), ("wx,wy,wz", tr.omega)]
    elif isinstance(dmp, OrientationDMP):
        tr = dmp.rollout(dt=args.dt, tau=args.tau, time_scale=args.time_scale, goal=args.goal)
        columns = [("t", tr.t), ("qw,qx,qy,qz", tr.q), ("wx,wy,wz", tr.omega)]
    else:
        tr = dmp.rollout(dt=args.dt, tau=args.tau, time_scale=args.time_scale, goal=args.goal_position)
        columns = [("t", tr.t), ("x,y,z" if tr.y.shape[1] == 3 else _names("y", tr.y), tr.y),
                   (_names("yd", tr.yd), tr.yd)]
    table = np.hstack([v.reshape(len(tr.t), -1) for _, v in columns]) + 0.0  # + 0.0: no "-0" in the file
    _files.write_with(args.out, lambda b: np.savetxt(b, table, delimiter=",", header=",".join(n for n, _ in columns),
                                                     comments="", fmt="%.10g"))
    print(f"wrote {len(tr.t)} samples to {args.out}")
    if args.plot:
        from . import plot

        demo = _demo(args.demo, args) if args.demo else None
        goal = (None if isinstance(dmp, (PositionDMP, RhythmicPositionDMP)) else
                dmp.q_goal if isinstance(dmp, CartesianDMP) else
                dmp.q_anchor if isinstance(dmp, RhythmicCartesianDMP) else
                dmp.anchor if rhythmic else dmp.goal)
        title = f"Rollout of {os.path.basename(args.model)}" + (
            f" against {os.path.basename(args.demo)}" if args.demo else "")
        if rhythmic and demo is not None:  # the recording's cycles folded on the run's last one
            plot.close(plot.cycles(tr, demo, dmp=dmp, title=title, path=args.plot))
        else:
            plot.close(plot.trajectory(tr, demo, dmp=dmp, goal=goal, title=title, path=args.plot))
        print(f"wrote {args.plot}")
        if args.plot_frames:
            plot.close(plot.frames(tr, demo, path=args.plot_frames))
            print(f"wrote {args.plot_frames}")
    return 0


class _HelpWithDefaults(argparse.ArgumentDefaultsHelpFormatter):
    """Shows an option's default, unless its help already says it or it has none."""

    def _get_help_string(self, action: argparse.Action) -> Optional[str]:
        text = action.help or ""
        if "default" in text or action.default is None or action.default is False:
            return text
        return super()._get_help_string(action)


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit status 2) and the defaults in the help."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", _HelpWithDefaults)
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


def _time_options(parser: argparse.ArgumentParser, prefix: str = "") -> None:
    from ._validate import TIME_UNITS

    parser.add_argument("--time-column", metavar="NAME", help=f"{prefix}the demo file's time column, where its header "
                        "names several (rostopic echo -p: %%time or field.header.stamp) or none by a known name")
    parser.add_argument("--time-unit", choices=tuple(TIME_UNITS), default="s",
                        help=f"{prefix}the unit of the demo file's time stamps")


class _CMakeDir(argparse.Action):
    def __call__(self, parser: argparse.ArgumentParser, *args: Any) -> None:
        from . import cmake_dir

        try:
            print(cmake_dir())
        except RuntimeError as exc:
            parser.exit(2, f"qdmp: {exc}\n")
        parser.exit(0)


def _parser() -> argparse.ArgumentParser:
    from . import __version__

    p = _Parser(prog="qdmp", description="Cartesian DMPs with a correct quaternion formulation.")
    p.add_argument("--version", action="version", version=f"qdmp {__version__}")
    p.add_argument("--cmake-dir", action=_CMakeDir, nargs=0,
                   help="print the folder to put on CMAKE_PREFIX_PATH for find_package(qdmp) and exit")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    r = sub.add_parser("reproduce", help="run the paper's simulation study: figures, metrics.json, report.md")
    r.add_argument("--out", default="results", help="output folder")
    r.add_argument("--only", nargs="+", metavar="SCENARIO", help="run only these scenarios (default: all)")
    r.add_argument("--demo", metavar="FILE", help="run the study on your own recording (any file qdmp fit reads) "
                   "instead of the embedded demo: every scenario that applies to it")
    r.add_argument("--topic", help="with --demo: its ROS bag topic")
    r.add_argument("--frame", help="with --demo and --topic: the tf parent frame")
    r.add_argument("--child-frame", help="with --demo and --topic: the tf child frame")
    _time_options(r, "with --demo: ")
    r.set_defaults(func=_reproduce)
    f = sub.add_parser("fit", help="fit a DMP (discrete or --rhythmic) to one demo file or several (CSV, TSV, NPY, "
                       "MAT or a ROS bag)")
    f.add_argument("demo", nargs="+", help="demo file(s): CSV/TSV with a header naming t, qw, qx, qy, qz and "
                   "optionally x, y, z in any order; NPY (N, 5) [t, qw, qx, qy, qz] or (N, 8) [t, x, y, z, qw, qx, "
                   "qy, qz]; or a ROS bag with --topic. Several files are demos of one motion, learnt as one model "
                   "(its start, goal and tau: the first's)")
    f.add_argument("--topic", help="the pose topic of a ROS 1/ROS 2 bag (PoseStamped, TransformStamped, "
                   "tf2_msgs/TFMessage, Pose, Odometry, ...); needs qdmp[ros]")
    _time_options(f)
    f.add_argument("--frame", help="of a tf topic: the transform's parent frame (header.frame_id)")
    f.add_argument("--child-frame", help="of a tf topic: the transform's child frame (child_frame_id)")
    f.add_argument("--out", required=True, help="model file to write (JSON; required)")
    f.add_argument("--formulation", choices=("error", "ude"), default="error",
                   help="orientation formulation: the quaternion-error DMP or Ude et al.'s")
    f.add_argument("--kernels", type=int, help=f"kernels per component (1..{_core.MAX_KERNELS}; default "
                   f"{_core.DEFAULT_KERNELS}, rhythmic {_core.RHYTHMIC_KERNELS})")
    f.add_argument("--alpha-z", type=float, help=f"alpha_z gain, beta_z = alpha_z / 4 (default {_core.Gains().alpha_z:g}, "
                   f"rhythmic {_core.RHYTHMIC_ALPHA_Z:g})")
    f.add_argument("--rhythmic", action="store_true", help="fit a rhythmic DMP to a recording of a few cycles "
                   "(docs/rhythmic.md): orientation, or Cartesian with position columns")
    f.add_argument("--period", type=float, metavar="S", help="with --rhythmic: the period in seconds (default: "
                   "estimated from the recording)")
    f.add_argument("--orientation-only", action="store_true", help="fit the orientations alone, leaving out positions")
    f.add_argument("--ude-max-amplification", type=float, default=_core.FitOptions().ude_max_amplification,
                   metavar="FACTOR", help="with --formulation ude: refuse a demo along which eq. (8) would amplify a "
                   "deviation across its path more than this (inf: no check; docs/conventions.md)")
    f.add_argument("--ude-max-deviation", type=float, default=_core.FitOptions().ude_max_deviation,
                   metavar="RAD", help="with --formulation ude: refuse a demo that the model's own run from its start "
                   "to its goal leaves by more than this (inf: no check; docs/conventions.md)")
    f.set_defaults(func=_fit)
    o = sub.add_parser("rollout", help="roll out a saved model to CSV")
    o.add_argument("model", help="model file (JSON) written by qdmp fit or dmp.save")
    o.add_argument("--goal", type=_numbers("w,x,y,z", 4), help="new orientation goal w,x,y,z (default: the trained one)")
    o.add_argument("--goal-position", type=_numbers("x,y,z"), metavar="X,Y,Z",
                   help="new position goal x,y,z (default: the trained one)")
    o.add_argument("--tau", type=float, help="the run's duration tau [s] (default: the trained one, the demo's)")
    o.add_argument("--time-scale", type=float, metavar="FACTOR",
                   help="the run's duration relative to the trained one (2: twice as slow); instead of --tau")
    o.add_argument("--period", type=float, metavar="S", help="a rhythmic model's period [s] (default: the trained one)")
    o.add_argument("--cycles", type=float, help=f"a rhythmic model's run in periods (default: {_core.RHYTHMIC_ROLLOUT_CYCLES:g})")
    o.add_argument("--duration", type=float, metavar="S", help="a rhythmic model's run in seconds, instead of --cycles")
    o.add_argument("--dt", type=float, default=_core.CONTROL_PERIOD, help="integration and output step [s]")
    o.add_argument("--out", required=True, help="CSV file to write (required)")
    o.add_argument("--plot", metavar="PNG", help="also draw the rollout: positions, quaternions and e_Q (a rhythmic "
                   "model with --demo: its last cycle on the recording's cycles)")
    o.add_argument("--demo", help="with --plot: a demo file (as for fit) drawn under the rollout")
    o.add_argument("--topic", help="with --demo: its ROS bag topic")
    _time_options(o, "with --demo: ")
    o.add_argument("--frame", help="with --demo and --topic: the tf parent frame")
    o.add_argument("--child-frame", help="with --demo and --topic: the tf child frame")
    o.add_argument("--plot-frames", metavar="PNG", help="with --plot: also the 3D path with orientation frames "
                   "(Cartesian models; needs pytransform3d)")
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
