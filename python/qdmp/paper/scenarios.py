"""The paper's simulation study as scenarios: each runs both formulations where
the paper compares them, measures, and draws its figure.

Every scenario returns records (one per formulation and setting, the rows of
``metrics.json``), the figures it wrote and notes for the report.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Optional, Tuple

import numpy as np

from qdmp import _files, quat, sim
from qdmp.data import Demo, angular_velocity, default_demo, lasa_tangents
from qdmp.dmp import DEFAULT_ALPHA_X, OrientationDMP
from qdmp.metrics import deviation, excess_reversals, orientation_gap, per_component_scale

from .figures import FORMULATION_LABELS, STYLE, plot_components, plot_lasa, plot_phase_stop, plot_sensitivity
from .report import CLAIMS, verdict_note

__all__ = ["PAPER", "Context", "Outcome", "SCENARIOS", "DEFAULT_SCENARIOS", "USER_DEMO_LEAVES_OUT", "run_scenario",
           "reproduce", "Reproduction", "uniform_demo"]

# The paper's numbers (sections 2, 4 and 5).
PAPER = {
    "q0": np.array([-0.0092, -0.7126, 0.7015, 0.0090]),
    "goal": np.array([0.8104, 0.3364, 0.2141, 0.4293]),
    "case2_goal": np.array([0.7442, 0.5414, -0.0343, 0.3897]),
    "fig6_goal": np.array([0.3635, 0.6599, -0.5918, 0.2867]),
    "fig6_scale": np.array([1.8, 0.5, 0.4]),
    "tau_max": 48.58,
}
CASE1 = dict(n_kernels=60, alpha_z=60.0, beta_z=15.0, alpha_x=DEFAULT_ALPHA_X)
CASE2 = dict(n_kernels=60, alpha_z=15.0, beta_z=3.75, alpha_x=DEFAULT_ALPHA_X)
FORMULATIONS = ("error", "ude")
# The disturbance of the phase-stopping scenario (the paper does not give its
# amplitude): 20 N m per axis held for 0.5 s, against K = 50.
DISTURBANCE = sim.Trapezoid(start=0.3, rise=0.1, hold=0.5, fall=0.1, amplitude=(20.0, 20.0, 20.0))
TAU_GAIN = 100.0


@dataclass
class Context:
    """What the scenarios run on: ``demo`` (the embedded one by default; ``user_demo`` names a user's own,
    whose goals for cases 2 and fig. 6 are then derived from it instead of the paper's), the output folder."""

    out: str
    demo: Demo = field(default_factory=default_demo)
    plots: bool = True
    lasa_shapes: Optional[int] = None  # the sensitivity scenario on the first few LASA shapes only (tests)
    user_demo: Optional[str] = None  # the source of a user's demo (a file name), None for the embedded one

    @property
    def dt(self) -> float:
        return float(self.demo.t[1] - self.demo.t[0])

    @property
    def case2_goal(self) -> np.ndarray:
        """Case 2's new goal: the paper's Q'_g, or for a user's demo its goal turned 0.5 rad about an axis
        perpendicular to its e_Q0 (the rule the sensitivity scenario checks the claim with)."""
        if self.user_demo is None:
            return PAPER["case2_goal"] / np.linalg.norm(PAPER["case2_goal"])
        from .sensitivity import perpendicular_goal

        return perpendicular_goal(self.demo.q, 0.5)

    @property
    def newgoal_goal(self) -> np.ndarray:
        """Fig. 6's goal: the paper's, or for a user's demo its goal rotated by exp([0.25, -0.15, 0.2])."""
        if self.user_demo is None:
            return PAPER["fig6_goal"] / np.linalg.norm(PAPER["fig6_goal"])
        return quat.mul(quat.exp([0.25, -0.15, 0.2]), self.demo.q[-1])

    @property
    def goal(self) -> np.ndarray:
        return self.demo.q[-1]

    @property
    def e_demo(self) -> np.ndarray:
        return quat.error(self.goal, self.demo.q)

    @property
    def omega_demo(self) -> np.ndarray:
        return angular_velocity(self.demo.t, self.demo.q)[0]

    def path(self, name: str) -> str:
        return os.path.join(self.out, name)


@dataclass
class Outcome:
    records: List[Dict[str, Any]]
    figures: List[str]
    notes: List[str] = field(default_factory=list)


def _label(formulation: str) -> str:
    return FORMULATION_LABELS[formulation]


def _record(scenario: str, formulation: str, gains: Dict[str, float], tau: float, run_error: np.ndarray,
            reference: np.ndarray, q_end: np.ndarray, goal: np.ndarray, omega: Optional[np.ndarray],
            omega_reference: Optional[np.ndarray], **extra: Any) -> Dict[str, Any]:
    rec = {"scenario": scenario, "formulation": formulation, "alpha_z": gains["alpha_z"], "beta_z": gains["beta_z"],
           "tau": float(tau), "n_kernels": gains["n_kernels"], "goal": [round(float(v), 6) for v in goal]}
    rec.update(deviation(run_error, reference))
    rec["final_error_rad"] = float(np.linalg.norm(quat.error(goal, q_end)))
    rec["omega_reversals"] = None if omega is None else int(excess_reversals(omega, omega_reference))
    rec["tau_max"] = None
    rec.update(extra)
    return rec


def _omega_of(error_trajectory: np.ndarray, dt: float) -> np.ndarray:
    """Angular velocity along an error trajectory (eqs. 16, 21), its rate by central differences."""
    return quat.omega_from_edot(error_trajectory, np.gradient(error_trajectory, dt, axis=0))


def _study_dmp(formulation: str, gains: Dict[str, Any], t: np.ndarray, q: np.ndarray) -> OrientationDMP:
    """A DMP of the study fitted on (t, q). The study shows how each formulation
    behaves, (8) where it is unstable too: the fit skips the checks that refuse
    such a demo for use (OrientationDMP.fit's ude_max_amplification and
    ude_max_deviation)."""
    return OrientationDMP(formulation=formulation, **gains).fit(t, q, ude_max_amplification=float("inf"),
                                                                 ude_max_deviation=float("inf"))


def case1(ctx: Context) -> Outcome:
    """Paper figs. 1, 3, 4: alpha_z = 60, both formulations to the trained goal."""
    records, e_curves, w_curves = [], [], []
    for f in FORMULATIONS:
        dmp = _study_dmp(f, CASE1, ctx.demo.t, ctx.demo.q)
        tr = dmp.rollout(dt=ctx.dt)
        e = tr.error(dmp.model.goal)
        records.append(_record("case1", f, CASE1, dmp.model.tau, e, ctx.e_demo, tr.q[-1], dmp.model.goal, tr.omega,
                               ctx.omega_demo))
        e_curves.append((_label(f), tr.t, e, STYLE[f]))
        w_curves.append((_label(f), tr.t, tr.omega, STYLE[f]))
    figures = []
    if ctx.plots:
        demo_e = ("demonstration", ctx.demo.t, ctx.e_demo, STYLE["demo"])
        demo_w = ("demonstration", ctx.demo.t, ctx.omega_demo, STYLE["demo"])
        figures.append(plot_components(ctx.path("case1_error.png"), "Case 1 (alpha_z = 60): quaternion error e_Q (figs. 1, 3)" + verdict_note(records, "case1"),
                                       "e", [demo_e] + e_curves))
        figures.append(plot_components(ctx.path("case1_omega.png"), "Case 1: angular velocity (fig. 4)" + verdict_note(records, "case1"), r"\omega",
                                       [demo_w] + w_curves, unit="rad/s"))
    return Outcome(records, figures)


def start_velocity(ctx: Context) -> Outcome:
    """A demo that starts moving (the embedded one): case 1 from rest and from the demo's velocity (demo_velocity).

    From rest is the paper's DMP; demo_velocity=True starts with the demo's own initial angular velocity."""
    # From the demo's velocity both formulations lie on the demo: the demo is a
    # wide pale band, Ude's run a narrower one on it, the proposed one a thin line on top.
    records, curves = [], [("demonstration (band)", ctx.demo.t, ctx.omega_demo,
                            dict(color="black", linewidth=6.0, alpha=0.2, solid_capstyle="butt"))]
    on_top = []
    for f in ("ude", "error"):
        dmp = _study_dmp(f, CASE1, ctx.demo.t, ctx.demo.q)
        for start, from_demo in (("at rest", False), ("demo velocity", True)):
            tr = dmp.rollout(dt=ctx.dt, demo_velocity=from_demo)
            e = tr.error(dmp.model.goal)
            records.append(_record("start_velocity", f, CASE1, dmp.model.tau, e, ctx.e_demo, tr.q[-1], dmp.model.goal,
                                   tr.omega, ctx.omega_demo, start=start,
                                   omega0_norm=round(float(np.linalg.norm(tr.omega[0])), 4)))
            width = (3.0 if f == "ude" else 1.2) if from_demo else 1.1
            style = dict(color=STYLE[f]["color"], linewidth=width, alpha=0.55 if f == "ude" and from_demo else 1.0,
                         linestyle="-" if from_demo else "--")
            (on_top if from_demo else curves).append((f"{_label(f)}, {start}", tr.t, tr.omega, style))
    curves += on_top
    records.sort(key=lambda r: FORMULATIONS.index(r["formulation"]))
    figures = []
    if ctx.plots:
        figures.append(plot_components(ctx.path("start_velocity_omega.png"),
                                       "A demo that starts moving: from rest (dashed) or from its velocity (solid)",
                                       r"\omega", curves, unit="rad/s"))
    return Outcome(records, figures, ["start: 'at rest' is the paper's DMP (z = 0); 'demo velocity' starts with the "
                                      "demo's first angular velocity (model.omega0), reset(demo_velocity=True)."])


def case2(ctx: Context) -> Outcome:
    """Paper fig. 2: alpha_z = 15, to the original goal and to Q'_g."""
    records, curves = [], [("demonstration", ctx.demo.t, ctx.e_demo, STYLE["demo"])]
    goal2 = ctx.case2_goal
    for f in FORMULATIONS:
        dmp = _study_dmp(f, CASE2, ctx.demo.t, ctx.demo.q)
        for name, goal in (("original goal", dmp.model.goal), ("new goal", goal2)):
            g = quat.same_hemisphere(goal, dmp.model.goal)
            tr = dmp.rollout(dt=ctx.dt, goal=g)
            e = tr.error(g)
            reference = ctx.e_demo * dmp.goal_scale(g)
            records.append(_record("case2", f, CASE2, dmp.model.tau, e, reference, tr.q[-1], g, tr.omega,
                                   _omega_of(reference, ctx.dt), target=name))
            style = dict(STYLE[f], alpha=1.0 if name == "new goal" else 0.45)
            curves.append((f"{_label(f)}, {name}", tr.t, e, style))
            if f == "error" and name == "new goal":
                curves.insert(1, ("demonstration scaled by S_g", ctx.demo.t, reference,
                                  dict(color="grey", linestyle=":", linewidth=1.6)))
    figures = []
    if ctx.plots:
        figures.append(plot_components(ctx.path("case2_error.png"),
                                       "Case 2 (alpha_z = 15): original goal and new goal Q'_g (fig. 2)"
                                       + verdict_note(records, "case2"), "e", curves))
    return Outcome(records, figures)


def tau2(ctx: Context) -> Outcome:
    """Paper fig. 5: tau = 2 against tau = 1, sampled so that the runs align."""
    records, curves = [], [("demonstration (tau = 1)", ctx.demo.t, ctx.e_demo, STYLE["demo"])]
    notes = []
    for f in FORMULATIONS:
        dmp = _study_dmp(f, CASE1, ctx.demo.t, ctx.demo.q)
        fast = dmp.rollout(dt=ctx.dt)
        slow = dmp.rollout(dt=2 * ctx.dt, tau=2 * dmp.model.tau)
        e_slow = slow.error(dmp.model.goal)
        stretch = float(np.abs(e_slow - fast.error(dmp.model.goal)).max())
        records.append(_record("tau2", f, CASE1, 2 * dmp.model.tau, e_slow, ctx.e_demo, slow.q[-1], dmp.model.goal,
                               slow.omega * 2, ctx.omega_demo, stretch_error_rad=stretch))
        notes.append(f"{f}: the tau = 2 run differs from the tau = 1 run stretched in time by at most {stretch:.1e} rad.")
        if f == "error":
            curves += [("proposed, tau = 1", fast.t, fast.error(dmp.model.goal), dict(color="tab:blue", linewidth=1.2)),
                       ("proposed, tau = 2", slow.t, e_slow, dict(color="tab:purple", linewidth=1.6)),
                       ("demonstration stretched to tau = 2", 2 * ctx.demo.t, ctx.e_demo,
                        dict(color="grey", linestyle=":", linewidth=1.6))]
    figures = []
    if ctx.plots:
        figures.append(plot_components(ctx.path("tau2_error.png"), "Temporal scaling: tau = 2 against tau = 1 (fig. 5)" + verdict_note(records, "tau2"),
                                       "e", curves))
    return Outcome(records, figures, notes)


def newgoal(ctx: Context) -> Outcome:
    """Paper fig. 6: the goal Q'_g = [0.3635, 0.6599, -0.5918, 0.2867]."""
    goal6 = ctx.newgoal_goal
    # The pairs that should coincide (the demo and the run to its own goal, the
    # scaled demo and the run to the new goal) are drawn as a wide pale band
    # with a thin line on it, so that neither hides the other.
    band = dict(linewidth=5.0, alpha=0.25, solid_capstyle="butt")
    records, curves = [], [("demonstration (band)", ctx.demo.t, ctx.e_demo, dict(band, color="black"))]
    for f in FORMULATIONS:
        dmp = _study_dmp(f, CASE1, ctx.demo.t, ctx.demo.q)
        base = dmp.rollout(dt=ctx.dt)
        tr = dmp.rollout(dt=ctx.dt, goal=goal6)
        e = tr.error(goal6)
        s_g = dmp.goal_scale(goal6)
        reference = ctx.e_demo * s_g
        measured = per_component_scale(base.error(dmp.model.goal), e)
        records.append(_record("newgoal", f, CASE1, dmp.model.tau, e, reference, tr.q[-1], goal6, tr.omega,
                               _omega_of(reference, ctx.dt),
                               component_scale=[round(float(v), 4) for v in measured],
                               expected_scale=[round(float(v), 4) for v in s_g],
                               paper_scale=None if ctx.user_demo else PAPER["fig6_scale"].tolist()))
        curves.append((_label(f) + ", new goal", tr.t, e, STYLE[f]))
        if f == "error":
            curves.insert(1, ("demonstration scaled by S_g (band)", ctx.demo.t, reference,
                              dict(band, color="tab:green")))
            curves.append(("quaternion error (proposed), original goal", base.t, base.error(dmp.model.goal),
                           dict(color="tab:blue", linestyle="--", linewidth=1.1)))
    figures = []
    if ctx.plots:
        figures.append(plot_components(ctx.path("newgoal_error.png"), "Spatial scaling to a new goal (fig. 6)" + verdict_note(records, "newgoal"), "e",
                                       curves))
    return Outcome(records, figures)


def phase_stop(ctx: Context) -> Outcome:
    """Paper figs. 7, 8: tau adaptation (27) with the robot (29) under a trapezoidal disturbance."""
    dmp = OrientationDMP(formulation="error", **CASE1).fit(ctx.demo.t, ctx.demo.q)
    duration = 6.0 * dmp.model.tau  # six demo durations (6 s for the paper's 1 s demo): time to wait and finish
    r = sim.run(dmp, dt=ctx.dt, duration=duration, disturbance=DISTURBANCE, stop="tau", gain=TAU_GAIN)
    e_dmp, e_robot = quat.error(dmp.model.goal, r.q_dmp), quat.error(dmp.model.goal, r.q_robot)
    free = dmp.rollout(dt=ctx.dt, duration=duration)
    rec = _record("phase_stop", "error", CASE1, dmp.model.tau, e_dmp[: len(ctx.e_demo)], free.error(dmp.model.goal)[: len(ctx.e_demo)],
                  r.q_dmp[-1], dmp.model.goal, None, None, robot_final_error_rad=float(np.linalg.norm(e_robot[-1])),
                  stop="tau", stop_gain=TAU_GAIN, disturbance_amplitude=list(DISTURBANCE.amplitude))
    rec["tau_max"] = float(r.tau.max())
    notes = [f"The disturbance: {DISTURBANCE}; tau adaptation gain alpha_ptau = {TAU_GAIN}. "
             f"max tau = {r.tau.max():.2f} (paper: {PAPER['tau_max']} with its own, unstated disturbance).",
             "Here max_dev_rad compares the disturbed DMP with the undisturbed run at equal times: it measures how "
             "long the DMP waited, not an error."]
    figures = []
    if ctx.plots:
        figures.append(plot_phase_stop(ctx.path("phase_stop_tau.png"), r.t, DISTURBANCE(r.t), r.tau))
        figures.append(plot_components(
            ctx.path("phase_stop_error.png"), "Tau adaptation under disturbance: DMP and simulated robot (fig. 8)"
            + verdict_note([rec], "phase_stop"), "e",
            [("demonstration", ctx.demo.t, ctx.e_demo, STYLE["demo"]),
             ("DMP (proposed, tau adaptation)", r.t, e_dmp, STYLE["error"]),
             ("simulated robot (29)", r.t, e_robot, dict(color="tab:orange", linewidth=1.3))]))
    return Outcome([rec], figures, notes)


def lwr4p(ctx: Context) -> Outcome:
    """Paper section 5, figs. 9, 10: both formulations on the simulated LWR4+ through the 1 kHz loop."""
    from qdmp.robot import EXPERIMENT_SEED, LWR4p, experiment_demo, experiment_start, run_loop

    demo = experiment_demo()
    goal = demo.q[-1]
    e_demo = quat.error(goal, demo.q)
    omega_demo = angular_velocity(demo.t, demo.q)[0]
    arm = LWR4p()
    records, e_curves, w_curves, notes = [], [], [], []
    for f in FORMULATIONS:
        dmp = _study_dmp(f, CASE1, demo.t, demo.q)
        q0 = experiment_start(arm, dmp.model.q0)
        r = run_loop(dmp, arm, q0)
        e_robot = quat.error(goal, r.orientation)
        omega_robot = angular_velocity(r.t, r.orientation)[0]
        drift = float(np.linalg.norm(r.position - r.position[0], axis=1).max())
        gap = float(orientation_gap(r.q_dmp, r.orientation).max())
        records.append(_record("lwr4p", f, CASE1, dmp.model.tau, e_robot, e_demo, r.orientation[-1], goal, omega_robot,
                               omega_demo, position_drift_m=drift, robot_dmp_gap_rad=gap,
                               limit_flags=int(r.limit_flags.max()),
                               cycle_median_us=round(r.timing["compute_median_s"] * 1e6, 2)))
        e_curves.append((_label(f) + " (robot)", r.t, e_robot, STYLE[f]))
        w_curves.append((_label(f) + " (robot)", r.t, omega_robot, STYLE[f]))
        notes.append(f"{f}: flange position drift {drift:.1e} m, robot-to-DMP orientation gap {gap:.1e} rad; "
                     f"{r.timing['summary']}")
    notes.insert(0, "The demo: the embedded generator from the experiment's Q0 to Qg over 5 s (a hand-guided pace "
                    "the arm's joint-velocity limits allow). The LWR4+ starts at the IK solution for Q0 from the seed "
                    f"{EXPERIMENT_SEED.tolist()}; the loop runs back to back (no sleeping) at a 1 ms period.")
    figures = []
    if ctx.plots:
        figures.append(plot_components(ctx.path("lwr4p_error.png"),
                                       "Simulated LWR4+ at 1 kHz: quaternion error (fig. 9)" + verdict_note(records, "lwr4p"), "e",
                                       [("demonstration", demo.t, e_demo, STYLE["demo"])] + e_curves))
        figures.append(plot_components(ctx.path("lwr4p_omega.png"),
                                       "Simulated LWR4+ at 1 kHz: angular velocity (fig. 10)" + verdict_note(records, "lwr4p"), r"\omega",
                                       [("demonstration", demo.t, omega_demo, STYLE["demo"])] + w_curves,
                                       unit="rad/s"))
    return Outcome(records, figures, notes)


def lasa(ctx: Context) -> Outcome:
    """LASA handwriting shapes on S^3 (the Riemannian LASA construction of the docstring below), both formulations,
    two gain settings, tangent curves scaled x1, x2, x3, to the original and a rotated goal."""
    shapes = lasa_tangents()
    rotated = quat.exp([0.25, -0.15, 0.2])
    per_run: List[Dict[str, Any]] = []
    for name, t, v in shapes:
        for scale in (1, 2, 3):
            q = quat.make_continuous(quat.exp(scale * v))  # q = [cos|v|, sin|v| v/|v|], eq. (34)
            goal_d = q[-1]
            e_d = quat.error(goal_d, q)
            for gains in (CASE1, CASE2):
                for f in FORMULATIONS:
                    dmp = _study_dmp(f, gains, t, q)
                    for goal_name, goal in (("original", goal_d), ("rotated", quat.mul(rotated, goal_d))):
                        g = quat.same_hemisphere(goal, dmp.model.goal)
                        tr = dmp.rollout(dt=float(t[1] - t[0]), duration=float(t[-1] - t[0]), goal=g)
                        m = min(len(tr.t), len(e_d))
                        s_g = dmp.goal_scale(g)
                        # On SO(3), to the scaled demo's orientations.
                        gap = orientation_gap(quat.from_error(g, e_d[:m] * s_g), tr.q[:m])
                        d = {"max_dev_rad": float(gap.max()), "rms_dev_rad": float(np.sqrt(np.mean(gap ** 2))),
                             "max_abs_scale": float(np.abs(s_g).max())}
                        per_run.append({"shape": name, "scale": scale, "goal": goal_name, "formulation": f,
                                        "alpha_z": gains["alpha_z"], **d,
                                        "final_error_rad": float(np.linalg.norm(quat.error(g, tr.q[-1])))})
    rows = []
    for key in sorted({(r["scale"], r["goal"], r["alpha_z"], r["formulation"]) for r in per_run}):
        group = [r for r in per_run if (r["scale"], r["goal"], r["alpha_z"], r["formulation"]) == key]
        devs = np.array([r["max_dev_rad"] for r in group])
        worst = group[int(np.argmax(devs))]
        rows.append({"scenario": "lasa", "scale": key[0], "goal": key[1], "alpha_z": key[2], "formulation": key[3],
                     "demos": int(len(devs)), "median_max_dev_rad": float(np.median(devs)),
                     "worst_max_dev_rad": float(devs.max()), "worst_shape": worst["shape"],
                     "worst_max_abs_scale": round(worst["max_abs_scale"], 2)})
    figures = [plot_lasa(ctx.path("lasa.png"), rows)] if ctx.plots else []
    notes = [f"{len(shapes)} shapes; demo pair (0, 1) of each: v = [x_0, y_0, x_1] / 100, q = [cos|v|, sin|v| v/|v|]; "
             "rotated goal = exp([0.25, -0.15, 0.2]) * Qg. Deviation: the largest angle |2 log(q_ref conj(q))| between "
             "the DMP and the scaled demo's orientations q_ref = exp(-S_g e_Q,d / 2) Qg. Where a component of e_Q0 is "
             "small but above the degenerate-scaling threshold, S_g amplifies it (worst_max_abs_scale): the "
             "goal-scaling degeneracy of DMPs; the deviation then measures how far each formulation is from that "
             "amplified target."]
    return Outcome(rows, figures, notes)


def sensitivity(ctx: Context) -> Outcome:
    """What drives each formulation off the demo: alpha_z, the goal, the rotation's size and a moving start swept
    one at a time on the embedded demo, a control demo and the LASA shapes; the claims checked on each demo."""
    from . import sensitivity as sweeps

    timings = []
    start = time.perf_counter()
    cases, left_out = sweeps.demo_cases(ctx.demo, ctx.lasa_shapes, own_control=ctx.user_demo is not None)
    timings.append(("demos", time.perf_counter() - start))
    runs, checks = [], []
    for data in ("embedded", "control", "lasa"):
        start = time.perf_counter()
        group = [c for c in cases if c.data == data]
        for case in group:
            case_runs = sweeps.sweep(case)
            runs += case_runs
            checks.append((case, sweeps.claim_checks(case_runs)))
        timings.append((f"{data} ({len(group)} demo{'s' if len(group) > 1 else ''}, "
                        f"{sum(1 for r in runs if r['data'] == data)} runs)", time.perf_counter() - start))
    records = sweeps.summarise(runs)
    for data, reason in left_out.items():
        records.append({"scenario": f"sensitivity:{data}", "skipped": reason})
    for claim in CLAIMS:
        for data in ("embedded", "control", "lasa"):
            values = [(c, v[claim]) for c, v in checks if c.data == data]
            if not values:
                continue
            decided = [bool(v) for _, v in values if v is not None]
            records.append({"scenario": "sensitivity_claims", "claim": claim, "data": data,
                            "holds": None if not decided else float(np.mean(decided)), "demos": len(values),
                            "undecided": len(values) - len(decided),
                            "max_error_norm_rad": float(np.median([c.max_error_norm for c, _ in values]))})
    start = time.perf_counter()
    figures = [plot_sensitivity(ctx.path("sensitivity.png"), records)] if ctx.plots else []
    timings.append(("figure", time.perf_counter() - start))
    notes = ["Each run: a C++ fit (60 kernels, least squares) and rollout at the demo's step, compared with the "
             "(scaled) demo on SO(3): the largest angle |2 log(q_ref conj(q))|, q_ref = exp(-S_g e_Q,d / 2) Qg. "
             "Sweeps: alpha_z (beta_z = alpha_z / 4); the goal moved along e_Q0 (e'_Q0 = s e_Q0) or turned 0.5 rad "
             "about an axis perpendicular to e_Q0; the demo's shape scaled to |e_Q0| = 0.5 .. 6.0 rad; the demo cut "
             "0-30 % into its motion, rolled out from rest and from the demo's velocity. All at alpha_z = 60 but the "
             "alpha_z sweep. The control demo: the embedded one's start and goal without its wind-up, starting at "
             "rest. max_dev_rad None: the formulation refuses the demo (Ude past a full turn). For LASA, "
             "max_dev_rad and omega_reversals are medians over the shapes, worst_* the worst shape; a goal turned "
             "perpendicular to a small e_Q0 meets large S_g components (the goal-scaling degeneracy of DMPs).",
             "Time: " + "; ".join(f"{label} {seconds:.1f} s" for label, seconds in timings) + "."]
    notes += [f"Left out: the {data} demos ({reason})." for data, reason in left_out.items()]
    return Outcome(records, figures, notes)


def rhythmic(ctx: Context) -> Outcome:
    """Rhythmic DMPs, not a claim of the paper: a wiping recording, its period, the cycle followed, a change, a stop.

    A wiping motion recorded for a few cycles, its estimated period, the cycle followed, a period and amplitude
    change during the run, and a stop at the anchor (qdmp.paper.rhythmic_showcase)."""
    from . import rhythmic_showcase

    return Outcome(*rhythmic_showcase.run(ctx))


def shaping(ctx: Context) -> Outcome:
    """Shaping a run, not a claim of the paper: obstacles on the path, a cone, a via-point, a speed limit.

    The embedded demo's Cartesian DMP around a sphere and a superquadric on its path, its tool axis in a cone
    the demo leaves, through a via-point off the demo, under a speed limit (qdmp.paper.shaping_showcase)."""
    from . import shaping_showcase

    return Outcome(*shaping_showcase.run(ctx))


SCENARIOS: Dict[str, Callable[[Context], Outcome]] = {
    "case1": case1, "case2": case2, "tau2": tau2, "newgoal": newgoal, "phase_stop": phase_stop, "lwr4p": lwr4p,
    "lasa": lasa, "start_velocity": start_velocity, "sensitivity": sensitivity, "rhythmic": rhythmic,
    "shaping": shaping,
}
DEFAULT_SCENARIOS = ("case1", "case2", "tau2", "newgoal", "phase_stop", "lwr4p", "lasa", "start_velocity",
                     "sensitivity", "rhythmic", "shaping")


# The scenarios that do not run on a user's demo, and why.
USER_DEMO_LEAVES_OUT = {
    "lwr4p": "it runs the paper's experiment (section 5: its own start and goal on the simulated LWR4+), not a "
             "recording; run yours on the arm with `qdmp-rt --model`",
    "lasa": "it compares the formulations on the 30 LASA shapes, whatever the demo; it runs with the embedded demo",
    "rhythmic": "it shows the rhythmic DMPs on a generated recording of a few cycles, not a discrete motion; fit a "
                "recording of yours with `qdmp fit --rhythmic`",
    "shaping": "it shows obstacles, cones, via-points and limits placed for the embedded demo's path; place yours "
               "with dmp.set_obstacles, set_cones, set_via_points and set_limits (docs/shaping.md)",
}


def run_scenario(name: str, ctx: Context) -> Outcome:
    if name not in SCENARIOS:
        raise ValueError(f"scenario: unknown {name!r}; choose from {', '.join(SCENARIOS)}")
    return SCENARIOS[name](ctx)


def uniform_demo(demo: Demo) -> Tuple[Demo, Optional[float]]:
    """``demo`` on a uniform grid of its median interval (quaternions interpolated along the geodesic,
    positions linearly), as the study's rollouts are sampled; and the step, or None where it already was."""
    t = demo.t - demo.t[0]
    h = float(np.median(np.diff(t)))
    if np.abs(np.diff(t) - h).max() <= 1e-9 * h:
        return Demo(t=t, q=demo.q, y=demo.y, time_offset=demo.time_offset), None
    grid = np.arange(int(np.floor(t[-1] / h + 1e-9)) + 1) * h
    k = np.clip(np.searchsorted(t, grid, side="right") - 1, 0, len(t) - 2)
    s = ((grid - t[k]) / (t[k + 1] - t[k]))[:, None]
    q = quat.make_continuous(demo.q)
    q_grid = quat.from_error(q[k], -s * quat.error(q[k + 1], q[k]))  # exp(s e / 2) q_k: the geodesic from q_k
    y = None if demo.y is None else demo.y[k] + s * (demo.y[k + 1] - demo.y[k])
    return Demo(t=grid, q=q_grid, y=y, time_offset=demo.time_offset), h


@dataclass
class Reproduction:
    """What :func:`reproduce` did: the scenarios run (name, docstring, Outcome, seconds), those left out
    with the reason, every record (``metrics.json``) and the claims ``(claim, measured, verdict)``."""

    scenarios: List[Tuple[str, str, Outcome, float]]
    skipped: Dict[str, str]
    records: List[Dict[str, Any]]
    claims: List[Tuple[str, str, str]]


def reproduce(out: str = "results", demo: Optional[Demo] = None, *, name: Optional[str] = None,
              only: Optional[List[str]] = None, plots: bool = True, lasa_shapes: Optional[int] = None,
              log: Callable[[str], None] = print) -> Reproduction:
    """The paper's simulation study, written to ``out`` (``report.md``, ``metrics.json``, the figures), as
    ``qdmp reproduce`` runs it: on the embedded demo, or on ``demo`` (a ``qdmp.data.Demo``, e.g. from
    ``qdmp.load_demo``; ``name``: its source, for the report). A user's demo runs every scenario that
    applies to it (not those of :data:`USER_DEMO_LEAVES_OUT`, nor one whose DMP refuses the demo, as the
    classic formulation refuses a motion of a full turn or more), resampled to a uniform step of its median
    interval where it is not uniform; the goals of case 2 and fig. 6 are then derived from the demo. A
    scenario that cannot run (the LASA extra missing) is left out with the reason, in the report, in
    ``metrics.json`` (a record ``{"scenario": name, "skipped": reason}``) and in the verdict of every
    claim whose check it would have been. ``only``: run just these scenarios."""
    from .report import claims, write_report

    names = list(only or DEFAULT_SCENARIOS)
    unknown = [n for n in names if n not in SCENARIOS]
    if unknown:
        raise ValueError(f"only: unknown scenario {', '.join(unknown)}; choose from {', '.join(SCENARIOS)}")
    skipped: Dict[str, str] = {}
    step = None
    if demo is None:
        ctx = Context(out=out, plots=plots, lasa_shapes=lasa_shapes)
    else:
        if not isinstance(demo, Demo):
            raise ValueError(f"demo: must be a qdmp.data.Demo (qdmp.load_demo), got {type(demo).__name__}")
        uniform, step = uniform_demo(demo)
        ctx = Context(out=out, demo=uniform, plots=plots, lasa_shapes=lasa_shapes, user_demo=name or "your demo")
        for n in names:
            if n in USER_DEMO_LEAVES_OUT:
                skipped[n] = USER_DEMO_LEAVES_OUT[n]
        names = [n for n in names if n not in skipped]
    os.makedirs(out, exist_ok=True)
    done: List[Tuple[str, str, Outcome, float]] = []
    for n in names:
        start = time.perf_counter()
        try:
            outcome = run_scenario(n, ctx)
        except RuntimeError as exc:  # an optional dependency missing: said where it is read
            skipped[n] = str(exc)
            log(f"[{n}] left out: {exc}")
            continue
        except ValueError as exc:
            if ctx.user_demo is None:  # the embedded demo fits every scenario: this is a defect, not a demo
                raise
            # A user's demo a scenario's DMP cannot take (Ude's (8) refuses a motion of a full turn or more).
            skipped[n] = f"its DMP refuses this demo: {exc}"
            log(f"[{n}] left out: {skipped[n]}")
            continue
        seconds = time.perf_counter() - start
        done.append((n, SCENARIOS[n].__doc__ or n, outcome, seconds))
        log(f"[{n}] {len(outcome.records)} records, {len(outcome.figures)} figures, {seconds:.2f} s")
    for n, reason in skipped.items():
        if n in USER_DEMO_LEAVES_OUT and ctx.user_demo is not None:
            log(f"[{n}] left out: {reason}")
    records = [r for _, _, o, _ in done for r in o.records]
    for r in records:
        if "formulation" in r:
            r.setdefault("integrator", "rk4")  # every scenario runs qdmp's default scheme
    records += [{"scenario": n, "skipped": reason} for n, reason in skipped.items()]
    _files.write_text(os.path.join(out, "metrics.json"), json.dumps(records, indent=1))
    write_report(os.path.join(out, "report.md"), done, _demo_note(ctx, step), skipped,
                 demo_label="this demo" if ctx.user_demo else "embedded")
    return Reproduction(done, skipped, records, claims(records))


def _demo_note(ctx: Context, step: Optional[float]) -> str:
    d = ctx.demo
    scheme = ("Every run is integrated with qdmp's default scheme, the classical Runge-Kutta method of order 4, at "
              "the demo's sampling step; at dt = 1 ms it is within 1e-8 rad of the dt -> 0 solution (7e-7 rad for the "
              "classic formulation to the fig. 6 goal; tests/cpp/test_integrator.cpp). Every fit uses qdmp's default "
              "regression, least squares over all kernels (ridge 1e-9); the paper's locally weighted regression is "
              "regression='lwr' (its accuracy at equal kernel count: bench/README.md).")
    if ctx.user_demo is None:
        return ("The embedded default demo (docs/demo.md): the paper's case-1 start and goal, a rotation axis that "
                "turns along the way, filtered recording noise, a recording that starts while already moving; "
                f"{len(d.t)} samples over {d.t[-1]:.2f} s. " + scheme)
    e0 = float(np.linalg.norm(quat.error(d.q[-1], d.q[0])))
    resampled = "" if step is None else (f" (resampled to a uniform step of {step:.4g} s, its median interval, "
                                         "for the comparison)")
    return (f"The user's demo {ctx.user_demo}: {len(d.t)} samples over {d.t[-1]:.3f} s{resampled}, |e_Q0| = "
            f"{e0:.2f} rad from its start to its goal. The goals of case 2 and fig. 6 are derived from it (its goal "
            "turned 0.5 rad about an axis perpendicular to e_Q0; its goal rotated by exp([0.25, -0.15, 0.2])), not "
            "the paper's, which belong to the paper's demo; the control demo of the sensitivity scenario has this "
            "demo's start, goal and duration. " + scheme)
