"""Demo files as users have them (header names in any order, TSV, a BOM, NPY layouts) and ROS bags."""

import os
import re

import numpy as np
import pytest

import qdmp
from qdmp import cli
from qdmp.data import from_rosbag, load_demo, save_demo


@pytest.fixture(scope="module")
def demo():
    return qdmp.default_demo(samples=101)


def _write(path, text, encoding="utf-8"):
    with open(path, "w", encoding=encoding, newline="") as f:
        f.write(text)
    return path


def _table(demo, columns, delimiter=","):
    values = {"t": demo.t, "x": demo.y[:, 0], "y": demo.y[:, 1], "z": demo.y[:, 2],
              "qw": demo.q[:, 0], "qx": demo.q[:, 1], "qy": demo.q[:, 2], "qz": demo.q[:, 3]}
    lines = []
    for k in range(len(demo.t)):
        lines.append(delimiter.join(repr(float(values[c][k])) if c in values else "7" for c in columns.values()))
    return delimiter.join(columns) + "\n" + "\n".join(lines) + "\n"


def _same(a, b, positions=True):
    assert np.array_equal(a.t, b.t) and np.array_equal(a.q, b.q)
    if positions:
        assert np.array_equal(a.y, b.y)


@pytest.mark.parametrize("header", [
    "t,x,y,z,qw,qx,qy,qz",
    "qx,qy,qz,qw,x,y,z,t",
    "time,pos_x,pos_y,pos_z,quat_w,quat_x,quat_y,quat_z",
    "t [s],X,Y,Z,QW,QX,QY,QZ",
    "field.header.stamp,field.pose.position.x,field.pose.position.y,field.pose.position.z,"
    "field.pose.orientation.w,field.pose.orientation.x,field.pose.orientation.y,field.pose.orientation.z",
    "timestamp,translation.x,translation.y,translation.z,rotation.x,rotation.y,rotation.z,rotation.w,gripper",
])
def test_columns_are_found_by_name_in_any_order(tmp_path, demo, header):
    canonical = ("t", "x", "y", "z", "qw", "qx", "qy", "qz")
    names = header.split(",")
    mapping = {}
    for name in names:
        column = qdmp.data._column(name)
        mapping[name] = column if column is not None else "other"
    assert sorted(c for c in mapping.values() if c != "other") == sorted(canonical)
    back = load_demo(_write(tmp_path / "demo.csv", _table(demo, mapping)))
    _same(back, demo)
    assert back.ignored == tuple(n for n, c in mapping.items() if c == "other")


def test_tsv_semicolons_and_an_excel_bom(tmp_path, demo):
    mapping = {c: c for c in ("t", "qw", "qx", "qy", "qz", "x", "y", "z")}
    _same(load_demo(_write(tmp_path / "demo.tsv", _table(demo, mapping, "\t"))), demo)
    _same(load_demo(_write(tmp_path / "semi.csv", _table(demo, mapping, ";"))), demo)
    _same(load_demo(_write(tmp_path / "bom.csv", _table(demo, mapping), encoding="utf-8-sig")), demo)


def test_orientation_only_files(tmp_path, demo):
    mapping = {c: c for c in ("t", "qw", "qx", "qy", "qz")}
    back = load_demo(_write(tmp_path / "o.csv", _table(demo, mapping)))
    assert back.y is None and np.array_equal(back.q, demo.q)
    with pytest.raises(ValueError, match="has no positions"):
        back.poses


def test_npy_layouts(tmp_path, demo):
    np.save(tmp_path / "pose.npy", np.hstack([demo.t[:, None], demo.y, demo.q]))
    _same(load_demo(tmp_path / "pose.npy"), demo)
    np.save(tmp_path / "o.npy", np.hstack([demo.t[:, None], demo.q]))
    assert load_demo(tmp_path / "o.npy").y is None
    np.save(tmp_path / "old.npy", np.hstack([demo.t[:, None], demo.q, demo.y]))
    with pytest.raises(ValueError, match="qdmp 0.2"):
        load_demo(tmp_path / "old.npy")


@pytest.mark.parametrize("suffix", [".csv", ".npy"])
def test_save_and_load_round_trip(tmp_path, demo, suffix):
    save_demo(demo, tmp_path / f"d{suffix}")
    _same(load_demo(tmp_path / f"d{suffix}"), demo)


