"""The KUKA LWR4+ (or any serial arm) through KDL, and the control loop driven by a DMP.

Jacobians have rows ``[v; omega]`` at the flange, in the base frame (KDL's
convention); orientations are quaternions ``[w, x, y, z]``. The loop runs in
C++ with the GIL released: each period it reads the (simulated) robot, maps
the DMP's twist to joint velocities with a damped least-squares pseudo-inverse
and a closed-loop correction (CLIK), clamps to the joint limits (and reports
it), commands the robot, and steps the DMP with the measured orientation.
"""

from __future__ import annotations

import importlib.util
import os
import warnings
from dataclasses import dataclass
from typing import Any, Dict, Optional, Tuple

import numpy as np

from . import _core
from ._validate import integer, number, real_array, vector
from .dmp import CartesianDMP, OrientationDMP
from .rhythmic import RhythmicCartesianDMP, RhythmicOrientationDMP

try:
    from . import _robot
except ImportError:
    if importlib.util.find_spec(f"{__package__}._robot") is not None:
        raise  # built, but it could not load (a library of KDL or urdfdom missing): as it says
    raise ImportError("qdmp.robot: this qdmp was built without its robot part (KDL and urdfdom); install "
                      "liborocos-kdl-dev and liburdfdom-dev and rebuild with QDMP_BUILD_ROBOT=ON (the default)") from None

__all__ = ["LWR4p", "KinematicChain", "LoopResult", "run_loop", "EXPERIMENT_SEED", "experiment_demo",
           "experiment_start"]

# IK seed for the paper's experiment start (section 5): its solution keeps
# every joint at least 26% of its range from its limits over the whole run
# (defined once, in cpp/include/qdmp/robot/experiment.hpp).
EXPERIMENT_SEED: np.ndarray = np.array(_robot.EXPERIMENT_SEED)

# The loop's and the velocity IK's defaults, read from the C++ struct that defines them; only wall_clock and
# realtime differ: the C++ loop drives an arm by default, run_loop a simulated one, back to back.
_LOOP = _robot.LoopConfig()


def experiment_demo() -> Any:
    """The demo of the paper's experiment (section 5): the embedded generator
    from its Q0 to Qg over 5 s, a pace the arm's joint-velocity limits allow."""
    from .data import Demo

    t, q, y = _robot.experiment_demo()
    return Demo(t=t, q=q, y=y)


def experiment_start(robot: "KinematicChain", q0: Any) -> np.ndarray:
    """Joint angles with the flange at the experiment seed's position and orientation ``q0``."""
    return np.array(_robot.experiment_start(robot._chain, vector("q0", q0, 4)))


class KinematicChain:
    """A serial chain of revolute joints: from standard DH rows ``(N, 4)`` =
    ``[a, alpha, d, theta]`` with joint limits, or from a URDF file."""

    def __init__(self, dh: Any = None, lower: Any = None, upper: Any = None, velocity: Any = None, *,
                 _chain: Any = None) -> None:
        if _chain is not None:
            self._chain = _chain
            return
        rows = real_array("dh", dh)
        if rows.ndim != 2 or rows.shape[1] != 4 or rows.shape[0] < 1:
            raise ValueError(f"dh: must have shape (N, 4) = [a, alpha, d, theta] rows, got {rows.shape}")
        n = rows.shape[0]
        self._chain = _robot.KinematicChain(rows, vector("lower", lower, n), vector("upper", upper, n),
                                            vector("velocity", velocity, n))

    @classmethod
    def from_urdf(cls, path: Any, base_link: str, tip_link: str) -> "KinematicChain":
        """Reads a URDF file with urdfdom (no ROS); the joints from base_link to tip_link."""
        return cls(_chain=_robot.KinematicChain.from_urdf(os.fspath(path), str(base_link), str(tip_link)))

    @property
    def dof(self) -> int:
        return self._chain.dof

    @property
    def limits(self) -> Dict[str, np.ndarray]:
        return {"lower": self._chain.lower, "upper": self._chain.upper, "velocity": self._chain.velocity_limits}

    def _joints(self, name: str, q: Any) -> np.ndarray:
        return vector(name, q, self.dof)

    def fk(self, q: Any) -> Tuple[np.ndarray, np.ndarray]:
        """Flange ``(position (3,), quaternion (4,))`` at joint angles q."""
        return self._chain.fk(self._joints("q", q))

    def jacobian(self, q: Any) -> np.ndarray:
        """Geometric Jacobian (6, dof): rows [v; omega], base frame."""
        return self._chain.jacobian(self._joints("q", q))

    def ik_velocity(self, q: Any, v: Any, omega: Any, damping: float = _LOOP.damping, *,
                    manipulability_damping: bool = _LOOP.manipulability_damping,
                    threshold: float = _LOOP.threshold) -> np.ndarray:
        """Joint velocities for the twist (v, omega): ``J^T (J J^T + lambda^2 I)^-1 [v; omega]``."""
        return self._chain.ik_velocity(self._joints("q", q), vector("v", v, 3), vector("omega", omega, 3),
                                       number("damping", damping), bool(manipulability_damping),
                                       number("threshold", threshold))

    def inverse_kinematics(self, position: Any, orientation: Any, q_init: Any, *, tolerance: float = _robot.IK_TOLERANCE,
                           max_iterations: int = _robot.IK_MAX_ITERATIONS) -> np.ndarray:
        """Joint angles reaching the pose, by damped Newton steps from q_init (limits respected)."""
        return self._chain.inverse_kinematics(vector("position", position, 3), vector("orientation", orientation, 4),
                                              self._joints("q_init", q_init), number("tolerance", tolerance),
                                              integer("max_iterations", max_iterations))

    def apply_limits(self, q: Any, qdot: Any, dt: float) -> Tuple[np.ndarray, bool, bool]:
        """``(qdot_limited, velocity_scaled, position_clamped)``: never silent."""
        return self._chain.apply_limits(self._joints("q", q), self._joints("qdot", qdot), number("dt", dt))


