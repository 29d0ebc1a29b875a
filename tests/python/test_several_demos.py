"""Fits from several demonstrations: one forcing term from demos with
different starts, goals and durations (the oracle comparison is in test_dmp.py)."""

import numpy as np
import pytest

import qdmp
from qdmp import quat

GOAL = quat.exp(np.array([0.1, -0.2, 0.25]))
E0 = np.array([1.2, -0.8, 0.6])
Y_GOAL = np.array([0.4, 0.1, 0.3])


def shape(u):
    approach = 1.0 - u ** 3 * (10.0 - 15.0 * u + 6.0 * u ** 2)
    bump = np.sin(np.pi * u) ** 2
    return np.stack([approach + 0.4 * bump, approach - 0.3 * bump * u,
                     approach + 0.2 * np.sin(2 * np.pi * u) * bump], axis=1)


def motion(goal, e0, y_goal, duration, noise, rng):
    """The shape toward `goal` from e_Q0 = e0 (and positions y_goal + e), 400 Hz, white noise."""
    t = np.linspace(0.0, duration, int(duration * 400) + 1)
    e = e0 * shape(t / duration)
    q = quat.mul(quat.exp(-0.5 * e), np.tile(goal, (len(t), 1)))
    q = quat.mul(quat.exp(0.5 * noise * rng.standard_normal((len(t), 3))), q)
    y = y_goal + e + noise * rng.standard_normal((len(t), 3))
    return t, q, y


def demos(noise, count=5, seed=5, varied=True, durations=None):
    """The noise-free motion and `count` demos of it: with white noise of
    `noise` on every sample, and (varied) starts, goals and durations 0.8 to
    1.2 s apart (or `durations`), or (not varied) the same start, goal and duration."""
    rng = np.random.default_rng(seed)
    truth = motion(GOAL, E0, Y_GOAL, 1.0, 0.0, rng)
    if not varied:
        return truth, [motion(GOAL, E0, Y_GOAL, 1.0, noise, rng) for _ in range(count)]
    durations = [0.8 + 0.1 * i for i in range(count)] if durations is None else durations
    noisy = [motion(quat.mul(quat.exp(0.015 * rng.standard_normal(3)), GOAL), E0 + 0.05 * rng.standard_normal(3),
                    Y_GOAL + 0.02 * rng.standard_normal(3), d, noise, rng) for d in durations]
    return truth, noisy


def rms_angle(tr, truth):
    """RMS angle between a rollout at 0.5 ms and the truth's samples (every 2.5 ms)."""
    q = quat.make_continuous(tr.q[::5][:len(truth[0])])
    return float(np.sqrt(np.mean(np.linalg.norm(quat.error(q, truth[1]), axis=1) ** 2)))


def rms_distance(tr, truth):
    return float(np.sqrt(np.mean(np.sum((tr.y[::5][:len(truth[0])] - truth[2]) ** 2, axis=1))))


@pytest.mark.parametrize("formulation", ["error", "ude"])
def test_orientation_from_several_noisy_demos_beats_any_one(formulation):
    truth, noisy = demos(2e-3, varied=False)
    run = dict(dt=5e-4, q0=truth[1][0], goal=truth[1][-1], tau=1.0)
    singles = [rms_angle(qdmp.OrientationDMP(30, formulation=formulation).fit(t, q).rollout(**run), truth)
               for t, q, _ in noisy]
    many = qdmp.OrientationDMP(30, formulation=formulation).fit([d[0] for d in noisy], [d[1] for d in noisy])
    combined = rms_angle(many.rollout(**run), truth)
    assert combined < min(singles), (combined, singles)
    assert many.model.tau == pytest.approx(noisy[0][0][-1])  # the model's start, goal, tau: the first demo's


def test_position_and_cartesian_from_several_noisy_demos_beat_any_one():
    truth, noisy = demos(2e-3, varied=False)
    run = dict(dt=5e-4, y0=truth[2][0], goal=truth[2][-1], tau=1.0)
    singles = [rms_distance(qdmp.PositionDMP(30).fit(t, y).rollout(**run), truth) for t, _, y in noisy]
    ts, qs, ys = ([d[i] for d in noisy] for i in range(3))
    combined = rms_distance(qdmp.PositionDMP(30).fit(ts, ys).rollout(**run), truth)
    assert combined < min(singles), (combined, singles)
    c = qdmp.CartesianDMP(30).fit(ts, ys, qs)
    tr = c.rollout(dt=5e-4, y0=truth[2][0], y_goal=truth[2][-1], q0=truth[1][0], q_goal=truth[1][-1], tau=1.0)
    assert rms_distance(tr, truth) == pytest.approx(combined, rel=1e-9)


