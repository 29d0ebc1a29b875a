"""The user's time base and files: tau in seconds and a relative time_scale,
stamps in s/ms/us/ns, implausible timing named by its likely unit, every
source shifted to start at 0 with the offset kept; header-less CSV, MATLAB
.mat files (written by scipy, as MATLAB writes v5), pandas DataFrames and
rostopic echo -p CSV."""

import os

import numpy as np
import pytest

import qdmp
from qdmp import cli
from qdmp.data import load_demo, save_demo

EPOCH = 1_700_000_000.125  # an absolute stamp, in seconds, as a recorder writes it


@pytest.fixture(scope="module")
def recording():
    """An 11.456 s recording at 1 kHz: the length of a real kinesthetic one."""
    return qdmp.default_demo(duration=11.456, samples=2001)


@pytest.fixture(scope="module")
def demo():
    return qdmp.default_demo(samples=201)


# -- tau and time_scale ---------------------------------------------------------

@pytest.mark.parametrize("make", [
    lambda d: qdmp.OrientationDMP(30).fit(d.t, d.q),
    lambda d: qdmp.PositionDMP(30).fit(d.t, d.y),
    lambda d: qdmp.CartesianDMP(30).fit(d.t, d.y, d.q),
])
def test_time_scale_is_relative_and_tau_is_the_runs_duration_in_seconds(recording, make):
    dmp = make(recording)
    tau = dmp.model.tau if not isinstance(dmp, qdmp.CartesianDMP) else dmp.model.position.tau
    assert tau == pytest.approx(11.456)
    slow = dmp.rollout(dt=1e-3, time_scale=2.0)
    assert slow.t[-1] == pytest.approx(2 * 11.456) and dmp.tau == pytest.approx(2 * 11.456)
    assert dmp.rollout(dt=1e-3, tau=2.0).t[-1] == pytest.approx(2.0)  # seconds: 5.7 times faster than the demo
    dmp.reset(time_scale=0.5)
    assert dmp.tau == pytest.approx(11.456 / 2)
    with pytest.raises(ValueError, match="time_scale: give tau .* or time_scale .*, not both"):
        dmp.rollout(tau=3.0, time_scale=2.0)
    for bad in (0.0, -1.0, float("nan"), "2"):
        with pytest.raises(ValueError, match="time_scale"):
            dmp.rollout(time_scale=bad)


def test_qdmp_rollout_takes_a_time_scale(tmp_path, recording, capsys):
    model, out = tmp_path / "m.json", tmp_path / "r.csv"
    qdmp.OrientationDMP(20).fit(recording.t, recording.q).save(model)
    assert cli.main(["rollout", str(model), "--time-scale", "2", "--dt", "0.001", "--out", str(out)]) == 0
    assert np.loadtxt(out, delimiter=",", skiprows=1)[-1, 0] == pytest.approx(2 * 11.456)


# -- time units ----------------------------------------------------------------

@pytest.mark.parametrize("unit, per_second", [("ms", 1e3), ("us", 1e6), ("ns", 1e9)])
def test_fit_takes_the_time_unit_and_names_the_likely_one_when_it_is_not_given(recording, unit, per_second):
    stamps = recording.t * per_second
    reference = qdmp.OrientationDMP(30).fit(recording.t, recording.q).rollout(dt=1e-2)
    given = qdmp.OrientationDMP(30).fit(stamps, recording.q, time_unit=unit)
    assert given.model.tau == pytest.approx(11.456, rel=1e-12)
    assert np.abs(given.rollout(dt=1e-2).q - reference.q).max() < 1e-9
    names = {"ms": "milliseconds", "us": "microseconds", "ns": "nanoseconds"}
    with pytest.raises(ValueError, match=rf"t: samples are .* s apart .*these look like {names[unit]} \({unit}\): "
                                         r"give the unit \(Python time_unit=, the CLI's --time-unit\)"):
        qdmp.OrientationDMP(30).fit(stamps, recording.q)


def test_sample_indices_and_a_unit_too_large_are_implausible(recording):
    with pytest.raises(ValueError, match=r"samples are 1 s apart.*milliseconds.*sample indices need the sampling rate"):
        qdmp.PositionDMP(10).fit(np.arange(len(recording.t)), recording.y)
    with pytest.raises(ValueError, match="if they are already seconds"):
        qdmp.PositionDMP(10).fit(recording.t, recording.y, time_unit="ms")  # 1e-3 ms = 1 us apart
    with pytest.raises(ValueError, match="time_unit: must be one of 's', 'ms', 'us', 'ns', got 'min'"):
        qdmp.PositionDMP(10).fit(recording.t, recording.y, time_unit="min")