class LWR4p(KinematicChain):
    """The KUKA LWR4+: standard DH; at q = 0 the flange is at z = 1.1785 m."""

    def __init__(self) -> None:
        super().__init__(_chain=_robot.KinematicChain.lwr4p())


@dataclass(frozen=True)
class LoopResult:
    """Per-cycle log of a loop run and its timing statistics (seconds)."""

    t: np.ndarray
    q_joints: np.ndarray
    qdot: np.ndarray
    position: np.ndarray
    orientation: np.ndarray
    q_dmp: np.ndarray
    omega_dmp: np.ndarray
    y_dmp: np.ndarray
    limit_flags: np.ndarray  # bit 0: velocity scaled, bit 1: position clamped, bit 2: stopped (zero commanded)
    compute_time: np.ndarray
    lateness: np.ndarray
    timing: Dict[str, Any]


def run_loop(dmp: Any, robot: KinematicChain, q_joints0: Any, duration: Optional[float] = None,
             period: float = _LOOP.period, *, wall_clock: bool = False, realtime: bool = False,
             damping: float = _LOOP.damping, manipulability_damping: bool = _LOOP.manipulability_damping,
             clik: bool = _LOOP.clik, position_gain: float = _LOOP.position_gain,
             orientation_gain: float = _LOOP.orientation_gain, feed_robot_to_dmp: bool = _LOOP.feed_robot_to_dmp,
             servo_time_constant: float = _LOOP.servo_time_constant, log_capacity: int = _LOOP.log_capacity,
             reset: bool = True, limit_avoidance_gain: float = _LOOP.limit_avoidance_gain) -> LoopResult:
    """Drives a simulated ``robot`` from joint angles ``q_joints0`` with ``dmp``.

    An :class:`~qdmp.OrientationDMP` or :class:`~qdmp.RhythmicOrientationDMP`
    commands the orientation while the flange position is held; a
    :class:`~qdmp.CartesianDMP` or :class:`~qdmp.RhythmicCartesianDMP` commands
    both. ``duration`` defaults to the DMP's tau (a rhythmic DMP: five periods).
    ``wall_clock=True`` sleeps to absolute 1 kHz deadlines
    (``clock_nanosleep``); ``realtime=True`` then also tries mlockall and
    SCHED_FIFO (reported in ``timing["realtime_message"]``). The pose log is a
    preallocated ring: ``log_capacity=N`` keeps the last N cycles (0: all,
    up to 1000000), with their compute time and lateness; ``timing`` has the
    median and p99 over the kept cycles and the maxima over all of them. The DMP is reset
    first unless ``reset=False``. After every correction the joint command
    respects the position and velocity limits together; a start outside the
    limits is refused, naming the joint. With ``servo_time_constant`` the
    simulated arm follows the command through a first-order lag, and the
    position limits are kept for where it comes to rest if zero is commanded
    (it carries on after each command), so the lagging joints never pass
    them either. The limits are constraints of the velocity IK: a joint that
    would pass its bound is held at it and the other joints keep the task
    (saturation in the null space), wherever that is feasible inside the
    limits. On a redundant arm (more than 6 joints) the null-space projection
    of ``limit_avoidance_gain`` (0: off) also keeps the joints away from their
    limits without changing the motion.
    The command is never non-finite: where the DMP's output, the joint
    command or the joint reading is not finite, or the DMP's step fails, the
    loop commands zero velocity and stops; the result keeps the log up to
    there, ``timing["stopped"]`` says why, and a RuntimeWarning is issued.
    """
    if not isinstance(robot, KinematicChain):
        raise ValueError(f"robot: must be a qdmp.robot.KinematicChain (e.g. LWR4p()), got {type(robot).__name__}")
    kinds = (OrientationDMP, CartesianDMP, RhythmicOrientationDMP, RhythmicCartesianDMP)
    if not isinstance(dmp, kinds):
        raise ValueError(f"dmp: must be a qdmp.OrientationDMP, CartesianDMP, RhythmicOrientationDMP or "
                         f"RhythmicCartesianDMP, got {type(dmp).__name__}")
    dmp._require_fitted()
    if reset:
        dmp.reset()
    whole = _core.RHYTHMIC_ROLLOUT_CYCLES * dmp.period if isinstance(dmp, kinds[2:]) else dmp.tau
    span = whole if duration is None else number("duration", duration)
    config = _robot.LoopConfig(period=number("period", period), duration=span, wall_clock=bool(wall_clock),
                                    realtime=bool(realtime), damping=number("damping", damping),
                                    manipulability_damping=bool(manipulability_damping), clik=bool(clik),
                                    position_gain=number("position_gain", position_gain),
                                    orientation_gain=number("orientation_gain", orientation_gain),
                                    feed_robot_to_dmp=bool(feed_robot_to_dmp),
                                    log_capacity=integer("log_capacity", log_capacity),
                                    limit_avoidance_gain=number("limit_avoidance_gain", limit_avoidance_gain))
    q0 = vector("q_joints0", q_joints0, robot.dof)
    out = _robot.run(dmp._core, robot._chain, q0, config, number("servo_time_constant", servo_time_constant))
    result = LoopResult(*out)
    if result.timing["stopped"]:
        warnings.warn(f"run_loop: {result.timing['stopped']}", RuntimeWarning, stacklevel=2)
    return result
