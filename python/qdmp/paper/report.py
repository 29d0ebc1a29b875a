"""report.md: a table per scenario, the figures, and the paper's claims next to what qdmp measured."""

from __future__ import annotations

from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from qdmp import _files  # the safe writer every file of qdmp goes through

__all__ = ["CLAIMS", "claims", "claims_on_demos", "verdict_note", "write_report", "deviates_and_oscillates", "follows_calmly",
           "worse_with_gain", "STRETCH_TOLERANCE", "FOLLOW_TOLERANCE", "SCALE_TOLERANCE"]

# The paper's claims that a demo's properties can decide, and the property named for each.
CLAIMS: Dict[str, Tuple[str, str]] = {
    "case1": ("Case 1 (alpha_z = 60): the classic formulation oscillates and deviates, the proposed one follows",
              "max |e_Q| along the demo (the classic log map folds past pi)"),
    "case2": ("Case 2 (alpha_z = 15): the classic formulation follows the demo to its own goal",
              "low gains, the demo's own goal"),
    "case2_new_goal": ("Case 2: to a new goal the classic formulation oscillates again",
                       "a goal off the demo's (here 0.5 rad about an axis perpendicular to e_Q0)"),
    "newgoal": ("A new goal scales the proposed formulation's e_Q by S_g per component",
                "the goal's displacement (S_g)"),
    "tau2": ("tau = 2 stretches the motion in time", "none: a property of the DMP"),
    "alpha_z": ("Larger alpha_z makes the classic formulation's oscillations more intense",
                "alpha_z (Ude's deviation at 120 against 15)"),
    "follow": ("The proposed formulation follows the (scaled) demo",
               "none (largest deviation at alpha_z 15 and 60, own and new goal < 0.15 rad)"),
}


# The criteria of the claims, on records with max_dev_rad and omega_reversals; the
# per-demo checks of the sensitivity scenario use the same ones.
STRETCH_TOLERANCE = 1e-6  # rad: tau = 2 is the tau = 1 run stretched
FOLLOW_TOLERANCE = 0.15  # rad: the proposed formulation follows the (scaled) demo
SCALE_TOLERANCE = 0.05  # per-component scale against S_g


def deviates_and_oscillates(ude: Record, error: Record) -> bool:
    """The classic formulation deviates (over 3x the proposed one) and reverses omega more often."""
    return bool(ude["max_dev_rad"] > 3 * error["max_dev_rad"] and ude["omega_reversals"] > error["omega_reversals"])


def follows_calmly(ude: Record, error: Record) -> bool:
    """The classic formulation stays within 3x the proposed one's deviation, without extra reversals."""
    return bool(ude["max_dev_rad"] < 3 * error["max_dev_rad"]
                and ude["omega_reversals"] <= max(error["omega_reversals"], 0))


def worse_with_gain(low: Record, high: Record) -> bool:
    """At the higher alpha_z the deviation is over twice that at the lower one, with no fewer reversals."""
    return bool(high["max_dev_rad"] > 2 * low["max_dev_rad"] and high["omega_reversals"] >= low["omega_reversals"])

Record = Dict[str, Any]


def _find(records: List[Record], **match: Any) -> Optional[Record]:
    for r in records:
        if all(r.get(k) == v for k, v in match.items()):
            return r
    return None


def _verdict(ok: bool, partly: bool = False) -> str:
    return "reproduced" if ok else ("partly" if partly else "not reproduced")


def claims(records: List[Record]) -> List[Tuple[str, str, str]]:
    """(claim, what qdmp measured, verdict) for each claim of the paper whose scenario ran; the verdict of a
    claim the sensitivity scenario also checks on other demos says where that check did not run."""
    return [(claim, measured, verdict + _unchecked(key, records)) for key, claim, measured, verdict in _claims(records)]


