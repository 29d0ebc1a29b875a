"""Every rejected input of docs/errors.md, one test per row: the table in the
docs and the cases here must list the same ids, and each case must raise
ValueError with the documented message."""

import os
import re

import numpy as np
import pytest

import qdmp
from qdmp import quat

DOC = os.path.join(os.path.dirname(__file__), "..", "..", "docs", "errors.md")


def _demo():
    return qdmp.default_demo(samples=101)


def _fitted(**kw):
    d = _demo()
    return qdmp.OrientationDMP(10, **kw).fit(d.t, d.q)


def _held_half_a_turn():
    """A demo held 180 degrees from its goal for 0.8 s with 1 mrad of noise: (8) amplifies the noise 37-fold
    (under ude_max_amplification) and its run leaves the demo by 0.6 rad."""
    t = np.linspace(0.0, 1.6, 801)
    u = np.clip((t - 0.8) / 0.8, 0.0, 1.0)
    e = np.pi * (1.0 - u ** 3 * (10.0 - 15.0 * u + 6.0 * u ** 2))[:, None] * np.array([0.0, 0.0, 1.0])
    e += 1e-3 * np.random.default_rng(3).normal(size=e.shape)
    return t, quat.exp(-0.5 * e)


def _swept():
    """A model whose turns are in its path (path_turn a whole turn off e0), with a via-point set."""
    d = qdmp.io.to_dict(_fitted())
    dmp = qdmp.io.from_dict({**d, "path_turn": [0.0, 0.0, 7.0]})
    dmp.set_via_points([(0.5, dmp.rollout().q[500])])
    return dmp


def _started():
    dmp = _fitted()
    dmp.reset()
    return dmp


def _pos():
    d = _demo()
    return qdmp.PositionDMP(10).fit(d.t, d.y)


def _without_writer(dmp):
    """The model file's dict as a format before 5 had it: without the writer."""
    return {k: v for k, v in qdmp.io.to_dict(dmp).items() if k != "writer"}


def _cycles(cycles=4.0):
    """Times and a 2-D figure eight of period 1 s."""
    t = np.arange(int(cycles * 100) + 1) / 100.0
    return t, np.c_[np.sin(2 * np.pi * t), 0.5 * np.sin(4 * np.pi * t)]


def _rhythmic():
    dmp = qdmp.RhythmicPositionDMP(20).fit(*_cycles())
    dmp.reset()
    return dmp


def _pos_fit(t):
    qdmp.PositionDMP(10).fit(t, _demo().y)


def _text_demo_path(text, name="demo.csv"):
    import tempfile

    path = os.path.join(tempfile.mkdtemp(), name)
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)
    return path


def _load_text_demo(text, name="demo.csv"):
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, name)
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)
        qdmp.load_demo(path)


def _mat(variables, raw=None):
    import tempfile

    from scipy.io import savemat

    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "rec.mat")
        if raw is None:
            savemat(path, variables)
        else:
            with open(path, "wb") as f:
                f.write(raw)
        qdmp.load_demo(path)


def _frame(**changes):
    import pandas as pd

    d = _demo()
    columns = {"t": d.t, "qw": d.q[:, 0], "qx": d.q[:, 1], "qy": d.q[:, 2], "qz": d.q[:, 3]}
    columns.update(changes)
    qdmp.load_demo(pd.DataFrame(columns))


_ROSTOPIC = ("%time,field.header.stamp,field.pose.orientation.x,field.pose.orientation.y,field.pose.orientation.z,"
             "field.pose.orientation.w\n" + "".join(f"{k}000001,{k}000000,0,0,0,1\n" for k in range(1, 6)))


def _rosbag_without(topic):
    import tempfile

    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore

    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "empty.bag")
        with Writer(path) as w:
            w.add_connection("/joint_states", "sensor_msgs/msg/JointState", typestore=get_typestore(Stores.ROS1_NOETIC))
        qdmp.data.from_rosbag(path, topic)


