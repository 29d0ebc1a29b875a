"""The names a demo's columns go by in the files users have (CSV headers,
MATLAB variables, DataFrame columns): one table for every loader."""

import re
from typing import Dict, Optional, Tuple

__all__ = ["COLUMN_NAMES", "normalised", "column"]

# Header names understood for each column, after normalisation (lower case,
# separators as "_", a unit in brackets dropped); a name also matches by its
# last two parts ("field.pose.position.x" -> "position_x").
COLUMN_NAMES: Dict[str, Tuple[str, ...]] = {
    "t": ("t", "time", "times", "timestamp", "stamp", "header_stamp", "time_s", "sec", "secs", "seconds"),
    "x": ("x", "px", "pos_x", "position_x", "translation_x", "tx", "p_x"),
    "y": ("y", "py", "pos_y", "position_y", "translation_y", "ty", "p_y"),
    "z": ("z", "pz", "pos_z", "position_z", "translation_z", "tz", "p_z"),
    "qw": ("qw", "w", "q_w", "quat_w", "quaternion_w", "orientation_w", "rotation_w", "ori_w"),
    "qx": ("qx", "q_x", "quat_x", "quaternion_x", "orientation_x", "rotation_x", "ori_x"),
    "qy": ("qy", "q_y", "quat_y", "quaternion_y", "orientation_y", "rotation_y", "ori_y"),
    "qz": ("qz", "q_z", "quat_z", "quaternion_z", "orientation_z", "rotation_z", "ori_z"),
}
_COLUMN_OF = {alias: name for name, aliases in COLUMN_NAMES.items() for alias in aliases}


def normalised(name: str) -> str:
    name = re.sub(r"[\[(].*?[\])]", "", name.strip().lower())  # "t [s]", "time(s)"
    return re.sub(r"[^a-z0-9]+", "_", name).strip("_")


def column(name: str) -> Optional[str]:
    """The demo column a header name stands for, or None."""
    key = normalised(name)
    if key in _COLUMN_OF:
        return _COLUMN_OF[key]
    parts = key.split("_")
    return _COLUMN_OF.get("_".join(parts[-2:])) if len(parts) > 2 else None