def test_every_source_starts_at_zero_and_keeps_the_offset(tmp_path, demo):
    shifted = qdmp.data.Demo(t=demo.t + EPOCH, q=demo.q, y=demo.y)
    for name in ("abs.csv", "abs.npy"):
        save_demo(shifted, tmp_path / name)
        back = load_demo(tmp_path / name)
        assert back.t[0] == 0.0 and back.time_offset == pytest.approx(EPOCH, abs=1e-6)
        assert np.abs(back.t - demo.t).max() < 1e-6  # an epoch stamp in float64 keeps about 0.2 us
    ms = qdmp.data.Demo(t=(demo.t + EPOCH) * 1e3, q=demo.q, y=demo.y)
    save_demo(ms, tmp_path / "ms.csv")
    back = load_demo(tmp_path / "ms.csv", time_unit="ms")
    assert back.time_offset == pytest.approx(EPOCH, abs=1e-3) and back.t[-1] == pytest.approx(demo.t[-1], abs=1e-6)
    with pytest.raises(ValueError, match=r"ms.csv: t: samples are 5 s apart .*milliseconds"):
        load_demo(tmp_path / "ms.csv")
    # saved again, the stamps are the recording's own: loaded, the same demo and offset
    again = load_demo(tmp_path / "abs.csv")
    save_demo(again, tmp_path / "again.csv")
    twice = load_demo(tmp_path / "again.csv")
    assert twice.time_offset == again.time_offset and np.abs(twice.t - again.t).max() < 1e-6


ROSTOPIC_HEADER = ("%time,field.header.seq,field.header.stamp,field.header.frame_id,field.pose.position.x,"
                   "field.pose.position.y,field.pose.position.z,field.pose.orientation.x,field.pose.orientation.y,"
                   "field.pose.orientation.z,field.pose.orientation.w")


def _rostopic_csv(path, demo):
    """What `rostopic echo -p /pose > rec.csv` writes: receive and header stamps in integer ns."""
    start = 1_700_000_000_250_000_000
    lines = [ROSTOPIC_HEADER]
    for k in range(len(demo.t)):
        stamp = start + int(round(demo.t[k] * 1e9))
        x, y, z = map(float, demo.y[k])
        w, qx, qy, qz = map(float, demo.q[k])
        lines.append(f"{stamp + 2_000_000 + 1000 * (k % 7)},{k},{stamp},base,{x!r},{y!r},{z!r},{qx!r},{qy!r},{qz!r},{w!r}")
    path.write_text("\n".join(lines) + "\n")
    return path


def test_a_rostopic_echo_csv_picks_its_time_column(tmp_path, demo, capsys):
    path = _rostopic_csv(tmp_path / "rec.csv", demo)
    with pytest.raises(ValueError, match=r"columns '%time' and 'field.header.stamp' both name t: pick the time column "
                                         r"with time_column= \(the CLI's --time-column\)"):
        load_demo(path)
    back = load_demo(path, time_column="field.header.stamp", time_unit="ns")
    assert np.abs(back.t - demo.t).max() < 1e-6 and np.array_equal(back.q, demo.q) and np.array_equal(back.y, demo.y)
    assert "%time" in back.ignored and "field.header.seq" in back.ignored
    with pytest.raises(ValueError, match="time_column: 'stamp' is not a column of"):
        load_demo(path, time_column="stamp")
    out = tmp_path / "m.json"
    assert cli.main(["fit", str(path), "--time-column", "field.header.stamp", "--time-unit", "ns",
                     "--out", str(out)]) == 0
    assert "tau = 1.000 s" in capsys.readouterr().out
    assert cli.main(["fit", str(path), "--time-column", "field.header.stamp", "--out", str(out)]) == 2
    assert "nanoseconds" in capsys.readouterr().err


# -- header-less CSV -------------------------------------------------------------

@pytest.mark.parametrize("positions", [True, False])
@pytest.mark.parametrize("delimiter", [",", "\t", " "])
def test_a_header_less_csv_is_read_in_the_documented_column_order(tmp_path, demo, positions, delimiter):
    table = np.column_stack([demo.t, demo.y, demo.q] if positions else [demo.t, demo.q])
    path = tmp_path / "plain.txt"
    np.savetxt(path, table, delimiter=delimiter, fmt="%.17g")  # " ": numpy.savetxt's default
    back = load_demo(path)
    assert np.array_equal(back.t, demo.t) and np.array_equal(back.q, demo.q)
    assert (back.y is not None) == positions and (not positions or np.array_equal(back.y, demo.y))


def test_a_header_less_csv_of_another_width_says_what_it_needs(tmp_path, demo):
    path = tmp_path / "six.csv"
    np.savetxt(path, np.column_stack([demo.t, demo.q, demo.t]), delimiter=",")
    with pytest.raises(ValueError, match=r"six.csv: has no header line \(its first line is numbers\) and 6 columns: "
                                         r"a header-less demo has 5 columns"):
        load_demo(path)
    with pytest.raises(ValueError, match="time_column: .* has no header line"):
        load_demo(path, time_column="t")