def _rosbag(name, messages=()):
    """A ROS 1 bag in a new folder holding ``messages``: (topic, type, message) with header stamps 1 s apart."""
    import tempfile

    from rosbags.rosbag1 import Writer

    from qdmp._rosbag import typestore

    store = typestore(True)
    folder = tempfile.mkdtemp()
    path = os.path.join(folder, name)
    with Writer(path) as w:
        connections = {}
        for k, (topic, msgtype, make) in enumerate(messages):
            key = (topic, msgtype)
            if key not in connections:
                connections[key] = w.add_connection(topic, msgtype, typestore=store)
            w.write(connections[key], 10**9 * (k + 1), store.serialize_ros1(make(store.types, k), msgtype))
    return path


def _pose_message(types, k):
    return types["geometry_msgs/msg/Pose"](
        position=types["geometry_msgs/msg/Point"](x=0.1 * k, y=0.0, z=0.0),
        orientation=types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0))


def _not_a_pose(types, k):
    return types["geometry_msgs/msg/Pose"](
        position=types["geometry_msgs/msg/Point"](x=0.0, y=0.0, z=0.0),
        orientation=types["geometry_msgs/msg/Quaternion"](x=3e22, y=0.0, z=0.0, w=7e-208))


def _rosbag_damaged():
    path = _rosbag("damaged.bag", [("/pose", "geometry_msgs/msg/Pose", _pose_message)] * 5)
    with open(path, "r+b") as f:
        f.seek(13)  # past the magic line "#ROSBAG V2.0": the bag header record is garbage
        f.write(b"\xff" * 64)
    qdmp.data.from_rosbag(path, "/pose")


def _rosbag_two_types():
    def stamped(types, k):
        return types["geometry_msgs/msg/PoseStamped"](
            header=types["std_msgs/msg/Header"](seq=k, stamp=types["builtin_interfaces/msg/Time"](sec=k + 1, nanosec=0),
                                                frame_id="world"),
            pose=_pose_message(types, k))

    path = _rosbag("two.bag", [("/pose", "geometry_msgs/msg/Pose", _pose_message),
                               ("/pose", "geometry_msgs/msg/PoseStamped", stamped)] * 3)
    qdmp.data.from_rosbag(path, "/pose")


def _huge_file_load():
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "huge.json")
        with open(path, "wb") as f:
            f.truncate(qdmp._core.MAX_MODEL_FILE_BYTES + 1)
        qdmp.load(path)