def _fit_and_compare(kind, truth, noisy):
    """The rms deviation from the truth of the model fitted on all demos, and of each fitted on one (sorted)."""
    if kind == "position":
        run = dict(dt=5e-4, y0=truth[2][0], goal=truth[2][-1], tau=1.0)
        singles = [rms_distance(qdmp.PositionDMP(30).fit(t, y).rollout(**run), truth) for t, _, y in noisy]
        many = qdmp.PositionDMP(30).fit([d[0] for d in noisy], [d[2] for d in noisy])
        return rms_distance(many.rollout(**run), truth), sorted(singles)
    run = dict(dt=5e-4, q0=truth[1][0], goal=truth[1][-1], tau=1.0)
    singles = [rms_angle(qdmp.OrientationDMP(30, formulation=kind).fit(t, q).rollout(**run), truth) for t, q, _ in noisy]
    many = qdmp.OrientationDMP(30, formulation=kind).fit([d[0] for d in noisy], [d[1] for d in noisy])
    return rms_angle(many.rollout(**run), truth), sorted(singles)


@pytest.mark.parametrize("durations", [None, [0.5, 1.0, 1.5, 2.0, 3.0]], ids=["0.8-1.2s", "0.5-3s"])
@pytest.mark.parametrize("kind", ["error", "ude", "position"])
def test_several_demos_with_other_starts_goals_and_durations_beat_the_single_ones(kind, durations):
    """Over six draws of the noise: better than the median single-demo model in
    each. 0.8-1.2 s: better than the best one in at least four (each demo's goal
    is its own last, noisy sample, an offset no fit removes). 0.5-3 s: the demos'
    noise differs far more in the normalised space, and each is weighted by the
    inverse of its own residual variance, so the fit is about as close as the
    best (least noisy) demo's alone: at least 0.9 of it in the geometric mean
    (counted sample by sample, the 3 s demo's noise made it 4.5 times worse)."""
    ratios = []
    for seed in range(1, 7):
        combined, singles = _fit_and_compare(kind, *demos(2e-3, seed=seed, durations=durations))
        assert combined < singles[len(singles) // 2], (seed, combined, singles)
        ratios.append(singles[0] / combined)
    if durations is None:
        assert sum(r > 1.0 for r in ratios) >= 4, ratios
    else:
        assert np.exp(np.mean(np.log(ratios))) >= 0.9, ratios


def test_noise_free_demos_of_one_motion_are_each_reproduced():
    _, exact = demos(0.0)
    dmp = qdmp.OrientationDMP(40).fit([d[0] for d in exact], [d[1] for d in exact])
    for t, q, _ in exact:
        tr = dmp.rollout(dt=5e-4, q0=q[0], goal=q[-1], tau=t[-1])
        angle = np.linalg.norm(quat.error(quat.make_continuous(tr.q[::5][:len(t)]), q), axis=1)
        assert angle.max() < 1e-3


def test_one_demo_in_a_list_is_the_single_demo_fit():
    _, noisy = demos(1e-3)
    t, q, y = noisy[1]
    assert np.array_equal(qdmp.OrientationDMP(25).fit([t], [q]).model.weights,
                          qdmp.OrientationDMP(25).fit(t, q).model.weights)
    assert np.array_equal(qdmp.PositionDMP(25).fit([t], [y]).model.weights,
                          qdmp.PositionDMP(25).fit(t, y).model.weights)


def test_a_bad_demo_is_named_by_its_index_and_nothing_is_kept():
    _, noisy = demos(1e-3)
    ts, qs, ys = ([d[i] for d in noisy] for i in range(3))
    bad = [q.copy() for q in qs]
    bad[3][7] = [5.0, 0, 0, 0]
    dmp = qdmp.OrientationDMP(20)
    with pytest.raises(ValueError, match=r"^demos\[3\]\.q: row 7 is not a unit quaternion"):
        dmp.fit(ts, bad)
    assert not dmp.is_fitted
    with pytest.raises(ValueError, match=r"^demos\[2\]\.q: must be a quaternion"):
        dmp.fit(ts, qs[:2] + [qs[2][:, :3]] + qs[3:])
    with pytest.raises(ValueError, match=r"^q: with several demos in t, give a list of one array per demo \(5\)"):
        dmp.fit(ts, qs[:4])
    with pytest.raises(ValueError, match=r"^demos: must all have the same number of columns"):
        qdmp.PositionDMP(20).fit(ts, ys[:4] + [ys[4][:, :2]])