# -- MATLAB ----------------------------------------------------------------------

scipy_io = pytest.importorskip("scipy.io")


@pytest.mark.parametrize("layout", ["variables", "columns-as-rows", "struct", "vectors", "one matrix"])
def test_matlab_files_in_the_layouts_recorders_write(tmp_path, demo, layout):
    path = tmp_path / "rec.mat"
    if layout == "variables":
        scipy_io.savemat(path, {"t": demo.t[:, None], "q": demo.q, "p": demo.y, "joints": np.zeros((len(demo.t), 7))})
    elif layout == "columns-as-rows":
        scipy_io.savemat(path, {"time": demo.t[None, :], "quaternion": demo.q.T, "position": demo.y.T})
    elif layout == "struct":
        scipy_io.savemat(path, {"rec": {"time": demo.t, "quat": demo.q, "pos": demo.y, "rate": 1000.0}})
    elif layout == "vectors":
        scipy_io.savemat(path, {k: v for k, v in zip(("t", "qw", "qx", "qy", "qz", "x", "y", "z"),
                                                     np.column_stack([demo.t, demo.q, demo.y]).T)})
    else:
        scipy_io.savemat(path, {"data": np.column_stack([demo.t, demo.y, demo.q])})
    back = load_demo(path)
    assert np.array_equal(back.t, demo.t) and np.array_equal(back.q, demo.q) and np.array_equal(back.y, demo.y)
    if layout == "variables":
        assert back.ignored == ("joints",)


def test_matlab_files_take_the_time_unit_and_column_and_explain_what_is_missing(tmp_path, demo, capsys):
    path = tmp_path / "ms.mat"
    scipy_io.savemat(path, {"stamp_ms": demo.t * 1e3, "t_sys": demo.t + 5.0, "q": demo.q})
    with pytest.raises(ValueError, match="no time vector|both time vectors"):
        load_demo(path)
    back = load_demo(path, time_column="stamp_ms", time_unit="ms")
    assert np.abs(back.t - demo.t).max() < 1e-12 and back.y is None
    out = tmp_path / "m.json"
    assert cli.main(["fit", str(path), "--time-column", "stamp_ms", "--time-unit", "ms", "--out", str(out)]) == 0
    assert "OrientationDMP" in capsys.readouterr().out
    scipy_io.savemat(tmp_path / "noq.mat", {"t": demo.t, "p": demo.y})
    with pytest.raises(ValueError, match=r"noq.mat: no quaternions among its variables \(t, p\)"):
        load_demo(tmp_path / "noq.mat")
    (tmp_path / "bad.mat").write_bytes(b"MATLAB 5.0 MAT-file" + bytes(200))
    with pytest.raises(ValueError, match="bad.mat: cannot be read as a MATLAB .mat file"):
        load_demo(tmp_path / "bad.mat")
    (tmp_path / "text.mat").write_text("t,qw,qx,qy,qz\n")
    with pytest.raises(ValueError, match="text.mat"):
        load_demo(tmp_path / "text.mat")


# -- pandas ----------------------------------------------------------------------

pd = pytest.importorskip("pandas")


def test_dataframes_by_column_names_or_with_the_time_as_index(tmp_path, demo):
    frame = pd.DataFrame({"time": demo.t + EPOCH, "pos_x": demo.y[:, 0], "pos_y": demo.y[:, 1], "pos_z": demo.y[:, 2],
                          "qw": demo.q[:, 0], "qx": demo.q[:, 1], "qy": demo.q[:, 2], "qz": demo.q[:, 3],
                          "label": ["a"] * len(demo.t)})
    back = load_demo(frame)
    assert back.time_offset == pytest.approx(EPOCH) and np.abs(back.t - demo.t).max() < 1e-6
    assert np.array_equal(back.q, demo.q) and back.ignored == ("label",)
    indexed = load_demo(frame.drop(columns="label").set_index("time"))
    assert np.abs(indexed.t - demo.t).max() < 1e-6
    timed = frame.drop(columns="time").set_index(pd.to_datetime((demo.t + EPOCH) * 1e9, unit="ns"))
    assert np.abs(load_demo(timed).t - demo.t).max() < 1e-6
    frame.to_csv(tmp_path / "pandas.csv", index=False)  # and the CSV pandas writes
    assert np.abs(load_demo(tmp_path / "pandas.csv").t - demo.t).max() < 1e-6
    with pytest.raises(ValueError, match="DataFrame: column 'qw' is not numeric"):
        load_demo(frame.assign(qw=["x"] * len(demo.t)))
    with pytest.raises(ValueError, match="frame: must be a pandas DataFrame"):
        qdmp.data.from_dataframe(np.zeros((3, 5)))
    with pytest.raises(ValueError, match="source: must be a file path or a pandas DataFrame, got ndarray"):
        load_demo(np.zeros((3, 5)))