def _unchecked(key: str, records: List[Record]) -> str:
    """"" where the claim ``key`` was also checked on the control demo and the LASA shapes, else what was not."""
    if key not in CLAIMS:
        return ""
    checked = {r["data"] for r in records if r.get("scenario") == "sensitivity_claims" and r.get("claim") == key}
    skipped = {r["scenario"]: r["skipped"] for r in records if "skipped" in r}
    if "control" not in checked:
        why = skipped.get("sensitivity", "the sensitivity scenario, which checks it there, did not run")
        return f" (on this demo only: not checked on the control demo and the LASA shapes; {why})"
    if "lasa" not in checked:
        return f" (not checked on the LASA shapes: {skipped.get('sensitivity:lasa', 'they did not run')})"
    return ""


# The scenario whose figure a claim of _claims belongs to, where its key is not the scenario's name.
_SCENARIO_OF = {"case2_new_goal": "case2", "alpha_z": "sensitivity"}


def verdict_note(records: List[Record], scenario: str) -> str:
    """For a figure's title: "" when every claim drawn from ``scenario``'s records
    is reproduced, else which verdict it got (" — claim not reproduced")."""
    verdicts = [v for key, _, _, v in _claims(records) if _SCENARIO_OF.get(key, key) == scenario]
    for verdict in ("not reproduced", "partly"):
        if verdict in verdicts:
            return f" — paper's claim {verdict}" if verdict == "not reproduced" else " — paper's claim partly reproduced"
    return ""


