"""Shaping a run online (docs/shaping.md): obstacles for the position, cones for a
tool axis, velocity limits and via-points, for the discrete DMPs.

Obstacles belong to a run (``set_obstacles`` before or during it; moved by calling it
again each cycle) and are not saved; limits and cones belong to the task and are saved
with the model; via-points change the forcing weights of the runs that follow
(``set_via_points``), the trained model stays as it is.
"""

from __future__ import annotations

from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from . import _core
from ._validate import number, positive, quaternion_order, quaternions, vector

__all__ = ["SphereObstacle", "Superquadric", "OrientationCone"]


def _quaternion(name: str, value: Any, order: str) -> np.ndarray:
    q, single = quaternions(name, value, quaternion_order(order))
    if not single:
        raise ValueError(f"{name}: must be one quaternion of shape (4,), got {q.shape[0]} of them")
    return q[0]


def _array(field: str, doc: str) -> property:
    """A read-only array attribute of the C++ object behind ``self._core``."""
    return property(lambda self: np.array(getattr(self._core, field)), doc=doc)


def _number(field: str, doc: str) -> property:
    return property(lambda self: float(getattr(self._core, field)), doc=doc)


# The defaults of an obstacle and a cone, read from the C++ structs that define them (any valid centre and angle).
_OBSTACLE = _core.Obstacle(center=np.zeros(3))
_CONE = _core.OrientationCone(tool_axis=np.array([0.0, 0.0, 1.0]), world_axis=np.array([0.0, 0.0, 1.0]),
                              max_angle=np.pi / 2)


class Superquadric:
    """A convex superquadric obstacle ``sum_i |p_i / radii_i|^exponents_i <= 1``, ``p`` the
    point in the obstacle's axes (``orientation``, [w, x, y, z]; ``order="xyzw"`` for
    scipy's order) around ``center`` (m). Exponents 2 give an ellipsoid, larger ones a
    boxier body (2..20). The motion never enters it inflated by ``margin`` (the radii
    grown by it); its repulsion acts within ``reach`` (m) of that surface, with
    ``gain`` (1: at half the reach it pushes like the DMP's spring stretched by the reach).
    The values are checked in C++, whose messages name the argument.
    """

    def __init__(self, center: Any, radii: Any, exponents: Any = tuple(_OBSTACLE.exponents),
                 orientation: Any = tuple(_OBSTACLE.orientation), *, margin: float = _OBSTACLE.margin,
                 reach: float = _OBSTACLE.reach, gain: float = _OBSTACLE.gain, order: str = "wxyz") -> None:
        self._core = _core.Obstacle(
            center=vector("center", center, 3), radii=vector("radii", radii, 3),
            exponents=vector("exponents", exponents, 3), orientation=_quaternion("orientation", orientation, order),
            margin=number("margin", margin), reach=number("reach", reach), gain=number("gain", gain))

    center = _array("center", "The centre, m (3,).")
    radii = _array("radii", "The semi-axes, m (3,).")
    exponents = _array("exponents", "The exponents (3,).")
    orientation = _array("orientation", "The obstacle's axes, [w, x, y, z] (4,).")
    margin = _number("margin", "The margin the motion keeps, m.")
    reach = _number("reach", "How far beyond the margin the repulsion acts, m.")
    gain = _number("gain", "The repulsion's gain.")

    def distance(self, y: Any) -> float:
        """The distance of ``y`` from the inflated surface along the ray from the centre (< 0 inside;
        for a sphere the distance itself)."""
        return float(self._core.distance(vector("y", y, 3)))

    def __repr__(self) -> str:
        return (f"{type(self).__name__}(center={self.center.tolist()}, radii={self.radii.tolist()}, "
                f"exponents={self.exponents.tolist()}, margin={self.margin:g}, reach={self.reach:g}, gain={self.gain:g})")


class SphereObstacle(Superquadric):
    """A sphere of ``radius`` (m) around ``center``: the motion never comes within
    ``margin`` of it (see :class:`Superquadric`)."""

    def __init__(self, center: Any, radius: float, *, margin: float = _OBSTACLE.margin, reach: float = _OBSTACLE.reach,
                 gain: float = _OBSTACLE.gain) -> None:
        r = positive("radius", radius)
        super().__init__(center, (r, r, r), margin=margin, reach=reach, gain=gain)

    @property
    def radius(self) -> float:
        return float(self._core.radii[0])

    def __repr__(self) -> str:
        return (f"SphereObstacle(center={self.center.tolist()}, radius={self.radius:g}, margin={self.margin:g}, "
                f"reach={self.reach:g}, gain={self.gain:g})")


