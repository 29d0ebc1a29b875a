"""Argument checks of the Python layer: shapes and dtypes, with the argument's name.

Values (NaN, norms, monotonic time, gains) are checked once, in C++, whose
messages also name the argument; here we make sure the arrays have the shape
the C++ side expects, so that every wrong input raises ``ValueError``.
"""

from __future__ import annotations

import sys
from typing import Any, Optional, Tuple

import numpy as np

__all__ = ["real_array", "quaternions", "quaternion_order", "poses", "vectors", "vector",
           "time_vector", "seconds_per", "TIME_UNITS", "number", "optional_number", "integer", "positive", "optional_vector", "QUATERNION_ORDERS", "POSE_COLUMNS"]

QUATERNION_ORDERS = ("wxyz", "xyzw")  # qdmp's (and the paper's) order; scipy's and Eigen's coeffs()
POSE_COLUMNS = ("x", "y", "z", "qw", "qx", "qy", "qz")  # the (N, 7) pose layout of pytransform3d


def real_array(name: str, value: Any) -> np.ndarray:
    """``value`` as a C-contiguous float64 array; ValueError if it is not real numbers."""
    if value is None:
        raise ValueError(f"{name}: is required, got None")
    try:
        arr = np.asarray(value)
    except Exception as exc:  # ragged lists and the like
        raise ValueError(f"{name}: must be an array of real numbers ({exc})") from None
    if arr.dtype == object or arr.dtype == bool or not np.issubdtype(arr.dtype, np.number):
        raise ValueError(f"{name}: must be an array of real numbers, got dtype {arr.dtype}")
    if np.iscomplexobj(arr):
        raise ValueError(f"{name}: must be real, got complex numbers")
    arr = np.asarray(arr, dtype=np.float64, order="C")
    if not np.all(np.isfinite(arr)):
        # Located as C++ locates it (a vector is a column), so that the message is one whichever side finds it.
        rows = arr.reshape(len(arr), -1) if arr.ndim else arr.reshape(1, 1)
        row, column = np.argwhere(~np.isfinite(rows))[0]
        raise ValueError(f"{name}: contains NaN or Inf at row {row}, column {column}")
    return arr


def _rows(name: str, value: Any, width: int, what: str) -> Tuple[np.ndarray, bool]:
    arr = real_array(name, value)
    if arr.ndim == 1 and arr.shape[0] == width:
        return arr[np.newaxis, :], True
    if arr.ndim == 2 and arr.shape[1] == width:
        return arr, False
    raise ValueError(f"{name}: must be {what} of shape ({width},) or a stack of shape (N, {width}), got shape {arr.shape}")


def quaternion_order(order: Any) -> str:
    """``order`` checked: ``"wxyz"`` (qdmp's) or ``"xyzw"`` (scipy's ``as_quat()``)."""
    if not isinstance(order, str) or order.lower() not in QUATERNION_ORDERS:
        raise ValueError(f"order: must be 'wxyz' or 'xyzw' (scipy's), got {order!r}")
    return order.lower()


def _scipy_rotation(value: Any) -> Optional[np.ndarray]:
    """[w, x, y, z] of a scipy ``Rotation`` ((4,) or (N, 4)), or None for anything else.

    scipy is not imported here: a ``Rotation`` can only exist once it is."""
    transform = sys.modules.get("scipy.spatial.transform")
    if transform is None or not isinstance(value, transform.Rotation):
        return None
    xyzw = np.asarray(value.as_quat(), dtype=np.float64)  # scalar last, scipy's order
    return np.ascontiguousarray(xyzw[..., [3, 0, 1, 2]])


def quaternions(name: str, value: Any, order: str = "wxyz") -> Tuple[np.ndarray, bool]:
    """A stack (N, 4) of [w, x, y, z] rows and whether a single (4,) was given.

    ``value``: quaternions in ``order`` (``"xyzw"``: reordered to [w, x, y, z])
    or a scipy ``Rotation`` (single or a stack; ``order`` does not apply)."""
    rotation = _scipy_rotation(value)
    if rotation is not None:
        value, order = rotation, "wxyz"
    arr, single = _rows(name, value, 4, f"a quaternion [{', '.join(quaternion_order(order))}]")
    if order == "xyzw":
        arr = np.ascontiguousarray(arr[:, [3, 0, 1, 2]])
    return arr, single