def _claims(records: List[Record]) -> List[Tuple[str, str, str, str]]:
    """(key, claim, what qdmp measured, verdict); the key is the claim's in CLAIMS where it has one,
    else its scenario's name."""
    out: List[Tuple[str, str, str, str]] = []
    e1, u1 = _find(records, scenario="case1", formulation="error"), _find(records, scenario="case1", formulation="ude")
    if e1 and u1:
        ratio = u1["max_dev_rad"] / e1["max_dev_rad"]
        out.append(("case1", "Case 1 (alpha_z = 60): the classic formulation oscillates and deviates from the demo; the "
                    "proposed one follows it (figs. 1, 3, 4)",
                    f"max deviation: Ude {u1['max_dev_rad']:.3f} rad, proposed {e1['max_dev_rad']:.3f} rad "
                    f"({ratio:.1f}x); extra omega reversals: Ude {u1['omega_reversals']}, proposed {e1['omega_reversals']}",
                    _verdict(deviates_and_oscillates(u1, e1), ratio > 1.5)))
    u2o = _find(records, scenario="case2", formulation="ude", target="original goal")
    e2o = _find(records, scenario="case2", formulation="error", target="original goal")
    if u2o and e2o:
        calm = u2o["omega_reversals"] <= max(e2o["omega_reversals"], 0)
        close = u2o["max_dev_rad"] < 3 * e2o["max_dev_rad"]
        out.append(("case2", "Case 2 (alpha_z = 15): the classic formulation reproduces the demo to the original goal "
                    "without oscillation (fig. 2)",
                    f"Ude max deviation {u2o['max_dev_rad']:.3f} rad (proposed {e2o['max_dev_rad']:.3f} rad), extra "
                    f"omega reversals {u2o['omega_reversals']}",
                    _verdict(follows_calmly(u2o, e2o), calm or close)))
    u2n = _find(records, scenario="case2", formulation="ude", target="new goal")
    e2n = _find(records, scenario="case2", formulation="error", target="new goal")
    if u2n and e2n:
        ratio = u2n["max_dev_rad"] / e2n["max_dev_rad"]
        out.append(("case2_new_goal", "Case 2: to the new goal Q'_g the classic formulation oscillates again (fig. 2)",
                    f"max deviation from S_g e_Q,d: Ude {u2n['max_dev_rad']:.3f} rad, proposed "
                    f"{e2n['max_dev_rad']:.3f} rad ({ratio:.1f}x); extra omega reversals: Ude "
                    f"{u2n['omega_reversals']}, proposed {e2n['omega_reversals']}",
                    _verdict(deviates_and_oscillates(u2n, e2n), ratio > 1.5)))
    e6 = _find(records, scenario="newgoal", formulation="error")
    if e6:
        scale = np.array(e6["component_scale"])
        if e6.get("paper_scale") is not None:
            err = float(np.abs(scale - e6["paper_scale"]).max())
            out.append(("newgoal", "The new goal of fig. 6 scales the error trajectory by diag(1.8, 0.5, 0.4)",
                        f"measured per-component scale {scale.tolist()} (S_g of the embedded demo "
                        f"{e6['expected_scale']}); largest difference from the paper's rounded values {err:.3f}",
                        _verdict(err < SCALE_TOLERANCE, err < 2 * SCALE_TOLERANCE)))
        else:
            err = float(np.abs(scale - e6["expected_scale"]).max())
            out.append(("newgoal", "A new goal scales the proposed formulation's error trajectory by S_g per "
                        "component (fig. 6)",
                        f"measured per-component scale {scale.tolist()} against S_g {e6['expected_scale']}; largest "
                        f"difference {err:.3f}", _verdict(err < SCALE_TOLERANCE, err < 2 * SCALE_TOLERANCE)))
    t2 = _find(records, scenario="tau2", formulation="error")
    if t2:
        out.append(("tau2", "tau = 2 stretches the motion in time (fig. 5)",
                    f"the tau = 2 run equals the tau = 1 run stretched in time to {t2['stretch_error_rad']:.1e} rad",
                    _verdict(t2["stretch_error_rad"] < STRETCH_TOLERANCE)))
    ps = _find(records, scenario="phase_stop")
    if ps:
        ok = ps["tau_max"] > 10 and ps["final_error_rad"] < 1e-3 and ps["robot_final_error_rad"] < 1e-3
        out.append(("phase_stop", "Under the trapezoidal disturbance tau rises to large values (max 48.58), the DMP waits, then "
                    "completes the motion (figs. 7, 8)",
                    f"max tau {ps['tau_max']:.2f}; final error DMP {ps['final_error_rad']:.1e} rad, robot "
                    f"{ps['robot_final_error_rad']:.1e} rad. The peak value depends on the disturbance's size, which "
                    "the paper does not state", _verdict(ok)))
    el, ul = _find(records, scenario="lwr4p", formulation="error"), _find(records, scenario="lwr4p", formulation="ude")
    if el and ul:
        ratio = ul["max_dev_rad"] / el["max_dev_rad"]
        out.append(("lwr4p", "Experiment (section 5, LWR4+ at 1 kHz): the proposed formulation follows the demo, the classic one "
                    "oscillates (figs. 9, 10) — here on a simulated arm",
                    f"robot's max deviation from the demo: Ude {ul['max_dev_rad']:.3f} rad, proposed "
                    f"{el['max_dev_rad']:.3f} rad ({ratio:.1f}x); extra omega reversals: Ude {ul['omega_reversals']}, "
                    f"proposed {el['omega_reversals']}; flange drift {max(el['position_drift_m'], ul['position_drift_m']):.1e} m"
                    + ("" if ratio > 1.5 else ". Why not: this start and goal are |e_Q0| = 2.03 rad apart (< pi), where "
                       "the classic formulation is nearly linear, and the generated demo at a pace the arm allows "
                       "keeps it there; the paper's recording is not available"),
                    _verdict(deviates_and_oscillates(ul, el), ratio > 1.5)))
    ude_alpha = {r["value"]: r for r in records if (r.get("scenario"), r.get("sweep"), r.get("data"),
                                                    r.get("formulation")) == ("sensitivity", "alpha_z", "embedded", "ude")}
    if all(a in ude_alpha and ude_alpha[a]["max_dev_rad"] is not None for a in (15.0, 120.0, 250.0)):
        low, high, top = ude_alpha[15.0], ude_alpha[120.0], ude_alpha[250.0]
        out.append(("alpha_z", "For larger alpha_z/tau, beta_z/tau the classic formulation's oscillations become "
                    "more intense (section 4)",
                    "Ude's max deviation from the demo at alpha_z = 15, 60, 120, 250: "
                    + ", ".join(f"{ude_alpha[a]['max_dev_rad']:.3f}" for a in (15.0, 60.0, 120.0, 250.0) if a in ude_alpha)
                    + f" rad; extra omega reversals {low['omega_reversals']} -> {high['omega_reversals']} -> "
                    f"{top['omega_reversals']} (embedded demo; the control demo and LASA below)",
                    _verdict(worse_with_gain(low, high), top["max_dev_rad"] > low["max_dev_rad"])))
    follow = [r for r in records if r.get("formulation") == "error" and r["scenario"] in ("case1", "case2", "newgoal", "tau2")]
    if follow:
        worst = max(r["max_dev_rad"] for r in follow)
        out.append(("follow", "The proposed formulation follows the (scaled) demo in every scenario",
                    f"largest deviation over {len(follow)} runs: {worst:.3f} rad", _verdict(worst < FOLLOW_TOLERANCE, worst < 2 * FOLLOW_TOLERANCE)))
    return out


