"""Poses from ROS 1 and ROS 2 bags, read with the ``rosbags`` package (no ROS install needed)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Tuple

import numpy as np

__all__ = ["read_poses", "typestore", "POSE_TYPES"]

# Where each message type keeps its pose: (stamped message -> header or None,
# message -> (translation-like, rotation-like)).
_Pose = Tuple[Any, Any]
POSE_TYPES: Dict[str, Tuple[Callable[[Any], Any], Callable[[Any], _Pose]]] = {
    "geometry_msgs/msg/PoseStamped": (lambda m: m.header, lambda m: (m.pose.position, m.pose.orientation)),
    "geometry_msgs/msg/PoseWithCovarianceStamped": (lambda m: m.header,
                                                    lambda m: (m.pose.pose.position, m.pose.pose.orientation)),
    "geometry_msgs/msg/TransformStamped": (lambda m: m.header,
                                           lambda m: (m.transform.translation, m.transform.rotation)),
    "nav_msgs/msg/Odometry": (lambda m: m.header, lambda m: (m.pose.pose.position, m.pose.pose.orientation)),
    "geometry_msgs/msg/Pose": (lambda m: None, lambda m: (m.position, m.orientation)),
    "geometry_msgs/msg/Transform": (lambda m: None, lambda m: (m.translation, m.rotation)),
}
_TF = "tf2_msgs/msg/TFMessage"
TF_DEFINITION = "geometry_msgs/TransformStamped[] transforms"  # tf2_msgs/TFMessage, not in rosbags' stores


def typestore(ros1: bool = False) -> Any:
    """rosbags' message types of ROS 1 Noetic or ROS 2 Humble, with tf2_msgs/TFMessage."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    store.register(get_types_from_msg(TF_DEFINITION, _TF))
    return store


def _reader_paths(path: str) -> List[Path]:
    """What AnyReader opens: a ROS 1 ``.bag`` file, or a ROS 2 bag's folder
    (also when given the ``.db3``/``.mcap`` file inside it)."""
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"{path}: no such file or folder")
    if p.is_file() and p.suffix in (".db3", ".mcap") and (p.parent / "metadata.yaml").exists():
        return [p.parent]
    if p.is_file() and p.suffix != ".bag":
        raise ValueError(f"{path}: is not a ROS bag (a ROS 1 .bag file or a ROS 2 bag folder with metadata.yaml)")
    return [p]


def _frame(name: str) -> str:
    return name.lstrip("/")  # tf frames are written with and without a leading slash


def _nanoseconds(stamp: Any) -> int:
    # Integers: an epoch time in seconds as a float keeps only ~0.2 us.
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _transforms(message: Any, frame: Optional[str], child_frame: Optional[str]) -> List[Any]:
    return [tf for tf in message.transforms
            if (frame is None or _frame(tf.header.frame_id) == _frame(frame))
            and (child_frame is None or _frame(tf.child_frame_id) == _frame(child_frame))]


_UNIT_NORM_TOLERANCE = 1e-2  # as the fit's: a quaternion within it of norm 1 is normalised there


def read_poses(path: str, topic: str, frame: Optional[str],
               child_frame: Optional[str]) -> Tuple[np.ndarray, np.ndarray, np.ndarray, str, float]:
    """``(t, y, q, where, t0)`` of the poses on ``topic``: t (N,) s from 0, y (N, 3), q (N, 4) [w, x, y, z],
    t0 the first stamp in seconds (subtracted from the others as integer nanoseconds)."""
    try:
        from rosbags.highlevel import AnyReader
    except ImportError:
        raise ImportError("qdmp.data.from_rosbag: needs the rosbags package: pip install 'qdmp[ros]'") from None
    where = f"{os.fspath(path)} {topic}"
    if not isinstance(topic, str) or not topic:
        raise ValueError(f"topic: must be a topic name such as '/pose', got {topic!r}")
    paths = _reader_paths(path)
    try:
        return _read(paths, path, topic, frame, child_frame, AnyReader, where)
    except (ValueError, ImportError):
        raise
    except Exception as exc:  # rosbags' readers raise their own errors, struct's and sqlite's on a damaged file
        raise ValueError(f"{path}: cannot be read as a ROS bag ({type(exc).__name__}: {exc}); a recording stopped "
                         "half-way leaves a bag without its index: `rosbag reindex` (ROS 1) or `ros2 bag reindex` "
                         "(ROS 2) repairs it") from None