class OrientationCone:
    """Keeps the tool axis ``R(q) tool_axis`` within ``max_angle`` (rad, in (0, pi)) of
    ``world_axis`` (base frame); the repulsion acts within ``reach`` (rad, below
    ``max_angle``) of the cone's side, with ``gain`` (1: at half the reach it pushes like
    the DMP's spring stretched by the reach). The run's start and goal must lie inside."""

    def __init__(self, tool_axis: Any, world_axis: Any, max_angle: float, *, reach: float = _CONE.reach,
                 gain: float = _CONE.gain) -> None:
        self._core = _core.OrientationCone(tool_axis=vector("tool_axis", tool_axis, 3),
                                           world_axis=vector("world_axis", world_axis, 3),
                                           max_angle=number("max_angle", max_angle), reach=number("reach", reach),
                                           gain=number("gain", gain))

    @classmethod
    def _from_core(cls, core: Any) -> "OrientationCone":
        cone = cls.__new__(cls)
        cone._core = core
        return cone

    tool_axis = _array("tool_axis", "The tool axis in the tool frame, unit (3,).")
    world_axis = _array("world_axis", "The cone's axis in the base frame, unit (3,).")
    max_angle = _number("max_angle", "The cone's half-angle, rad.")
    reach = _number("reach", "How far inside its side the repulsion acts, rad.")
    gain = _number("gain", "The repulsion's gain.")

    def angle(self, q: Any, *, order: str = "wxyz") -> float:
        """The angle of the tool axis at orientation ``q`` from the world axis (rad)."""
        return float(self._core.angle(_quaternion("q", q, order)))

    def __repr__(self) -> str:
        return (f"OrientationCone(tool_axis={self.tool_axis.tolist()}, world_axis={self.world_axis.tolist()}, "
                f"max_angle={self.max_angle:g}, reach={self.reach:g}, gain={self.gain:g})")


def core_obstacles(obstacles: Any) -> List[Any]:
    """The C++ obstacles of a list of :class:`Superquadric` / :class:`SphereObstacle`."""
    if isinstance(obstacles, (Superquadric, str)) or not isinstance(obstacles, Sequence):
        raise ValueError(f"obstacles: must be a list of qdmp.SphereObstacle or qdmp.Superquadric, got "
                         f"{type(obstacles).__name__}")
    out = []
    for i, o in enumerate(obstacles):
        if not isinstance(o, Superquadric):
            raise ValueError(f"obstacles[{i}]: must be a qdmp.SphereObstacle or qdmp.Superquadric, got {type(o).__name__}")
        out.append(o._core)
    return out


def core_cones(cones: Any) -> List[Any]:
    """The C++ cones of a list of :class:`OrientationCone`."""
    if isinstance(cones, (OrientationCone, str)) or not isinstance(cones, Sequence):
        raise ValueError(f"cones: must be a list of qdmp.OrientationCone, got {type(cones).__name__}")
    for i, c in enumerate(cones):
        if not isinstance(c, OrientationCone):
            raise ValueError(f"cones[{i}]: must be a qdmp.OrientationCone, got {type(c).__name__}")
    return [c._core for c in cones]


LIMITS = ("max_velocity", "max_angular_velocity", "max_acceleration", "max_angular_acceleration")


def core_limits(**limits: Any) -> Any:
    """The C++ limits (LIMITS); None: no limit."""
    return _core.MotionLimits(**{name: float("inf") if value is None else number(name, value)
                                 for name, value in limits.items()})


def core_via_points(points: Any, position: bool, orientation: bool, dims: int, order: str) -> List[Any]:
    """The C++ via-points of a list of tuples: (t, y) for a position DMP, (t, q) for an
    orientation DMP, (t, y, q) for a Cartesian one (y or q may be None there)."""
    form = "(t, y, q)" if position and orientation else "(t, y)" if position else "(t, q)"
    if isinstance(points, (str, tuple)) or not isinstance(points, Sequence):
        raise ValueError(f"via_points: must be a list of tuples {form}, got {type(points).__name__}")
    out = []
    for i, p in enumerate(points):
        name = f"via_points[{i}]"
        if not isinstance(p, (tuple, list)) or len(p) != len(form.split(",")):
            raise ValueError(f"{name}: must be a tuple {form}, got {p!r}")
        t = number(f"{name}.time", p[0])
        y = vector(f"{name}.y", p[1], dims) if position and p[1] is not None else None
        q_value = p[-1] if orientation else None
        q = _quaternion(f"{name}.q", q_value, order) if q_value is not None else None
        if y is None and q is None:
            raise ValueError(f"{name}: needs a position, an orientation or both, got neither")
        out.append(_core.ViaPoint(time=t, y=y, q=q))
    return out