def poses(name: str, value: Any, order: str = "wxyz") -> Tuple[np.ndarray, np.ndarray]:
    """Positions (N, 3) and quaternions (N, 4) [w, x, y, z] of poses (N, 7)
    ``[x, y, z, qw, qx, qy, qz]`` (``order="xyzw"``: ``[x, y, z, qx, qy, qz, qw]``)."""
    arr = real_array(name, value)
    if arr.ndim != 2 or arr.shape[1] != 7:
        layout = "x, y, z, qw, qx, qy, qz" if quaternion_order(order) == "wxyz" else "x, y, z, qx, qy, qz, qw"
        raise ValueError(f"{name}: must be poses of shape (N, 7) [{layout}], got shape {arr.shape}")
    q, _ = quaternions(name, arr[:, 3:], order)
    return np.ascontiguousarray(arr[:, :3]), q


def vectors(name: str, value: Any, width: int = 3) -> Tuple[np.ndarray, bool]:
    """A stack (N, width) and whether a single (width,) was given."""
    return _rows(name, value, width, "a vector")


def vector(name: str, value: Any, size: int) -> np.ndarray:
    arr = real_array(name, value)
    if arr.shape != (size,):
        raise ValueError(f"{name}: must have shape ({size},), got shape {arr.shape}")
    return arr


def optional_vector(name: str, value: Any, size: int) -> Optional[np.ndarray]:
    return None if value is None else vector(name, value, size)


# Seconds per unit of the time stamps a user may give (``time_unit=``, ``--time-unit``).
TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}


def seconds_per(time_unit: Any) -> float:
    """The seconds in one ``time_unit`` (s, ms, us, ns)."""
    if not isinstance(time_unit, str) or time_unit not in TIME_UNITS:
        raise ValueError(f"time_unit: must be one of {', '.join(map(repr, TIME_UNITS))}, got {time_unit!r}")
    return TIME_UNITS[time_unit]


def time_vector(name: str, value: Any, time_unit: str = "s") -> np.ndarray:
    """Times (N,) in seconds, from stamps in ``time_unit``."""
    scale = seconds_per(time_unit)
    arr = real_array(name, value)
    if arr.ndim != 1:
        raise ValueError(f"{name}: must be one-dimensional (N,), got shape {arr.shape} (several demos: a list of arrays)")
    return arr if scale == 1.0 else arr * scale


def _real_number(name: str, value: Any, what: str) -> float:
    """A real number given as one (not a string, a bool or an array of several)."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name}: must be {what}, got {value!r} ({type(value).__name__})")
    return float(value)


def number(name: str, value: Any) -> float:
    """A real number given as one, for the C++ side to check its value (its range, NaN and infinity), which it
    does for every argument it takes: one check, one message."""
    return _real_number(name, value, "a number")


def optional_number(name: str, value: Any) -> Optional[float]:
    """None, or a number as :func:`number` takes it."""
    return None if value is None else number(name, value)


# The range of a C int, which the C++ side takes counts in.
_C_INT = (-2**31, 2**31 - 1)


def integer(name: str, value: Any) -> int:
    """An integer given as one, for the C++ side to check its range (one check, one message); only one a C int
    cannot hold is refused here."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name}: must be an integer, got {value!r} ({type(value).__name__})")
    if not _C_INT[0] <= value <= _C_INT[1]:
        raise ValueError(f"{name}: must be an integer in {_C_INT[0]}..{_C_INT[1]} (a C int), got {value}")
    return int(value)


def positive(name: str, value: Any) -> float:
    """A number > 0 of an argument the Python layer alone takes (a scale, a count of cycles)."""
    number = _real_number(name, value, "a number > 0")
    if not np.isfinite(number) or number <= 0.0:
        raise ValueError(f"{name}: must be a finite number > 0, got {value!r}")
    return number