def claims_on_demos(records: List[Record], demo_label: str = "embedded") -> List[Tuple[str, str, str, str, str, str]]:
    """(claim, the demo property that drives it, embedded, control, LASA, reading) from the
    sensitivity scenario's claim checks: whether each claim holds on each demo (LASA: the share of shapes)."""
    checks = {(r["claim"], r["data"]): r for r in records if r.get("scenario") == "sensitivity_claims"}
    out = []
    for claim, (text, driver) in CLAIMS.items():
        row = [checks.get((claim, d)) for d in ("embedded", "control", "lasa")]
        if not any(row):
            continue

        def cell(r: Optional[Record], share: bool) -> str:
            if r is None or r["holds"] is None:
                return "-"
            if share:
                return f"{100 * r['holds']:.0f} % of {r['demos'] - r['undecided']}"
            return "holds" if r["holds"] else "does not hold"

        embedded, control, lasa = row
        ran = [r is not None and r["holds"] is not None for r in row]
        holds = [ran[k] and row[k]["holds"] >= 0.5 for k in range(3)]  # type: ignore[index]
        if all(holds):
            reading = "holds on every demo set"
        elif all(h for h, r in zip(holds, ran) if r) and any(holds):
            reading = "holds on every demo set that ran"
        elif holds[0] and not holds[1] and not holds[2]:
            reading = ("holds only on the embedded demo, which was built for it (docs/demo.md)" if demo_label == "embedded"
                       else f"holds only on {demo_label}")
        elif not any(holds):
            reading = "does not hold on these demos"
        else:
            reading = "depends on the demo"
        if claim == "case1":
            driver += "; " + ", ".join(f"{name} {r['max_error_norm_rad']:.2f} rad" for name, r in
                                       zip((demo_label, "control", "LASA median"), row) if r is not None)
        out.append((text, driver, cell(embedded, False), cell(control, False), cell(lasa, True), reading))
    return out


def _part_name(name: str) -> str:
    """"sensitivity:lasa" (a part of a scenario) as "sensitivity (its lasa demos)"."""
    scenario, _, part = name.partition(":")
    return f"{scenario} (its {part} demos)" if part else scenario


def _cell(text: str) -> str:
    """Text for a Markdown table cell: a "|" (as in |e_Q|) would end the cell."""
    return text.replace("|", "\\|")


def _fmt(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, list):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    return str(value)


COLUMNS = ("formulation", "target", "start", "omega0_norm", "alpha_z", "beta_z", "tau", "max_dev_rad", "rms_dev_rad", "final_error_rad",
           "omega_reversals", "tau_max", "component_scale", "position_drift_m", "robot_dmp_gap_rad", "cycle_median_us")