class _Shaping:
    """set_obstacles / set_cones / set_limits / set_via_points of the discrete DMPs;
    what a kind takes (obstacles: position; cones: orientation) its class says."""

    _core: Any

    def set_limits(self, max_velocity: Optional[float] = None, max_angular_velocity: Optional[float] = None,
                   max_acceleration: Optional[float] = None, max_angular_acceleration: Optional[float] = None) -> None:
        """Limits on the output (None: none): ``|dy/dt| <= max_velocity`` (m/s), ``|omega| <=
        max_angular_velocity`` (rad/s), ``|d2y/dt2| <= max_acceleration`` (m/s^2), ``|domega/dt| <=
        max_angular_acceleration`` (rad/s^2). The run slows along its own path (its tau
        lengthens), so it reaches the goal on the same path: for the velocities where it would
        pass them, for the accelerations uniformly, by the factor its plan needs (planned here,
        at ``reset`` and at ``set_goal``, from the run's state then; online inputs change the run
        after it: docs/shaping.md). All or nothing; saved with the model."""
        self._core.limits = core_limits(max_velocity=max_velocity, max_angular_velocity=max_angular_velocity,
                                        max_acceleration=max_acceleration,
                                        max_angular_acceleration=max_angular_acceleration)

    @property
    def limits(self) -> Dict[str, Optional[float]]:
        """The limits by name (``max_velocity``, ...); None where there is none."""
        limits = self._core.limits
        return {name: (float(getattr(limits, name)) if np.isfinite(getattr(limits, name)) else None)
                for name in LIMITS}

    def set_via_points(self, points: Any, *, order: str = "wxyz") -> None:
        """Points the run passes at given times (s from its start): a list of tuples
        ``(t, y)`` (position), ``(t, q)`` (orientation), ``(t, y, q)`` (Cartesian; y or q
        may be None). The forcing weights change as little as passes them (a least-squares
        change under constraints, in C++), for the current run from where it is and for
        every run after from its start; ``[]`` restores the trained forcing term. Not for
        Ude's formulation (its orientation is not linear in its weights)."""
        if not self._core.trained:
            raise ValueError("dmp: is not trained: call fit() first (or qdmp.load a saved model)")
        position = hasattr(self._core, "dims")
        orientation = hasattr(self._core, "formulation")
        dims = int(self._core.dims) if position else 3
        self._core.set_via_points(core_via_points(points, position, orientation, dims, order))

    @property
    def via_points(self) -> List[Tuple[Any, ...]]:
        """The via-points as given to :meth:`set_via_points` (tuples)."""
        position = hasattr(self._core, "dims")
        orientation = hasattr(self._core, "formulation")
        out = []
        for p in self._core.via_points:
            parts: Tuple[Any, ...] = (float(p.time),)
            if position:
                parts += (None if p.y is None else np.array(p.y),)
            if orientation:
                parts += (None if p.q is None else np.array(p.q),)
            out.append(parts)
        return out

    def _shaped(self, obstacles: Any, cones: Any, via_points: Any, run: Any, order: str = "wxyz") -> Any:
        """``run()`` with these obstacles, cones and via-points (None: the DMP's own; the
        via-points' quaternions in ``order``), the DMP's own restored afterwards."""
        saved = []
        try:
            if obstacles is not None:
                if not getattr(self, "_takes_obstacles", False):
                    raise ValueError("obstacles: this DMP has no position to keep clear of obstacles")
                saved.append((self._core.set_obstacles, list(self._core.obstacles)))
                self._core.set_obstacles(core_obstacles(obstacles))
            if cones is not None:
                if not getattr(self, "_takes_cones", False):
                    raise ValueError("cones: this DMP has no orientation to keep within cones")
                saved.append((self._core.set_cones, list(self._core.cones)))
                self._core.set_cones(core_cones(cones))
            if via_points is not None:
                saved.append((self._core.set_via_points, list(self._core.via_points)))
                self.set_via_points(via_points, order=order)
            return run()
        finally:
            for restore, value in reversed(saved):
                restore(value)


class _Obstacles:
    """set_obstacles of the DMPs with a 3-D position."""

    _core: Any
    _takes_obstacles = True

    def set_obstacles(self, obstacles: Any) -> None:
        """Obstacles the position keeps clear of, from the next step on: a list of
        :class:`SphereObstacle` / :class:`Superquadric` (``[]``: none). Call it again each
        cycle to move them (the same count allocates nothing in C++). The DMP's current
        position and its goal must lie outside each one's inflated volume (ValueError
        naming the obstacle); a 3-D position DMP only. The run is repelled within each
        obstacle's reach and never enters it; where the goal lies near one, the reach is cut
        to half the goal's distance so that the goal is reached as without it."""
        self._core.set_obstacles(core_obstacles(obstacles))

    @property
    def obstacles(self) -> List[Superquadric]:
        """The current obstacles."""
        out = []
        for core in self._core.obstacles:
            o = Superquadric.__new__(Superquadric)
            o._core = core
            out.append(o)
        return out


class _Cones:
    """set_cones of the DMPs with an orientation."""

    _core: Any
    _takes_cones = True

    def set_cones(self, cones: Any) -> None:
        """Cones the tool axis keeps within, from the next step on: a list of
        :class:`OrientationCone` (``[]``: none), in both formulations, with omega
        continuous. The DMP's current orientation and its goal must lie inside each
        (ValueError naming the cone). Saved with the model."""
        self._core.set_cones(core_cones(cones))

    @property
    def cones(self) -> List[OrientationCone]:
        """The current cones (their axes normalised)."""
        return [OrientationCone._from_core(c) for c in self._core.cones]
