"""qdmp: Cartesian Dynamic Movement Primitives with a correct quaternion orientation formulation.

Quaternions are [w, x, y, z]; angular velocity is in the base frame. See
docs/conventions.md and the README for the conventions and a quick start.
"""

from . import quat, robot, sim
from .data import default_demo, load_demo
from .dmp import (
    DEFAULT_ALPHA_X,
    CartesianDMP,
    CartesianTrajectory,
    OrientationDMP,
    OrientationTrajectory,
    PositionDMP,
    PositionTrajectory,
)
from .io import FORMAT_NAME, FORMAT_VERSION, load

__version__ = "0.1.0"

__all__ = [
    "quat", "robot", "sim", "OrientationDMP", "PositionDMP", "CartesianDMP", "OrientationTrajectory", "PositionTrajectory",
    "CartesianTrajectory", "DEFAULT_ALPHA_X", "load", "FORMAT_NAME", "FORMAT_VERSION", "default_demo",
    "load_demo", "__version__",
]
