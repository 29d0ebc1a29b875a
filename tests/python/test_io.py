"""Model files: round trips and rejection of corrupt, truncated or unknown files."""

import json
import os

import numpy as np
import pytest

import qdmp


@pytest.fixture()
def saved(tmp_path, small_demo):
    dmp = qdmp.OrientationDMP(10).fit(small_demo.t, small_demo.q)
    path = tmp_path / "m.json"
    dmp.save(path)
    return path


def _rewrite(path, change):
    d = json.loads(path.read_text())
    change(d)
    path.write_text(json.dumps(d))


def test_file_is_versioned_json(saved):
    d = json.loads(saved.read_text())
    assert d["format"] == qdmp.FORMAT_NAME and d["version"] == qdmp.FORMAT_VERSION
    assert d["writer"] == f"qdmp {qdmp.__version__}"  # the file records what wrote it
    assert d["kind"] == "orientation" and d["formulation"] == "error"
    assert np.array(d["weights"]).shape == (10, 3)


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda d: d.update(version=99), "unknown format version"),
        (lambda d: d.update(format="other"), "not a qdmp model"),
        (lambda d: d.pop("weights"), "missing field 'weights'"),
        (lambda d: d.update(weights=[[1.0, 2.0]]), "'weights' must be an array of shape"),
        (lambda d: d.update(q0=[1.0, 0.0, 0.0]), "'q0' must have 4 entries"),
        (lambda d: d.update(q0=[3.0, 0.0, 0.0, 0.0]), "q0: is not a unit quaternion"),
        (lambda d: d.update(tau=-1.0), "tau"),
        (lambda d: d.update(kind="spline"), "'kind' must be one of"),
        (lambda d: d.update(formulation="x"), "'formulation' must be one of"),
        (lambda d: d.update(alpha_z="60"), "'alpha_z' must be a number"),
        (lambda d: d.update(scaled=[1, 0, 1]), "'scaled' must be an array of 3 booleans"),
    ],
)
def test_corrupt_files_raise_value_error(saved, change, message):
    _rewrite(saved, change)
    with pytest.raises(ValueError, match=message):
        qdmp.load(saved)


