"""The qdmp command line: each subcommand on tiny inputs, and errors on bad files."""

import json
import subprocess
import sys

import numpy as np
import pytest

import qdmp
from qdmp.cli import main
from qdmp.data import save_demo


def test_reproduce_one_scenario_writes_metrics_report_and_figures(tmp_path, capsys):
    assert main(["reproduce", "--out", str(tmp_path), "--only", "newgoal", "tau2"]) == 0
    out = capsys.readouterr().out
    assert "[newgoal]" in out and "[tau2]" in out
    records = json.loads((tmp_path / "metrics.json").read_text())
    assert {r["scenario"] for r in records} == {"newgoal", "tau2"}
    for r in records:
        for key in ("scenario", "formulation", "alpha_z", "beta_z", "tau", "max_dev_rad", "rms_dev_rad",
                    "final_error_rad", "omega_reversals", "tau_max"):
            assert key in r
    report = (tmp_path / "report.md").read_text()
    assert "## Claims of the paper" in report and "newgoal_error.png" in report
    assert (tmp_path / "newgoal_error.png").stat().st_size > 10_000


def test_reproduce_rejects_an_unknown_scenario(tmp_path, capsys):
    assert main(["reproduce", "--out", str(tmp_path), "--only", "case9"]) == 2
    assert "unknown scenario case9" in capsys.readouterr().err


def test_fit_and_rollout_round_trip(tmp_path, small_demo):
    demo_path, model, traj, plot = (tmp_path / n for n in ("demo.csv", "m.json", "traj.csv", "traj.png"))
    save_demo(small_demo, demo_path)
    assert main(["fit", str(demo_path), "--out", str(model), "--kernels", "20"]) == 0
    assert isinstance(qdmp.load(model), qdmp.CartesianDMP)
    assert main(["rollout", str(model), "--goal", "0.3635,0.6599,-0.5918,0.2867", "--tau", "2", "--out", str(traj),
                 "--plot", str(plot)]) == 0
    table = np.loadtxt(traj, delimiter=",", skiprows=1)
    assert table.shape == (2001, 11)
    assert np.isclose(table[-1, 0], 2.0)
    assert plot.stat().st_size > 5_000


def test_fit_orientation_only(tmp_path, small_demo):
    demo_path, model, traj = (tmp_path / n for n in ("demo.npy", "m.json", "t.csv"))
    save_demo(small_demo, demo_path)
    assert main(["fit", str(demo_path), "--out", str(model), "--orientation-only", "--formulation", "ude"]) == 0
    assert qdmp.load(model).formulation == "ude"
    assert main(["rollout", str(model), "--out", str(traj)]) == 0


def test_fit_takes_several_demo_files(tmp_path, small_demo, capsys):
    d = small_demo
    k = int(0.8 * len(d.t))
    second = qdmp.data.Demo(t=1.5 * d.t[:k], q=d.q[:k], y=d.y[:k] + 0.1)
    paths = [tmp_path / "a.csv", tmp_path / "b.npy"]
    save_demo(d, paths[0])
    save_demo(second, paths[1])
    model = tmp_path / "m.json"
    assert main(["fit", *map(str, paths), "--out", str(model), "--kernels", "20"]) == 0
    assert "on 2 demos" in capsys.readouterr().out
    loaded = qdmp.load(model)
    expected = qdmp.CartesianDMP(20).fit([d.t, second.t], [d.y, second.y], [d.q, second.q])
    assert np.array_equal(loaded.model.position.weights, expected.model.position.weights)
    assert np.array_equal(loaded.model.orientation.weights, expected.model.orientation.weights)
    orientation_only = qdmp.data.Demo(t=d.t, q=d.q, y=None)
    save_demo(orientation_only, tmp_path / "c.csv")
    assert main(["fit", str(paths[0]), str(tmp_path / "c.csv"), "--out", str(model)]) == 2
    assert "some files have position columns" in capsys.readouterr().err
    assert main(["fit", str(paths[0]), str(tmp_path / "c.csv"), "--out", str(model), "--orientation-only"]) == 0


def _ude_fit_refuses_unless_unchecked(tmp_path, capsys, t, q, message, option):
    """qdmp fit --formulation ude refuses the demo with `message` and writes nothing; with `option` inf it fits."""
    path, model = tmp_path / "demo.csv", tmp_path / "m.json"
    save_demo(qdmp.data.Demo(t=t, q=q, y=None), path)
    assert main(["fit", str(path), "--out", str(model), "--formulation", "ude"]) == 2
    assert message in capsys.readouterr().err
    assert not model.exists()
    assert main(["fit", str(path), "--out", str(model), "--formulation", "ude", option, "inf"]) == 0
    assert qdmp.load(model).model.formulation == qdmp._core.Formulation.UDE