def _read(paths: List[Path], path: str, topic: str, frame: Optional[str], child_frame: Optional[str],
          any_reader: Any, where: str) -> Tuple[np.ndarray, np.ndarray, np.ndarray, str, float]:
    # ROS 2 bags of older distributions carry no message definitions: those of
    # geometry_msgs have not changed since, so one distribution's serve.
    with any_reader(paths, default_typestore=typestore()) as reader:
        connections = [c for c in reader.connections if c.topic == topic]
        if not connections:
            held = ", ".join(sorted(f"{c.topic} ({c.msgtype})" for c in reader.connections)) or "none"
            raise ValueError(f"{path}: has no topic {topic!r}; its topics: {held}")
        types = sorted({c.msgtype for c in connections})
        if len(types) > 1:
            raise ValueError(f"topic: {where} carries messages of {len(types)} types ({', '.join(types)}); a demo "
                             "is one stream of poses: record it on a topic of its own")
        msgtype = connections[0].msgtype
        if msgtype != _TF and msgtype not in POSE_TYPES:
            known = ", ".join(sorted(list(POSE_TYPES) + [_TF]))
            raise ValueError(f"{where}: holds {msgtype}, not a pose; readable types: {known}")
        if msgtype != _TF and (frame is not None or child_frame is not None):
            raise ValueError(f"frame: --frame/--child-frame pick a transform of a tf2_msgs/TFMessage topic; "
                             f"{topic} holds {msgtype}")
        stamps, received, rows = [], [], []
        pairs = set()
        for connection, receive_ns, raw in reader.messages(connections=connections):
            message = reader.deserialize(raw, connection.msgtype)
            if msgtype == _TF:
                for tf in _transforms(message, frame, child_frame):
                    pairs.add((_frame(tf.header.frame_id), _frame(tf.child_frame_id)))
                    stamps.append(_nanoseconds(tf.header.stamp))
                    received.append(receive_ns)
                    rows.append((tf.transform.translation, tf.transform.rotation))
                continue
            header_of, pose_of = POSE_TYPES[msgtype]
            header = header_of(message)
            stamps.append(_nanoseconds(header.stamp) if header is not None else None)
            received.append(receive_ns)
            rows.append(pose_of(message))
    if msgtype == _TF and len(pairs) > 1:
        listed = ", ".join(f"{a} -> {b}" for a, b in sorted(pairs))
        raise ValueError(f"frame: {where} holds several transforms ({listed}): pick one with "
                         "frame= and child_frame= (--frame, --child-frame)")
    if not rows:
        wanted = f" from {frame or '*'} to {child_frame or '*'}" if msgtype == _TF else ""
        raise ValueError(f"{where}: has no messages{wanted}")
    # A stamp left at 0 (or a message without a header) leaves only the receive time.
    if all(not s for s in stamps):
        nanoseconds = received
    elif not all(stamps):
        raise ValueError(f"{where}: some messages have a header stamp and some do not")
    else:
        nanoseconds = stamps
    times = np.array([n - nanoseconds[0] for n in nanoseconds], dtype=np.float64) * 1e-9
    steps = np.diff(times)
    if np.any(steps <= 0.0):
        k = int(np.argmax(steps <= 0.0)) + 1
        raise ValueError(f"{where}: the times are not strictly increasing at message {k} "
                         f"({times[k]:.9f} s after {times[k - 1]:.9f} s)")
    y = np.array([[p.x, p.y, p.z] for p, _ in rows], dtype=np.float64)
    q = np.array([[r.w, r.x, r.y, r.z] for _, r in rows], dtype=np.float64)
    # A damaged bag can still deserialise: garbage bytes read as numbers.
    with np.errstate(all="ignore"):
        bad = ~(np.isfinite(y).all(axis=1) & np.isfinite(q).all(axis=1)
                & (np.abs(np.linalg.norm(q, axis=1) - 1.0) <= _UNIT_NORM_TOLERANCE))
    if bad.any():
        k = int(np.argmax(bad))
        raise ValueError(f"{where}: message {k} is not a pose (position {y[k].tolist()}, quaternion {q[k].tolist()}, "
                         "not of unit norm): the bag is damaged or the topic carries something else")
    return times, y, q, where, nanoseconds[0] * 1e-9