def test_truncated_and_binary_files(saved, tmp_path):
    text = saved.read_text()
    saved.write_text(text[: len(text) // 2])
    with pytest.raises(ValueError, match="is not valid JSON|not a qdmp model file"):
        qdmp.load(saved)
    junk = tmp_path / "junk.json"
    junk.write_bytes(b"\x80\x81\xff\x00")
    with pytest.raises(ValueError):
        qdmp.load(junk)
    arr = tmp_path / "list.json"
    arr.write_text("[1, 2, 3]")
    with pytest.raises(ValueError, match="must be a JSON object"):
        qdmp.load(arr)


def test_save_leaves_no_temporary_files(tmp_path, small_demo):
    dmp = qdmp.PositionDMP(5).fit(small_demo.t, small_demo.y)
    dmp.save(tmp_path / "p.json")
    dmp.save(tmp_path / "p.json")  # overwrite
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.json"]


def test_untrained_model_cannot_be_saved(tmp_path):
    with pytest.raises(ValueError, match="not trained"):
        qdmp.OrientationDMP().save(tmp_path / "x.json")


def test_demo_loaders_round_trip(tmp_path, small_demo):
    from qdmp.data import save_demo

    for name in ("demo.csv", "demo.npy"):
        path = tmp_path / name
        save_demo(small_demo, path)
        back = qdmp.load_demo(path)
        assert np.allclose(back.t, small_demo.t) and np.allclose(back.q, small_demo.q)
        assert np.allclose(back.y, small_demo.y)


@pytest.mark.parametrize(
    "text, message",
    [
        ("", "is empty"),
        ("a,b,c\n1,2,3\n", "no column for t, qw, qx, qy, qz in the header"),
        ("t,qw,qx,qy,qz\n0,1,0,0,0\n1,1,0,0\n", "line 3 has 4 fields"),
        ("t,qw,qx,qy,qz\n0,1,0,0,0\n1,x,0,0,0\n2,1,0,0,0\n", "not a number"),
        ("t,qw,qx,qy,qz\n0,1,0,0,0\n1,nan,0,0,0\n2,1,0,0,0\n", "NaN or Inf"),
        ("t,qw,qx,qy,qz\n0,1,0,0,0\n", "at least 3 samples"),
    ],
)
def test_bad_demo_files(tmp_path, text, message):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match=message):
        qdmp.load_demo(path)


@pytest.mark.parametrize("kind", ["position", "orientation", "cartesian"])
@pytest.mark.parametrize("integrator", ["rk4", "euler"])
def test_a_model_reloads_with_the_integrator_it_was_saved_with(tmp_path, kind, integrator):
    d = qdmp.default_demo(samples=201)
    if kind == "position":
        dmp = qdmp.PositionDMP(20, integrator=integrator).fit(d.t, d.y)
    elif kind == "orientation":
        dmp = qdmp.OrientationDMP(20, integrator=integrator).fit(d.t, d.q)
    else:
        dmp = qdmp.CartesianDMP(20, integrator=integrator).fit(d.t, d.y, d.q)
    path = tmp_path / "model.json"
    dmp.save(path)
    assert qdmp.io.to_dict(dmp)["integrator"] == integrator
    back = qdmp.load(path)
    assert back.integrator == integrator
    field = "y" if kind == "position" else "q"
    assert np.array_equal(getattr(back.rollout(dt=0.01), field), getattr(dmp.rollout(dt=0.01), field))


def test_models_print_their_fields(small_demo):
    o = qdmp.OrientationDMP(10).fit(small_demo.t, small_demo.q)
    text = repr(o.model)
    assert text.startswith("OrientationModel(formulation=") and "n_kernels=10" in text and "tau=" in text
    assert "q0=[" in text and "goal=[" in text and "object at 0x" not in text
    c = qdmp.CartesianDMP(10).fit(small_demo.t, small_demo.y, small_demo.q)
    text = repr(c.model)
    assert text.startswith("CartesianModel(position=PositionModel(n_kernels=10") and "orientation=OrientationModel(" in text
    assert "y0=[" in repr(qdmp.PositionDMP(10).fit(small_demo.t, small_demo.y).model)


@pytest.mark.parametrize("kind", ["position", "orientation", "cartesian"])
def test_files_of_format_version_4_load_and_roll_out_as_they_did(kind):
    """Written before files recorded their writer (format 4); rolled out at 10 ms when written.

    The orientation file is Ude's formulation with Runge-Kutta, whose Q is now
    integrated in the Cayley chart of the step's start rather than the
    exponential one (docs/conventions.md, Integration): a scheme of the same
    order whose 10 ms error differs. That moves its rollout by 2.5e-9 rad, a
    fifth of the scheme's own error at that step (1.08e-8 rad against a 0.1 ms
    rollout when written, 1.16e-8 now): it is compared with the written one to
    1e-8 (a misread field would move it by far more), and its error against a
    0.1 ms rollout may exceed the written one's by a fifth at most. The other
    files, to 1e-12."""
    data = os.path.join(os.path.dirname(__file__), "..", "data", "format_v4")
    dmp = qdmp.load(os.path.join(data, f"{kind}.json"))
    expected = np.load(os.path.join(data, "rollouts.npz"))
    tr = dmp.rollout(dt=0.01)
    if kind != "orientation":
        assert np.abs(tr.y - expected[kind[0] + "_y"]).max() <= 1e-12
    if kind == "cartesian":
        assert np.abs(tr.q - expected["c_q"]).max() <= 1e-12
    if kind == "orientation":
        assert dmp.formulation == "ude" and dmp.integrator == "rk4"
        reference = dmp.rollout(dt=1e-4).q[::100]
        assert np.abs(tr.q - expected["o_q"]).max() <= 1e-8
        assert np.abs(tr.q - reference).max() <= 1.2 * np.abs(expected["o_q"] - reference).max()
    assert qdmp.io.to_dict(dmp)["version"] == qdmp.FORMAT_VERSION and "writer" not in json.load(
        open(os.path.join(data, f"{kind}.json"), encoding="utf-8"))