def test_fit_refuses_a_demo_ude_would_leave_unless_told_not_to_check(tmp_path, capsys):
    t = np.linspace(0.0, 1.5, 751)
    u = t / 1.5
    e = np.radians(300) * (1.0 - u ** 3 * (10.0 - 15.0 * u + 6.0 * u ** 2))
    q = qdmp.quat.exp(np.outer(-0.5 * e, [0.0, 0.6, 0.8]))
    _ude_fit_refuses_unless_unchecked(tmp_path, capsys, t, q, "would amplify a deviation across its path",
                                      "--ude-max-amplification")


def test_fit_refuses_a_demo_ude_s_own_run_leaves_unless_told_not_to_check(tmp_path, capsys):
    """Held 180 degrees with 1 mrad of noise: amplified 37-fold (passes that check), left by 0.6 rad."""
    t = np.linspace(0.0, 1.6, 801)
    u = np.clip((t - 0.8) / 0.8, 0.0, 1.0)
    axis = np.array([0.2, -0.3, 1.0]) / np.linalg.norm([0.2, -0.3, 1.0])
    e = np.pi * (1.0 - u ** 3 * (10.0 - 15.0 * u + 6.0 * u ** 2))[:, None] * axis
    e += 1e-3 * np.random.default_rng(3).normal(size=e.shape)
    _ude_fit_refuses_unless_unchecked(tmp_path, capsys, t, qdmp.quat.exp(-0.5 * e), "leaves this demo by",
                                      "--ude-max-deviation")


@pytest.mark.parametrize("content", ["", "t,a\n1,2\n", "not,a,demo\n"])
def test_fit_reports_a_bad_file(tmp_path, capsys, content):
    path = tmp_path / "bad.csv"
    path.write_text(content)
    assert main(["fit", str(path), "--out", str(tmp_path / "m.json")]) == 2
    assert "qdmp fit:" in capsys.readouterr().err


def test_rollout_reports_a_bad_model(tmp_path, capsys):
    path = tmp_path / "m.json"
    path.write_text('{"format": "qdmp-model", "version": 99}')
    assert main(["rollout", str(path), "--out", str(tmp_path / "t.csv")]) == 2
    assert "unknown format version" in capsys.readouterr().err


def test_bad_goal_argument(tmp_path, capsys):
    with pytest.raises(SystemExit) as info:
        main(["rollout", "m.json", "--goal", "1,2,3", "--out", "x.csv"])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--goal" in err and "expected 4 numbers" in err


def test_negative_numbers_work_as_option_values(tmp_path, small_demo):
    demo_path, model, traj = (tmp_path / n for n in ("demo.csv", "m.json", "t.csv"))
    save_demo(small_demo, demo_path)
    assert main(["fit", str(demo_path), "--out", str(model), "--kernels", "20"]) == 0
    assert main(["rollout", str(model), "--goal", "-0.3635,-0.6599,0.5918,-0.2867", "--out", str(traj)]) == 0
    assert main(["rollout", str(model), "--goal=-1,0,0,0", "--out", str(traj)]) == 0


