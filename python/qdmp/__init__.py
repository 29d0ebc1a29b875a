"""qdmp: Cartesian Dynamic Movement Primitives with a correct quaternion orientation formulation.

Quaternions are [w, x, y, z]; angular velocity is in the base frame. See
docs/conventions.md and the README for the conventions and a quick start.
"""

from typing import Any

from . import _core, quat, sim
from ._core import CartesianSample, OrientationSample, PositionSample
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
from .io import FORMAT_NAME, FORMAT_VERSION, load, save
from .rhythmic import RhythmicCartesianDMP, RhythmicOrientationDMP, RhythmicPositionDMP, estimate_period
from .shaping import OrientationCone, SphereObstacle, Superquadric

__version__: str = _core.__version__  # written once, in CMakeLists.txt


def cmake_dir() -> str:
    """The folder to put on ``CMAKE_PREFIX_PATH`` so that ``find_package(qdmp)`` finds the C++ package
    (headers, ``qdmp::core``, ``qdmp::robot``) the wheel installed beside this module."""
    import os

    here = os.path.dirname(os.path.abspath(__file__))
    if not os.path.isfile(os.path.join(here, "lib", "cmake", "qdmp", "qdmpConfig.cmake")):
        raise RuntimeError(f"{here}: holds no C++ package (lib/cmake/qdmp): this qdmp was not installed by pip "
                           "from its wheel")
    return here


def __getattr__(name: str) -> Any:
    # qdmp.robot is imported on first use: a qdmp built without its robot part
    # (KDL, urdfdom) still imports, and qdmp.robot then says what is missing.
    if name == "robot":
        import importlib

        return importlib.import_module(".robot", __name__)
    raise AttributeError(f"module 'qdmp' has no attribute {name!r}")


__all__ = [
    "quat", "sim", "OrientationDMP", "PositionDMP", "CartesianDMP", "OrientationTrajectory", "PositionTrajectory",
    "CartesianTrajectory", "DEFAULT_ALPHA_X", "load", "save", "FORMAT_NAME", "FORMAT_VERSION", "default_demo",
    "load_demo", "cmake_dir", "OrientationSample", "PositionSample", "CartesianSample", "__version__",
    "RhythmicPositionDMP", "RhythmicOrientationDMP", "RhythmicCartesianDMP", "estimate_period",
    "SphereObstacle", "Superquadric", "OrientationCone",
]
