"""The shaping showcase of ``qdmp reproduce`` (not a claim of the paper): the embedded demo's Cartesian DMP
run around a sphere and a boxy superquadric placed on its path, with its tool axis held in a cone the demo
leaves, through a via-point off the demo, and under a speed limit below the demo's peak. Everything is
measured on the runs, with the public API (docs/shaping.md)."""

from __future__ import annotations

from typing import Any, Dict, List, Tuple

import numpy as np

from qdmp import quat
from qdmp.dmp import CartesianDMP
from qdmp.plot import close, scene
from qdmp.shaping import OrientationCone, SphereObstacle, Superquadric

__all__ = ["run"]


def _rotation(angle: float, axis: Any) -> np.ndarray:
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])


def run(ctx: Any) -> Tuple[List[Dict[str, Any]], List[str], List[str]]:
    """The showcase's records, figures and notes (the scenario's Outcome), on ``ctx.demo``, ``ctx.plots``, ``ctx.path``."""
    demo = ctx.demo
    dmp = CartesianDMP().fit(demo.t, demo.y, demo.q)
    tau = float(dmp.model.position.tau)
    dt, duration = 1e-3, 3.0 * tau
    free = dmp.rollout(dt=dt, duration=duration)
    records: List[Dict[str, Any]] = []

    def record(measure: str, value: float, unit: str, target: str) -> None:
        records.append({"scenario": "shaping", "measure": measure, "value": float(value), "unit": unit,
                        "target": target})

    n = len(free.t)
    goal_y, goal_q = free.y[-1], free.q[-1]
    # Obstacles on the path: a sphere at a third of it, a rotated box at two thirds (each centred on it).
    ball = SphereObstacle(free.y[n // 9], 0.02, margin=0.005)
    box = Superquadric(free.y[2 * n // 9], [0.015, 0.03, 0.02], [8.0, 8.0, 6.0], _rotation(0.7, [1.0, 2.0, 0.5]),
                       margin=0.005)
    around = dmp.rollout(dt=dt, duration=duration, obstacles=[ball, box])
    for name, o in (("sphere", ball), ("superquadric", box)):
        record(f"{name} on the path: the demo's run enters it by", -min(o.distance(y) for y in free.y) * 1e3, "mm",
               "(the obstacle is on the path)")
        record(f"{name}: closest approach outside its margin", min(o.distance(y) for y in around.y) * 1e3, "mm",
               "> 0: never inside")
    record("obstacles: goal reached within", np.linalg.norm(around.y[-1] - goal_y) * 1e3, "mm", "<= 1 mm")

    # A cone the demo leaves by 30 deg: about the direction halfway between the start's and the goal's tool
    # axis, for the tool axis (x, y or z) that swings farthest beyond them.
    best = None
    for tool in np.eye(3):
        start_axis, goal_axis = _rotate(free.q[0], tool), _rotate(goal_q, tool)
        world = (start_axis + goal_axis) / np.linalg.norm(start_axis + goal_axis)
        ends = max(_angle(start_axis, world), _angle(goal_axis, world))
        widest = max(_angle(_rotate(q, tool), world) for q in free.q)
        if best is None or widest - ends > best[3] - best[2]:
            best = (tool, world, ends, widest)
    tool, world, ends, widest = best
    max_angle = max(ends + np.radians(5), widest - np.radians(30))
    cone = OrientationCone(tool, world, max_angle=max_angle, reach=min(0.15, 0.5 * (max_angle - ends)))
    held = dmp.rollout(dt=dt, duration=duration, cones=[cone])
    record("cone: the demo's tool axis leaves it by", np.degrees(widest - max_angle), "deg", f"(cone {np.degrees(max_angle):.1f} deg)")
    record("cone: the run's widest tool-axis angle", np.degrees(max(cone.angle(q) for q in held.q)), "deg",
           f"< {np.degrees(max_angle):.1f} deg")
    record("cone: largest change of omega over a step", np.linalg.norm(np.diff(held.omega, axis=0), axis=1).max(),
           "rad/s", "as small as domega dt: continuous")
    record("cone: goal reached within", np.linalg.norm(quat.error(goal_q, held.q[-1])) * 1e3, "mrad", "<= 1 mrad")

    # A via-point 5 cm and 15 deg off the demo at 40 % of its duration.
    k = int(round(0.4 * tau / dt))
    y_via = free.y[k] + np.array([0.0, 0.05, 0.0])
    q_via = quat.mul(_rotation(np.radians(15), [0.0, 0.3, 1.0]), free.q[k])
    through = dmp.rollout(dt=dt, duration=duration, via_points=[(free.t[k], y_via, q_via)])
    record("via-point: position missed by", np.linalg.norm(through.y[k] - y_via) * 1e3, "mm", "<= 0.1 mm")
    record("via-point: orientation missed by", np.linalg.norm(quat.error(q_via, through.q[k])) * 1e3, "mrad",
           "<= 1 mrad")
    record("via-point: goal reached within", np.linalg.norm(through.y[-1] - goal_y) * 1e3, "mm", "<= 1 mm")

    # A speed limit at half the demo's peak.
    peak = float(np.linalg.norm(free.yd, axis=1).max())
    slow = CartesianDMP().fit(demo.t, demo.y, demo.q)
    slow.set_limits(max_velocity=0.5 * peak)
    limited = slow.rollout(dt=dt, duration=2 * duration)
    record("speed limit: peak speed / limit", np.linalg.norm(limited.yd, axis=1).max() / (0.5 * peak), "",
           "<= 1.01")
    gap = max(np.min(np.linalg.norm(free.y - p, axis=1)) for p in limited.y[::10])
    record("speed limit: farthest from the unlimited path", gap * 1e3, "mm", "<= 1 mm")
    record("speed limit: duration, unlimited -> limited", _settled(limited) / _settled(free), "x", "slower, same path")

    figures: List[str] = []
    if ctx.plots:
        close(scene(around, demo, obstacles=[ball, box], via_points=[(free.t[k], y_via, q_via)],
                    title="Shaping showcase: around two obstacles on the demo's path (a via-point marked)",
                    path=ctx.path("shaping_obstacles.png")))
        figures.append("shaping_obstacles.png")
        close(scene(through, demo, via_points=[(free.t[k], y_via, q_via)],
                    title="Shaping showcase: through a via-point 5 cm off the demo", path=ctx.path("shaping_via.png")))
        figures.append("shaping_via.png")
    notes = ["Not a claim of the paper: qdmp's shaping of a run (docs/shaping.md) on the embedded demo's Cartesian "
             "DMP: a 2 cm sphere and a boxy superquadric (exponents 8, 8, 6, rotated) centred on its path, each with a "
             "5 mm margin; a cone the demo's tool axis leaves by 30 deg (about the direction halfway between its start "
             "and goal); a via-point "
             "5 cm and 15 deg off the demo at 40 % of its duration; a speed limit at half the demo's peak speed."]
    return records, figures, notes


def _rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    return quat.mul(quat.mul(q, np.concatenate([[0.0], v])), quat.conj(q))[1:]


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.arctan2(np.linalg.norm(np.cross(a, b)), np.dot(a, b)))


def _settled(run: Any) -> float:
    """The time after which the run moves less than 0.1 mm from its end."""
    far = np.linalg.norm(run.y - run.y[-1], axis=1) > 1e-4
    return float(run.t[np.nonzero(far)[0][-1]]) if far.any() else 0.0