@pytest.mark.parametrize("args, message", [
    (["fit", "demo.csv", "--out", "m.json", "--kernels", "1000000000"], "n_kernels: must be in 1..2000"),
    (["fit", "demo.csv", "--out", "m.json", "--alpha-z", "-5"], "alpha_z: must be a finite number in (0, 10000]"),
    (["fit", "demo.csv", "--out", "m.json", "--alpha-z", "1e300"], "alpha_z: must be a finite number in (0, 10000]"),
    (["fit", "stamped.csv", "--out", "m.json"], "t: sample 50 (t = 0.245001) is only 1e-06 after sample 49"),
    (["rollout", "missing.json", "--out", "t.csv"], "missing.json"),
    (["rollout", "m.json", "--out", "t.csv", "--dt", "-1"], "dt: must be a finite number > 0"),
    (["fit", "demo.csv"], "the following arguments are required: --out"),
    (["bogus"], "invalid choice: 'bogus'"),
])
def test_bad_input_is_one_line_and_exit_status_2(tmp_path, small_demo, capsys, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    save_demo(small_demo, tmp_path / "demo.csv")
    t = small_demo.t.copy()
    t[50] = t[49] + 1e-6  # one sample stamped 1 us after its neighbour
    save_demo(qdmp.data.Demo(t, small_demo.q, small_demo.y), tmp_path / "stamped.csv")
    qdmp.OrientationDMP(10).fit(small_demo.t, small_demo.q).save(tmp_path / "m.json")
    try:
        code = main(args)
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and message in err, err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_version_and_help_show_defaults(capsys):
    with pytest.raises(SystemExit):
        main(["--version"])
    assert capsys.readouterr().out.strip() == f"qdmp {qdmp.__version__}"
    with pytest.raises(SystemExit):
        main(["fit", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "default 60, rhythmic 50" in out and "(default: error)" in out


def test_module_entry_point_runs():
    out = subprocess.run([sys.executable, "-m", "qdmp", "--help"], capture_output=True, text=True)
    assert out.returncode == 0 and "reproduce" in out.stdout


def test_every_option_has_a_help_line_and_defaults_are_shown(capsys):
    parser = qdmp.cli._parser()
    commands = parser._subparsers._group_actions[0].choices
    for name, sub in commands.items():
        for action in sub._actions:
            if action.option_strings and action.dest != "help":
                assert action.help, f"{name} {action.option_strings[0]} has no help"
                if action.default not in (None, False):
                    with pytest.raises(SystemExit):
                        main([name, "--help"])
                    out = " ".join(capsys.readouterr().out.split())
                    assert f"(default: {action.default})" in out, (name, action.dest)


def test_fit_a_users_tsv_with_its_own_column_order(tmp_path, small_demo, capsys):
    d = small_demo
    table = np.hstack([d.t[:, None], d.y, d.q[:, 1:], d.q[:, :1]])  # t, x, y, z, qx, qy, qz, qw
    path = tmp_path / "rec.tsv"
    with open(path, "w", encoding="utf-8-sig") as f:  # a BOM, as spreadsheets write it
        f.write("time [s]\tx\ty\tz\tqx\tqy\tqz\tqw\n")
        np.savetxt(f, table, delimiter="\t", fmt="%.17g")
    model = tmp_path / "m.json"
    assert main(["fit", str(path), "--out", str(model), "--kernels", "20"]) == 0
    expected = qdmp.CartesianDMP(20).fit(d.t, d.y, d.q)
    assert np.array_equal(qdmp.load(model).model.orientation.weights, expected.model.orientation.weights)


def test_rollout_to_a_new_position_goal_and_of_a_position_model(tmp_path, small_demo):
    d = small_demo
    model, out = tmp_path / "m.json", tmp_path / "r.csv"
    qdmp.CartesianDMP(20).fit(d.t, d.poses).save(model)
    assert main(["rollout", str(model), "--goal-position", "0.5,0.1,0.4", "--out", str(out)]) == 0
    back = qdmp.load_demo(out)
    assert np.allclose(back.y[-1], [0.5, 0.1, 0.4], atol=1e-3)
    position = tmp_path / "p.json"
    qdmp.PositionDMP(20).fit(d.t, d.y).save(position)
    assert main(["rollout", str(position), "--goal-position", "0.5,0.1,0.4", "--out", str(out)]) == 0
    header = out.read_text().splitlines()[0]
    assert header == "t,x,y,z,yd0,yd1,yd2"
    assert np.allclose(np.loadtxt(out, delimiter=",", skiprows=1)[-1, 1:4], [0.5, 0.1, 0.4], atol=1e-3)
    assert main(["rollout", str(position), "--goal", "1,0,0,0", "--out", str(out)]) == 2


def test_rollout_plots_against_the_demo_with_frames(tmp_path, small_demo):
    demo, model = tmp_path / "demo.csv", tmp_path / "m.json"
    save_demo(small_demo, demo)
    assert main(["fit", str(demo), "--out", str(model), "--kernels", "20"]) == 0
    png, frames = tmp_path / "r.png", tmp_path / "f.png"
    assert main(["rollout", str(model), "--out", str(tmp_path / "r.csv"), "--plot", str(png), "--demo", str(demo),
                 "--plot-frames", str(frames)]) == 0
    assert png.stat().st_size > 20_000 and frames.stat().st_size > 20_000
    assert main(["rollout", str(model), "--out", str(tmp_path / "r.csv"), "--demo", str(demo)]) == 2