def test_a_rollout_csv_of_the_cli_reads_back_as_a_demo(tmp_path, demo):
    dmp = qdmp.CartesianDMP(20).fit(demo.t, demo.poses)
    dmp.save(tmp_path / "m.json")
    assert cli.main(["rollout", str(tmp_path / "m.json"), "--out", str(tmp_path / "r.csv")]) == 0
    back = load_demo(tmp_path / "r.csv")
    assert back.ignored == ("wx", "wy", "wz") and back.y.shape == (1001, 3)


# -- ROS bags ----------------------------------------------------------------

rosbags = pytest.importorskip("rosbags")


def _stamp(types, nanoseconds):
    return types["builtin_interfaces/msg/Time"](sec=nanoseconds // 10**9, nanosec=nanoseconds % 10**9)


def _header(types, ros1, k, seconds, frame="base"):
    kwargs = dict(stamp=_stamp(types, seconds), frame_id=frame)
    if ros1:
        kwargs["seq"] = k
    return types["std_msgs/msg/Header"](**kwargs)


def _pose(types, demo, k):
    p = types["geometry_msgs/msg/Point"](x=demo.y[k, 0], y=demo.y[k, 1], z=demo.y[k, 2])
    q = types["geometry_msgs/msg/Quaternion"](x=demo.q[k, 1], y=demo.q[k, 2], z=demo.q[k, 3], w=demo.q[k, 0])
    return types["geometry_msgs/msg/Pose"](position=p, orientation=q)


def _transform(types, demo, k, ros1, parent, child, seconds):
    v = types["geometry_msgs/msg/Vector3"](x=demo.y[k, 0], y=demo.y[k, 1], z=demo.y[k, 2])
    r = types["geometry_msgs/msg/Quaternion"](x=demo.q[k, 1], y=demo.q[k, 2], z=demo.q[k, 3], w=demo.q[k, 0])
    return types["geometry_msgs/msg/TransformStamped"](
        header=_header(types, ros1, k, seconds, parent), child_frame_id=child,
        transform=types["geometry_msgs/msg/Transform"](translation=v, rotation=r))


def write_bag(path, demo, kind, msgtype, start=1_700_000_000_250_000_000):
    """A bag of ``demo`` on /pose (or /tf) written with rosbags' writers.
    kind: "ros1", "sqlite3" or "mcap"; msgtype: the message type of the topic."""
    from rosbags.rosbag1 import Writer as Writer1
    from rosbags.rosbag2 import StoragePlugin, Writer as Writer2

    from qdmp._rosbag import typestore

    ros1 = kind == "ros1"
    store = typestore(ros1)
    types = store.types
    if ros1:
        writer = Writer1(path)
    else:
        plugin = StoragePlugin.MCAP if kind == "mcap" else StoragePlugin.SQLITE3
        writer = Writer2(path, version=9, storage_plugin=plugin)
    topic = "/tf" if msgtype == "tf2_msgs/msg/TFMessage" else "/pose"
    with writer as w:
        connection = w.add_connection(topic, msgtype, typestore=store)
        w.add_connection("/joint_states", "sensor_msgs/msg/JointState", typestore=store)
        for k in range(len(demo.t)):
            nanoseconds = start + int(round(demo.t[k] * 1e9))  # header stamps in ns since the epoch
            if msgtype == "geometry_msgs/msg/PoseStamped":
                msg = types[msgtype](header=_header(types, ros1, k, nanoseconds), pose=_pose(types, demo, k))
            elif msgtype == "geometry_msgs/msg/Pose":
                msg = _pose(types, demo, k)
            elif msgtype == "geometry_msgs/msg/TransformStamped":
                msg = _transform(types, demo, k, ros1, "base", "tool", nanoseconds)
            elif msgtype == "nav_msgs/msg/Odometry":
                covariance = np.zeros(36)
                zero = types["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
                msg = types[msgtype](
                    header=_header(types, ros1, k, nanoseconds), child_frame_id="tool",
                    pose=types["geometry_msgs/msg/PoseWithCovariance"](pose=_pose(types, demo, k), covariance=covariance),
                    twist=types["geometry_msgs/msg/TwistWithCovariance"](
                        twist=types["geometry_msgs/msg/Twist"](linear=zero, angular=zero), covariance=covariance))
            else:  # tf: the tool's transform and another one in each message
                other = qdmp.data.Demo(t=demo.t, q=demo.q[::-1].copy(), y=-demo.y)
                msg = types[msgtype](transforms=[_transform(types, other, k, ros1, "base", "camera", nanoseconds),
                                                 _transform(types, demo, k, ros1, "/base", "tool", nanoseconds)])
            raw = store.serialize_ros1(msg, msgtype) if ros1 else store.serialize_cdr(msg, msgtype)
            received = start + 3_000_000 + int(round(2e9 * demo.t[k]))  # receive times differ from the stamps
            w.write(connection, received, raw)
    return path


POSE_MESSAGES = ["geometry_msgs/msg/PoseStamped", "geometry_msgs/msg/TransformStamped", "geometry_msgs/msg/Pose",
                 "tf2_msgs/msg/TFMessage"]


@pytest.mark.parametrize("kind, msgtype", [(k, m) for k in ("ros1", "sqlite3", "mcap") for m in POSE_MESSAGES]
                         + [("ros1", "nav_msgs/msg/Odometry")])
def test_poses_of_a_bag_topic(tmp_path, demo, kind, msgtype):
    path = write_bag(str(tmp_path / ("demo.bag" if kind == "ros1" else "demo")), demo, kind, msgtype)
    if msgtype == "tf2_msgs/msg/TFMessage":
        with pytest.raises(ValueError, match="holds several transforms \\(base -> camera, base -> tool\\)"):
            from_rosbag(path, "/tf")
        back = from_rosbag(path, "/tf", frame="base", child_frame="tool")
    else:
        back = from_rosbag(path, "/pose")
    assert np.array_equal(back.q, demo.q) and np.array_equal(back.y, demo.y)
    expected_t = 2.0 * demo.t if msgtype == "geometry_msgs/msg/Pose" else demo.t  # no header: receive times
    assert back.t[0] == 0.0 and np.abs(back.t - expected_t).max() < 1e-15 + 1e-9
    first = 1_700_000_000_250_000_000 + (3_000_000 if msgtype == "geometry_msgs/msg/Pose" else 0)
    assert back.time_offset == first * 1e-9  # the first stamp, kept


def test_a_bag_names_its_topics_and_the_file_inside_a_ros2_bag_opens_it(tmp_path, demo):
    path = write_bag(str(tmp_path / "b"), demo, "sqlite3", "geometry_msgs/msg/PoseStamped")
    with pytest.raises(ValueError, match=r"has no topic '/odom'; its topics: /joint_states \(sensor_msgs/msg/"
                                         r"JointState\), /pose \(geometry_msgs/msg/PoseStamped\)"):
        from_rosbag(path, "/odom")
    with pytest.raises(ValueError, match="holds sensor_msgs/msg/JointState, not a pose"):
        from_rosbag(path, "/joint_states")
    with pytest.raises(ValueError, match="frame: --frame/--child-frame pick a transform"):
        from_rosbag(path, "/pose", frame="base")
    inner = [f for f in os.listdir(path) if f.endswith(".db3")][0]
    assert np.array_equal(from_rosbag(os.path.join(path, inner), "/pose").q, demo.q)


def test_a_bag_fits_and_rolls_out_from_the_command_line(tmp_path, demo, capsys):
    bag = write_bag(str(tmp_path / "rec.bag"), demo, "ros1", "tf2_msgs/msg/TFMessage")
    model, out, png = (str(tmp_path / n) for n in ("m.json", "r.csv", "r.png"))
    assert cli.main(["fit", bag, "--topic", "/tf", "--frame", "base", "--child-frame", "tool",
                          "--out", model, "--kernels", "30"]) == 0
    dmp = qdmp.load(model)
    assert isinstance(dmp, qdmp.CartesianDMP)
    assert np.allclose(dmp.model.position.goal, demo.y[-1])
    assert cli.main(["rollout", model, "--out", out, "--plot", png, "--demo", bag, "--topic", "/tf",
                          "--frame", "base", "--child-frame", "tool"]) == 0
    assert os.path.getsize(png) > 10000
    assert cli.main(["fit", bag, "--out", model]) == 2
    assert "is a ROS bag: give the topic" in capsys.readouterr().err


def _damaged(path, kind, how):
    """The bag at ``path`` cut to half its size (a recording killed half-way) or with its middle overwritten."""
    target = path if kind == "ros1" else os.path.join(path, next(f for f in os.listdir(path) if f.endswith((".db3", ".mcap"))))
    data = bytearray(open(target, "rb").read())
    if how == "truncated":
        data = data[: len(data) // 2]
    else:
        middle = len(data) // 3
        data[middle: 2 * middle] = bytes((37 * k + 11) % 256 for k in range(middle))
    open(target, "wb").write(bytes(data))


@pytest.mark.parametrize("kind", ["ros1", "sqlite3", "mcap"])
@pytest.mark.parametrize("how", ["truncated", "overwritten"])
def test_a_damaged_bag_is_refused_with_what_to_do_not_a_traceback(tmp_path, demo, kind, how, capsys):
    path = write_bag(str(tmp_path / ("demo.bag" if kind == "ros1" else "demo")), demo, kind,
                     "geometry_msgs/msg/PoseStamped")
    _damaged(path, kind, how)
    try:
        back = from_rosbag(path, "/pose")
    except ValueError as exc:
        assert re.match(r".*(cannot be read as a ROS bag .*reindex|has no topic|times are not|message \d+ is not a pose)", str(exc)), exc
    else:  # what a damaged bag still holds is read whole, never altered
        assert len(back.t) <= len(demo.t)
        assert np.array_equal(back.q, demo.q[: len(back.t)]) and np.array_equal(back.y, demo.y[: len(back.t)])
    code = cli.main(["fit", path, "--topic", "/pose", "--out", str(tmp_path / "m.json")])
    assert code in (0, 2)
    if code == 2:
        assert "Traceback" not in capsys.readouterr().err


def test_a_topic_of_two_message_types_is_refused_naming_both(tmp_path, demo):
    from rosbags.rosbag1 import Writer

    from qdmp._rosbag import typestore

    store = typestore(True)
    path = str(tmp_path / "two.bag")
    with Writer(path) as w:
        stamped = w.add_connection("/pose", "geometry_msgs/msg/PoseStamped", typestore=store)
        plain = w.add_connection("/pose", "geometry_msgs/msg/Pose", typestore=store)
        for k in range(5):
            msg = store.types["geometry_msgs/msg/PoseStamped"](header=_header(store.types, True, k, 10**9 * (k + 1)),
                                                               pose=_pose(store.types, demo, k))
            w.write(stamped, 10**9 * (k + 1), store.serialize_ros1(msg, "geometry_msgs/msg/PoseStamped"))
            w.write(plain, 10**9 * (k + 1) + 1, store.serialize_ros1(_pose(store.types, demo, k), "geometry_msgs/msg/Pose"))
    with pytest.raises(ValueError, match=r"^topic: .*two.bag /pose carries messages of 2 types \(geometry_msgs/msg/"
                                         r"Pose, geometry_msgs/msg/PoseStamped\)"):
        from_rosbag(path, "/pose")


@pytest.mark.parametrize("cell", ["1_0", "0x1p3", "1.0.0", "", "١"])
def test_a_cell_that_is_not_a_number_as_recordings_write_it_is_refused(tmp_path, demo, cell):
    path = tmp_path / "demo.csv"
    save_demo(demo, path)
    lines = path.read_text().splitlines()
    fields = lines[3].split(",")
    fields[1] = cell
    lines[3] = ",".join(fields)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match="line 4, column 'x'"):
        load_demo(path)


def test_a_complex_npy_and_a_non_utf8_csv_are_refused_naming_the_file(tmp_path, demo):
    table = np.hstack([demo.t[:, None], demo.q]).astype(complex)
    np.save(tmp_path / "c.npy", table)
    with pytest.raises(ValueError, match="c.npy: must hold real numbers, got dtype complex128"):
        load_demo(tmp_path / "c.npy")
    latin = tmp_path / "latin.csv"
    latin.write_bytes("t,qw,qx,qy,qz,note\n0,1,0,0,0,caf\xe9\n".encode("latin-1"))
    with pytest.raises(ValueError, match="latin.csv: is not UTF-8 text"):
        load_demo(latin)