CASES = {
    "t-nan": lambda: qdmp.OrientationDMP().fit([0, np.nan, 1], np.tile([1.0, 0, 0, 0], (3, 1))),
    "t-order": lambda: qdmp.OrientationDMP().fit([0, 2, 1], np.tile([1.0, 0, 0, 0], (3, 1))),
    "t-span": lambda: qdmp.OrientationDMP().fit([1, 1, 1], np.tile([1.0, 0, 0, 0], (3, 1))),
    "t-span-range": lambda: qdmp.OrientationDMP().fit([0.0, 2e-5, 4e-5], np.tile([1.0, 0, 0, 0], (3, 1))),
    "t-interval": lambda: qdmp.OrientationDMP().fit(np.r_[np.arange(5) * 0.01, 0.040001, np.arange(6, 10) * 0.01],
                                                    np.tile([1.0, 0, 0, 0], (10, 1))),
    "t-short": lambda: qdmp.OrientationDMP().fit([0, 1], np.tile([1.0, 0, 0, 0], (2, 1))),
    "t-empty": lambda: qdmp.OrientationDMP().fit([], np.zeros((0, 4))),
    "t-shape": lambda: qdmp.OrientationDMP().fit(np.zeros((3, 2)), np.tile([1.0, 0, 0, 0], (3, 1))),
    "q-shape": lambda: qdmp.OrientationDMP().fit([0, 0.1, 0.2], np.ones((3, 3))),
    "q-rows": lambda: qdmp.OrientationDMP().fit([0, 0.1, 0.2], np.tile([1.0, 0, 0, 0], (4, 1))),
    "q-norm": lambda: qdmp.OrientationDMP().fit([0, 0.1, 0.2], np.tile([1.5, 0, 0, 0], (3, 1))),
    "q-full-turn": lambda: qdmp.OrientationDMP(formulation="ude").fit(
        np.linspace(0, 1, 50), quat.exp(np.outer(np.linspace(3.3, 0.0, 50), [0.0, 0.0, 1.0]))),
    "q-ude-unstable": lambda: qdmp.OrientationDMP(formulation="ude").fit(
        np.linspace(0, 1, 50), quat.exp(np.outer(np.r_[np.full(25, 2.6), np.linspace(2.6, 0.0, 25)], [0.0, 0.0, 1.0]))),
    "q-ude-leaves": lambda: qdmp.OrientationDMP(50, formulation="ude").fit(*_held_half_a_turn()),
    "ude_max_deviation": lambda: qdmp.OrientationDMP().fit(
        [0, 0.1, 0.2], np.tile([1.0, 0, 0, 0], (3, 1)), ude_max_deviation=0.0),
    "via-sweep": lambda: _swept().reset(goal=quat.exp([0.0, 0.0, 0.2])),
    "model-path-turn": lambda: qdmp.io.from_dict({**qdmp.io.to_dict(_fitted()), "version": 6}),
    "ude_max_amplification": lambda: qdmp.OrientationDMP().fit(
        [0, 0.1, 0.2], np.tile([1.0, 0, 0, 0], (3, 1)), ude_max_amplification=0.0),
    "demos-index": lambda: qdmp.OrientationDMP().fit(
        [[0, 0.1, 0.2]] * 4, [np.tile([1.0, 0, 0, 0], (3, 1))] * 3 + [np.array([[1.0, 0, 0, 0], [2.0, 0, 0, 0], [1, 0, 0, 0]])]),
    "demos-count": lambda: qdmp.OrientationDMP().fit([[0, 0.1, 0.2], [0, 0.1, 0.2]], [np.tile([1.0, 0, 0, 0], (3, 1))]),
    "demos-columns": lambda: qdmp.PositionDMP().fit([[0, 0.1, 0.2], [0, 0.1, 0.2]], [np.zeros((3, 2)), np.zeros((3, 3))]),
    "model-e0": lambda: qdmp.io.from_dict({**qdmp.io.to_dict(_fitted()), "e0": [0.0, 0.0, 0.1]}),
    "q-nan": lambda: qdmp.OrientationDMP().fit([0, 0.1, 0.2], [[1, 0, 0, 0], [np.inf, 0, 0, 0], [1, 0, 0, 0]]),
    "q-dtype": lambda: qdmp.OrientationDMP().fit([0, 0.1, 0.2], [["a", "b", "c", "d"]] * 3),
    "omega-pair": lambda: qdmp.OrientationDMP().fit(_demo().t, _demo().q, omega=np.zeros((101, 3))),
    "omega-shape": lambda: qdmp.OrientationDMP().fit(_demo().t, _demo().q, omega=np.zeros((101, 2)),
                                                     domega=np.zeros((101, 2))),
    "y-shape": lambda: qdmp.PositionDMP().fit(_demo().t, _demo().y[:50]),
    "n_kernels": lambda: qdmp.OrientationDMP(n_kernels=0),
    "n_kernels-max": lambda: qdmp.OrientationDMP(n_kernels=10**9),
    "n_kernels-type": lambda: qdmp.OrientationDMP(n_kernels=2.5),
    "alpha_z": lambda: qdmp.OrientationDMP(alpha_z=0.0),
    "beta_z": lambda: qdmp.OrientationDMP(beta_z=-1.0),
    "alpha_x": lambda: qdmp.OrientationDMP(alpha_x=float("inf")),
    "alpha_z-range": lambda: qdmp.OrientationDMP(alpha_z=1e300),
    "alpha_x-range": lambda: qdmp.OrientationDMP(alpha_x=1e-300),
    "stop_gain-range": lambda: qdmp.OrientationDMP(stop="tau", stop_gain=1e308),
    "coupling_gain-range": lambda: qdmp.OrientationDMP(coupling="spatial", coupling_gain=20000.0),
    "filter_gain-range": lambda: _fitted().set_goal([1.0, 0, 0, 0], filter_gain=1e6),
    "input-huge": lambda: _started().step(1e-3, z_c=[1e300, 0.0, 0.0]),
    "robot-servo": lambda: qdmp.robot.run_loop(_fitted(), qdmp.robot.LWR4p(), qdmp.robot.EXPERIMENT_SEED,
                                               servo_time_constant=-1.0),
    "robot-number": lambda: qdmp.robot.run_loop(_fitted(), qdmp.robot.LWR4p(), qdmp.robot.EXPERIMENT_SEED,
                                                orientation_gain="fast"),
    "robot-position-gain": lambda: qdmp.robot.run_loop(_fitted(), qdmp.robot.LWR4p(), qdmp.robot.EXPERIMENT_SEED,
                                                       position_gain=3000),
    "formulation": lambda: qdmp.OrientationDMP(formulation="pastor"),
    "gate": lambda: qdmp.OrientationDMP(gate="sigmoid"),
    "regression": lambda: qdmp.OrientationDMP().fit(_demo().t, _demo().q, regression="gp"),
    "stop": lambda: qdmp.OrientationDMP(stop="brake"),
    "stop_gain": lambda: qdmp.OrientationDMP(stop="tau", stop_gain=0.0),
    "coupling_gain": lambda: qdmp.OrientationDMP(coupling="spatial", coupling_gain=float("nan")),
    "untrained": lambda: qdmp.OrientationDMP().rollout(),
    "dt": lambda: _fitted().rollout(dt=0.0),
    "dt-step": lambda: _fitted().step(-1e-3),
    "dt-substeps": lambda: _fitted().rollout(dt=1e-3, tau=1e-7, duration=0.01),
    "tau": lambda: _fitted().rollout(tau=-2.0),
    "duration": lambda: _fitted().rollout(duration=-1.0),
    "goal-shape": lambda: _fitted().rollout(goal=[1.0, 0.0, 0.0]),
    "goal-norm": lambda: _fitted().rollout(goal=[0.1, 0.0, 0.0, 0.0]),
    "q0-norm": lambda: _fitted().reset(q0=[3.0, 0.0, 0.0, 0.0]),
    "goal_change": lambda: _fitted().rollout(goal_change=0.5),
    "filter_gain": lambda: _fitted().set_goal([1.0, 0, 0, 0], filter_gain=-1.0),
    "q_robot": lambda: _fitted().step(1e-3, q_robot=[1.0, 0.0]),
    "q_robot-nan": lambda: _fitted().step(1e-3, q_robot=[np.nan, 0.0, 0.0, 0.0]),
    "q_robot-norm": lambda: _fitted().step(1e-3, q_robot=[0.0, 0.0, 0.0, 0.0]),
    "untrained-step": lambda: qdmp.PositionDMP().step(1e-3),
    "rollout-samples": lambda: _fitted().rollout(dt=1e-9, duration=100.0),
    "loop-start": lambda: qdmp.robot.run_loop(_fitted(), qdmp.robot.LWR4p(), [0.0, 2.5, 0, 0, 0, 0, 0]),
    "log-capacity": lambda: qdmp.robot.run_loop(_fitted(), qdmp.robot.LWR4p(), np.zeros(7), duration=2000.0),
    "quat-unit": lambda: quat.log([2.0, 0.0, 0.0, 0.0]),
    "load-size": lambda: _huge_file_load(),
    "cartesian-goal": lambda: qdmp.CartesianDMP(10).fit(_demo().t, _demo().y, _demo().q).set_goal(),
    "position-goal": lambda: _pos().rollout(goal=[0.1, 0.2]),
    "load-version": lambda: qdmp.io.from_dict({"format": "qdmp-model", "version": 99}),
    "load-unknown-field": lambda: qdmp.io.from_dict(dict(qdmp.io.to_dict(_fitted()), colour="red")),
    "load-nesting": lambda: qdmp.io.from_json('{"format": "qdmp-model", "version": 1, "weights": ' + "[" * 100 + "]" * 100 + "}"),
    "load-kernels": lambda: qdmp.io.from_dict(dict(qdmp.io.to_dict(_fitted()), n_kernels=10**9)),
    "load-format": lambda: qdmp.io.from_dict({"format": "pickle"}),
    "load-integrator": lambda: qdmp.io.from_dict(dict(qdmp.io.to_dict(_fitted()), integrator="midpoint")),
    "load-rotation-weight-v1": lambda: qdmp.io.from_dict(
        dict(qdmp.io.to_dict(qdmp.load(os.path.join(os.path.dirname(__file__), "..", "data", "format_v1",
                                                   "cartesian.json"))), version=1, rotation_weight=0.5)),
    "load-integrator-v3": lambda: qdmp.io.from_dict(dict(_without_writer(_fitted()), version=3)),
    "load-writer": lambda: qdmp.io.from_dict(dict(qdmp.io.to_dict(_fitted()), writer=2)),
    "load-writer-v4": lambda: qdmp.io.from_dict(dict(qdmp.io.to_dict(_fitted()), version=4)),
    "t-unit": lambda: _pos_fit(np.arange(101.0)),
    "time-unit": lambda: qdmp.PositionDMP(10).fit(_demo().t, _demo().y, time_unit="min"),
    "time-scale-both": lambda: _pos().rollout(tau=2.0, time_scale=2.0),
    "time-scale": lambda: _pos().rollout(time_scale=-1.0),
    "demo-two-times": lambda: _load_text_demo(_ROSTOPIC),
    "demo-time-column": lambda: qdmp.load_demo(_text_demo_path(_ROSTOPIC), time_column="stamp"),
    "demo-headerless": lambda: _load_text_demo("".join(f"{k},1,0,0,0,{k}\n" for k in range(5))),
    "mat-damaged": lambda: _mat({}, raw=b"MATLAB 5.0 MAT-file" + bytes(200)),
    "mat-no-time": lambda: _mat({"stamp_ms": np.arange(5.0), "q": np.tile([1.0, 0, 0, 0], (5, 1))}),
    "mat-no-quaternions": lambda: _mat({"t": np.arange(5.0) * 0.01, "p": np.zeros((5, 3))}),
    "frame-not-numeric": lambda: _frame(qw=["x"] * 101),
    "demo-source": lambda: qdmp.load_demo(np.zeros((5, 5))),
    "load-field": lambda: qdmp.io.from_dict({"format": "qdmp-model", "version": 1, "kind": "orientation"}),
    "load-key-twice": lambda: qdmp.io.from_json(qdmp.io.to_json(_fitted()).replace('"tau":', '"tau": 2.0, "tau":', 1)),
    "quat-shape": lambda: quat.log(np.zeros((2, 3))),
    "quat-rows": lambda: quat.mul(np.ones((2, 4)), np.ones((3, 4))),
    "demo-header": lambda: qdmp.data._from_npy(np.zeros((5, 6)), "demo.npy"),
    "demo-column": lambda: _load_text_demo("time,x,y,z,qx,qy,qz\n"),
    "demo-column-twice": lambda: _load_text_demo("t,time,qw,qx,qy,qz\n"),
    "demo-positions": lambda: _load_text_demo("t,qw,qx,qy,qz,x,y\n"),
    "demo-old-layout": lambda: qdmp.data._from_npy(np.hstack([np.arange(5.0)[:, None], np.tile([1.0, 0, 0, 0, 0.4, 0.5, 0.6], (5, 1))]), "demo.npy"),
    "demo-bag": lambda: qdmp.load_demo(os.path.join(os.path.dirname(__file__), "no_such.bag")),
    "rosbag-topic": lambda: _rosbag_without("/pose"),
    "rosbag-damaged": _rosbag_damaged,
    "rosbag-not-a-pose": lambda: qdmp.data.from_rosbag(_rosbag("garbage.bag", [
        ("/pose", "geometry_msgs/msg/Pose", _pose_message), ("/pose", "geometry_msgs/msg/Pose", _not_a_pose)]), "/pose"),
    "rosbag-two-types": _rosbag_two_types,
    "poses-shape": lambda: qdmp.CartesianDMP(10).fit(_demo().t, _demo().y),
    "order": lambda: _fitted().rollout(goal=[0.0, 0.0, 0.0, 1.0], order="zxyw"),
    "robot-joints": lambda: qdmp.robot.LWR4p().fk(np.zeros(6)),
    "robot-gain": lambda: qdmp.robot.run_loop(_fitted(), qdmp.robot.LWR4p(), np.zeros(7), orientation_gain=1e4),
    "rhythmic-still": lambda: qdmp.RhythmicPositionDMP().fit(_cycles()[0], np.zeros((len(_cycles()[0]), 2))),
    "rhythmic-no-cycle": lambda: qdmp.RhythmicPositionDMP().fit(_cycles(1.5)[0], _cycles(1.5)[1]),
    "rhythmic-short": lambda: qdmp.RhythmicPositionDMP().fit(*_cycles(), period=10.0),
    "rhythmic-period": lambda: _rhythmic().reset(period=1e9),
    "rhythmic-amplitude": lambda: _rhythmic().modulate(amplitude=-1.0),
    "rhythmic-wide": lambda: qdmp.RhythmicOrientationDMP().fit(
        _cycles()[0], qdmp.quat.exp(np.c_[1.45 * np.sin(2 * np.pi * _cycles()[0]), 0 * _cycles()[0], 0 * _cycles()[0]])),
    "rhythmic-change": lambda: _rhythmic().rollout(change=(1.0, {"speed": 2.0})),
    "rhythmic-kind-version": lambda: qdmp.io.from_dict({**_without_writer(_rhythmic()), "version": 4}),
    "obstacle-goal": lambda: _line().set_obstacles([qdmp.SphereObstacle([0.5, 0.0, 0.01], 0.05)]),
    "obstacle-shape": lambda: qdmp.Superquadric([0, 0, 0], [1, 1, 1], [1, 2, 2]),
    "obstacle-list": lambda: _line().set_obstacles([qdmp.SphereObstacle([0.2, 0.3, 0.0], 0.01), (0.2, 0.0, 0.0)]),
    "obstacle-dims": lambda: qdmp.PositionDMP(10).fit(_demo().t, _demo().y[:, :2]).set_obstacles(
        [qdmp.SphereObstacle([5, 5, 5], 0.1)]),
    "cone-goal": lambda: _fitted().set_cones([qdmp.OrientationCone([0, 0, 1], -_tool_z(_fitted().model.goal), 0.3)]),
    "cone-shape": lambda: qdmp.OrientationCone([0, 0, 1], [0, 0, 1], max_angle=0.3, reach=0.5),
    "limits": lambda: _pos().set_limits(max_velocity=0.0),
    "via-ude": lambda: _fitted(formulation="ude").set_via_points([(0.5, [1, 0, 0, 0])]),
    "via-form": lambda: _pos().set_via_points([(0.5, [0, 0, 0], None)]),
    "via-time": lambda: _pos().set_via_points([(5.0, [0, 0, 0])]),
    "via-same-time": lambda: _line().set_via_points([(0.5, [0.2, 0, 0]), (0.5, [0.3, 0, 0])]),
    "shaping-version": lambda: qdmp.io.from_dict({**qdmp.io.to_dict(_limited()), "version": 5}),
}


def _line():
    """A 3-D position DMP along x from 0 to 0.5 m."""
    t = np.linspace(0.0, 1.0, 101)
    s = t ** 3 * (10 - 15 * t + 6 * t * t)
    return qdmp.PositionDMP(10).fit(t, np.c_[0.5 * s, 0 * s, 0 * s])


def _tool_z(q):
    w, x, y, z = q
    return np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])


def _limited():
    dmp = _pos()
    dmp.set_limits(max_velocity=1.0)
    return dmp


def _doc_rows():
    rows = {}
    for line in open(DOC, encoding="utf-8"):
        m = re.match(r"\|\s*`([\w\-]+)`\s*\|[^|]*\|[^|]*\|\s*`(.+?)`\s*\|", line)
        if m:
            rows[m.group(1)] = m.group(2)
    return rows


def test_docs_and_cases_list_the_same_inputs():
    rows = _doc_rows()
    assert set(rows) == set(CASES), (set(rows) ^ set(CASES))


@pytest.mark.parametrize("case", sorted(CASES))
def test_rejected_input_raises_the_documented_message(case):
    message = _doc_rows()[case]
    with pytest.raises(ValueError) as info:
        CASES[case]()
    assert message in str(info.value), f"{case}: got {info.value!s}"