SENSITIVITY_COLUMNS = ("sweep", "value", "start", "data", "formulation", "max_dev_rad", "omega_reversals",
                       "worst_max_dev_rad", "worst_omega_reversals", "worst_shape", "refused")
LASA_COLUMNS = ("scale", "goal", "alpha_z", "formulation", "demos", "median_max_dev_rad", "worst_max_dev_rad",
                "worst_shape", "worst_max_abs_scale")
SHOWCASE_COLUMNS = ("measure", "value", "unit", "target")


def _table(rows: List[Record], columns: Tuple[str, ...]) -> List[str]:
    cols = [c for c in columns if any(c in r for r in rows)]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        lines.append("| " + " | ".join(_fmt(r.get(c)) for c in cols) + " |")
    return lines


def write_report(path: str, scenarios: List[Tuple[str, str, Any, float]], demo_note: str,
                 skipped: Optional[Dict[str, str]] = None, demo_label: str = "embedded") -> None:
    """``scenarios``: (name, docstring, Outcome, seconds) in run order; ``skipped``: the scenarios left out,
    with the reason; ``demo_label``: the column of the study's demo in the table of claims on several demos."""
    skipped = skipped or {}
    records = [r for _, _, o, _ in scenarios for r in o.records]
    records += [{"scenario": name, "skipped": reason} for name, reason in skipped.items()]
    lines = ["# qdmp reproduction of the paper's simulation study", "",
             "Generated by `qdmp reproduce`. Every number below was measured in this run.", "", demo_note, "",
             "Deviation: the largest (max) and RMS distance, in rad, between the DMP's error trajectory "
             "e_Q = 2 log(Qg conj(Q)) and the demo's (scaled by S_g for a new goal, stretched for tau = 2), "
             "at the demo's sampling. omega_reversals: sign changes of the angular-velocity components beyond "
             "the demo's own (5% hysteresis).", ""]
    lines += ["## Claims of the paper", "", "| claim | measured | verdict |", "|---|---|---|"]
    for claim, measured, verdict in claims(records):
        head, _, caveat = verdict.partition(" (")
        lines.append(f"| {_cell(claim)} | {_cell(measured)} | **{head}**{_cell(' (' + caveat) if caveat else ''} |")
    left_out = dict(skipped, **{r["scenario"]: r["skipped"] for r in records if "skipped" in r})
    if left_out:
        lines += ["", "## Left out", "", "These scenarios (or parts) did not run, so their claims are missing above "
                  "or say what was not checked:", ""]
        lines += [f"- {_part_name(name)}: {reason}" for name, reason in left_out.items()]
    wide = claims_on_demos(records, demo_label)
    if wide:
        lines += ["", "## Claims on more than one demo", "",
                  f"Each claim checked, with the criteria of the table above, on the {demo_label} demo, the control "
                  "demo (the same start and goal without a wind-up, starting at rest) and the 30 LASA shapes on S^3 "
                  "(the share of shapes where it holds; - where they did not run), from the runs of the sensitivity "
                  "scenario (deviation on SO(3)).", "",
                  f"| claim | what drives it | {demo_label} | control | LASA | reading |", "|---|---|---|---|---|---|"]
        lines += [f"| {' | '.join(_cell(c) for c in row)} |" for row in wide]
    for name, doc, outcome, seconds in scenarios:
        lines += ["", f"## {name}", "", doc.strip().splitlines()[0], "", f"(ran in {seconds:.2f} s)", ""]
        shown = [r for r in outcome.records if r.get("scenario") != "sensitivity_claims"]
        lines += _table(shown, {"lasa": LASA_COLUMNS, "sensitivity": SENSITIVITY_COLUMNS,
                                "rhythmic": SHOWCASE_COLUMNS, "shaping": SHOWCASE_COLUMNS}.get(name, COLUMNS))
        for note in outcome.notes:
            lines += ["", note]
        for fig in outcome.figures:
            lines += ["", f"![{fig}]({fig})"]
    _files.write_text(path, "\n".join(lines) + "\n")
