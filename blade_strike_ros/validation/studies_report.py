"""Regenerate ``docs/studies.md``: the paper's parametric studies against what the paper states.

    python -m blade_strike_ros.validation.studies_report --out docs/studies.md

``make validate`` calls :func:`write_studies_report`. Every study reads the rotor file
(``config/h46_paper.yaml``, the paper configuration, by default), so a recalibrated strike geometry or any other change of
the file regenerates everything. Cases are cached in ``docs/data/`` (one CSV per study, the
envelope cases format) keyed by what the transient depends on: a rerun with an unchanged
model only re-judges the cached deflections with the current strike geometry; a changed
model reruns the cases that changed. Figures go to ``docs/figures/study_*.png``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from blade_strike_ros.analysis.cases import CaseResult, EnvelopeCase
from blade_strike_ros.analysis.envelope import Envelope, strike_deflection_interval
from blade_strike_ros.analysis.studies import (
    LEAD_LAG_DAMPER_N_M_S_RAD,
    CasesNotCached,
    StudyOptions,
    StudyResult,
    baseline_envelope_setup,
    run_study,
    run_study_cases,
)
from blade_strike_ros.errors import ConfigError
from blade_strike_ros.model.rotor_config import load_rotor_config
from blade_strike_ros.model.simulator import BladeStrikeSimulator
from blade_strike_ros.units import KNOT_M_S, METRE_PER_INCH
from blade_strike_ros.validation.strike_fit import fit_markdown, fit_strike_deflection

INCH = METRE_PER_INCH
#: Order of the studies in the report.
REPORT_STUDIES = ("collective-minus-2deg", "lateral-cyclic-plus-2deg", "droop-stop", "flap-damping",
                  "ship-motion", "fidelity")


# ------------------------------------------------------------------------- figures
def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _strike_lines(ax, result: StudyResult) -> None:
    strike = result.conditions.get("strike_tip_deflection_m")
    criterion = result.conditions.get("criterion_m")
    if strike is None:
        return
    ax.axhline(strike / INCH, color="firebrick", lw=1.2, label="strike (blade touches fuselage)")
    if criterion is not None:
        ax.axhline((strike - criterion) / INCH, color="firebrick", lw=1.0, ls="--", label="strike - 8 in criterion")


def plot_study(result: StudyResult, path: Path) -> Path:
    """Write the figure of a study (polar envelopes, or deflection charts) to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if result.envelopes:
        from blade_strike_ros.plots.envelope_plot import plot_envelope

        change = result.summary["capability_change_fraction"]
        title = (f"{result.description}\nsafe area {100 * result.summary['safe_area_fraction_variant']:.1f} % vs "
                 f"{100 * result.summary['safe_area_fraction_baseline']:.1f} % baseline "
                 f"({100 * change:+.1f} %)" if change is not None else result.description)
        return plot_envelope(result.envelopes["variant"], path, label=result.name,
                             compare=result.envelopes["baseline"], compare_label="baseline", title=title)
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.0, 4.4))
    rows = result.rows
    if result.name == "droop-stop":
        for kind, marker in (("run-up", "o"), ("run-down", "s")):
            sub = sorted((r for r in rows if r["profile"] == kind), key=lambda r: r["droop_stop_deg"])
            ax.plot([r["droop_stop_deg"] for r in sub], [r["max_downward_tip_deflection_in"] for r in sub],
                    marker=marker, label=kind)
        ax.set_xlabel("droop-stop angle [deg]")
    elif result.name == "flap-damping":
        for stop in sorted({r["flap_stop_deg"] for r in rows}):
            sub = sorted((r for r in rows if r["flap_stop_deg"] == stop), key=lambda r: r["damper_x_lead_lag"])
            ax.plot([r["damper_x_lead_lag"] for r in sub], [r["max_downward_tip_deflection_in"] for r in sub],
                    marker="o", label=f"flap stop {stop:g} deg")
        ax.set_xlabel(f"flap damper / lead-lag damper ({LEAD_LAG_DAMPER_N_M_S_RAD:,.0f} N m s/rad)")
    elif result.name == "ship-motion":
        combos = sorted({(r["roll_period_s"], r["roll_amplitude_deg"]) for r in rows if r["roll_case"]})
        width = 0.8 / max(1, len(combos))
        for k, (period, amp) in enumerate(combos):
            sub = sorted((r for r in rows if r["roll_case"] and r["roll_period_s"] == period
                          and r["roll_amplitude_deg"] == amp), key=lambda r: r["roll_case"])
            ax.bar(np.array([r["roll_case"] for r in sub]) - 0.4 + (k + 0.5) * width,
                   [r["max_downward_tip_deflection_in"] for r in sub], width, label=f"T = {period:g} s, {amp:g} deg")
        ax.axhline(result.summary["no_roll_m"] / INCH, color="k", lw=1.0, ls=":", label="no roll")
        ax.set_xticks([1, 2, 3, 4])
        ax.set_xticklabels(["1: 0, to stbd", "2: max stbd", "3: 0, to port", "4: max port"])
        ax.set_xlabel("ship-roll start case")
    elif result.name == "fidelity":
        models = [("flap", "quasi-steady-nonlinear"), ("flap", "leishman-beddoes"),
                  ("flap-torsion", "quasi-steady-nonlinear"), ("flap-torsion", "leishman-beddoes")]
        speeds = sorted({r["wod_speed_kn"] for r in rows})
        width = 0.8 / len(models)
        for k, (structure, aero) in enumerate(models):
            sub = sorted((r for r in rows if r["structure"] == structure and r["aero"] == aero),
                         key=lambda r: r["wod_speed_kn"])
            ax.bar(np.arange(len(speeds)) - 0.4 + (k + 0.5) * width, [r["max_downward_tip_deflection_in"] for r in sub],
                   width, label=f"{structure}, {'QS' if aero.startswith('quasi') else 'L-B'}")
        ax.set_xticks(range(len(speeds)))
        ax.set_xticklabels([f"{v:g} kn" for v in speeds])
        ax.set_xlabel("WOD speed (linear gust from 90 deg)")
    _strike_lines(ax, result)
    ax.set_ylabel("max downward tip deflection [in]")
    ax.set_title(result.description, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# ------------------------------------------------------------------------ sections
def _fmt(x: Any, digits: int = 2) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return f"{x:.{digits}f}"


def _boundary_row(env: Envelope) -> list[str]:
    return [f"{v / KNOT_M_S:.0f}" if math.isfinite(v) else "<10" for v in env.max_safe_speeds_m_s()]


def calibration_section(options: StudyOptions, baseline: Envelope, figures: Path) -> str:
    """The strike-geometry calibration against the paper's Fig. 7 and the baseline envelope."""
    strike = options.rotor.strike.strike_tip_deflection_m
    criterion = baseline.criterion_m
    dirs = np.radians([45.0, 60.0, 75.0])
    low, high = strike_deflection_interval(baseline.cases, dirs, 40 * KNOT_M_S, 45 * KNOT_M_S, criterion)
    outliers = _non_monotone(baseline)
    # the same cases with more modes: is the jump physical or a discretisation effect?
    setup = baseline_envelope_setup(options)
    more = dataclasses.replace(setup, settings=dataclasses.replace(setup.settings,
                                                                     n_modes=min(40, setup.settings.n_modes + 4)))
    in_sector = [o for o in outliers if 45.0 <= o[1] <= 75.0]
    try:
        checked_by_key = dict(zip(((o[0], o[1]) for o in in_sector), run_study_cases(
            [EnvelopeCase(more, o[0] * KNOT_M_S, math.radians(o[1])) for o in in_sector],
            options, "study_outlier_check.csv")))
    except CasesNotCached:
        checked_by_key = {}
    clean = [c for c in baseline.cases if (round(c.speed_m_s / KNOT_M_S), round(math.degrees(c.direction_rad)))
             not in {(o[0], o[1]) for o in outliers}]
    c_low, c_high = strike_deflection_interval(clean, dirs, 40 * KNOT_M_S, 45 * KNOT_M_S, criterion)
    plot_path = figures / "study_baseline_envelope.png"
    from blade_strike_ros.plots.envelope_plot import plot_envelope

    plot_envelope(baseline, plot_path, label="baseline",
                  title=f"Baseline engage envelope, uniform gust 15 deg (safe area "
                        f"{100 * baseline.safe_area_fraction():.1f} %)")
    limits = baseline.max_safe_speeds_m_s() / KNOT_M_S
    deg = np.degrees(baseline.grid.directions_rad)

    def lim(a: float, b: float) -> str:
        sel = [f"{x:.0f}" if math.isfinite(x) else "<10" for d, x in zip(deg, limits) if a <= d <= b]
        return ", ".join(sel)

    lines = [
        "## Strike geometry calibration and the baseline envelope (Fig. 7)",
        "",
        "The fuselage geometry is not published; the rotor file's `strike.strike_tip_deflection_m` turns the",
        "maximum downward tip deflection into the clearance (clearance = strike deflection - deflection; safe",
        "when above the 8-in criterion). It does not change the transients, so one sweep of the baseline",
        "(standard controls, uniform gust alpha_w = 15 deg, run-up, 11 speeds x 24 directions, default settings)",
        "calibrates it: the paper's Fig. 7 is safe up to 40 kn for WOD 45-75 deg (and so unsafe at 45 kn).",
        "Cases: `docs/data/baseline_envelope.csv`.",
        "",
        f"- All cases: 45-75 deg safe to 40 kn and unsafe at 45 kn needs a strike deflection in "
        f"({low:.3f}, {high:.3f}] m: " + ("possible." if low < high else "**impossible**, because of the non-monotone "
                                            "cases below."),
    ]
    if outliers:
        lines += [
            f"- Without the non-monotone cases: ({c_low:.3f}, {c_high:.3f}] m.",
            f"- Rotor file now: strike deflection **{strike:.3f} m** " + (
                "(inside the interval without the non-monotone cases)." if c_low < strike <= c_high else
                "(**outside** the calibrated interval: update `config/h46_paper.yaml` and `config/h46.yaml`)."),
            "",
            "Non-monotone cases (deflection more than 0.3 m above both speed neighbours in the same direction;",
            "presumably a different droop-stop contact sequence, the blade hitting the stop hard as in paper Fig. 5b):",
            "",
            f"| WOD speed [kn] | WOD dir [deg] | deflection [m] | neighbours [m] | with {more.settings.n_modes} modes [m] |",
            "|---|---|---|---|---|",
        ]
    else:
        lines += [
            f"- Rotor file now: strike deflection **{strike:.3f} m** " + (
                "(inside the interval)." if low < strike <= high else
                "(**outside** the calibrated interval: update `config/h46_paper.yaml` and `config/h46.yaml`)."),
            "- No isolated jumps: no case stands more than 0.3 m above both of its speed neighbours in the "
            "same direction.",
        ]
    for v, d, x, a, b in outliers:
        again = checked_by_key.get((v, d))
        lines.append(f"| {v:.0f} | {d:.0f} | {x:.2f} | {a:.2f}, {_fmt(b)} | "
                     f"{_fmt(again.max_downward_tip_deflection_m) if again else 'not checked'} |")
    if in_sector and checked_by_key:
        gone = sum(1 for o in in_sector if checked_by_key[(o[0], o[1])].max_downward_tip_deflection_m < o[2] - 0.3)
        if gone == len(in_sector):
            verdict = ("all disappear: they are bifurcations of the droop-stop contact sequence, sensitive to "
                       "the modal discretisation, not a robust property of the blade.")
        elif gone:
            verdict = (f"{gone} disappear (sensitive to the modal discretisation); "
                       f"{len(in_sector) - gone} persist with more modes.")
        else:
            verdict = "none disappears: they are not an artefact of the modal discretisation."
        lines += ["", f"Rerun with {more.settings.n_modes} instead of {setup.settings.n_modes} modes (the cases in the "
                  f"calibration sector 45-75 deg), of {len(in_sector)} jumps {verdict}"]
    lines += [""] + _strike_fit_lines(baseline, strike)
    lines += [
        f"Baseline with the rotor file's strike deflection: safe-area fraction {100 * baseline.safe_area_fraction():.1f} %.",
        "Highest safe speed (every lower speed safe too) per direction:",
        "",
        "| WOD dir [deg] | " + " | ".join(f"{d:.0f}" for d in deg) + " |",
        "|---|" + "---|" * len(deg),
        "| max safe [kn] | " + " | ".join(_boundary_row(baseline)) + " |",
        "",
        "| paper (Fig. 7) | ours |",
        "|---|---|",
        f"| 45-75 deg: safe up to 40 kn | {lim(45, 75)} kn |",
        f"| starboard winds: mostly 35 kn | 90-150 deg: {lim(90, 150)} kn |",
        f"| port winds: 30 kn | 210-330 deg: {lim(210, 330)} kn |",
        "",
        "The representative H-46 blade (mass, stiffness, Omega_DS, run-up profile are our assumptions, see",
        f"`config/h46.yaml`) {_port_vs_starboard(baseline)}; the table above compares the limits sector by sector.",
        "",
        f"![baseline envelope](figures/{plot_path.name})",
        "",
    ]
    from blade_strike_ros.validation.rotation_sense import other_sense, rotation_sense_lines

    sense = options.rotor.rotation
    other_file = Path(f"config/h46_{other_sense(sense)}.yaml")  # the mirrored sense's own file, if any
    other_strike = None
    if other_file.exists():
        other_rotor = load_rotor_config(other_file)
        if other_rotor.rotation != sense:
            other_strike = other_rotor.strike.strike_tip_deflection_m
    lines += rotation_sense_lines(baseline, strike, sense, other_strike)
    return "\n".join(lines)


def _strike_fit_lines(baseline: Envelope, strike_m: float) -> list[str]:
    """The rule that picks the rotor files' strike deflection inside the interval, and its runs."""
    try:
        fit = fit_strike_deflection(baseline)
    except ConfigError as exc:
        return [f"- Strike deflection not fitted against all of Fig. 7 on this grid: {exc}.", ""]
    return [
        "Inside that interval the 45-75 deg statement holds for every value; the rotor files take the one that",
        "reproduces the rest of Fig. 7 best (session 11; before, the middle of the interval). Every value in a",
        "run below gives the same envelope (the runs end where a case's deflection + criterion lies):",
        "`python -m blade_strike_ros.validation.strike_fit --config config/h46_paper.yaml` prints it as JSON.",
        "",
        *fit_markdown(fit, strike_m, "paper configuration"),
    ]


def _port_vs_starboard(env: Envelope) -> str:
    """How the mean maximum downward deflection of port winds (210-330 deg) compares with that of
    starboard winds (90-150 deg) over the baseline grid, worded from the numbers.
    """
    def mean_in(lo: float, hi: float) -> float:
        values = [c.max_downward_tip_deflection_m for c in env.cases
                  if lo <= math.degrees(c.direction_rad) % 360.0 <= hi and math.isfinite(c.max_downward_tip_deflection_m)]
        return float(np.mean(values)) if values else math.nan
    port, starboard = mean_in(210.0, 330.0), mean_in(90.0, 150.0)
    if not (math.isfinite(port) and math.isfinite(starboard)):
        return "has no cases in one of the port (210-330 deg) or starboard (90-150 deg) sectors"
    where = f"(mean {port:.2f} m for port, {starboard:.2f} m for starboard winds)"
    if port > starboard:
        return f"deflects more for port than for starboard winds {where}, as the paper's does"
    return f"does not deflect more for port than for starboard winds {where}, unlike the paper's"


def _non_monotone(env: Envelope, jump_m: float = 0.3) -> list[tuple[float, float, float, float, float]]:
    """Cases whose deflection exceeds both speed neighbours' (same direction) by ``jump_m``."""
    speeds = np.asarray(env.grid.speeds_m_s)
    found: list[tuple[float, float, float, float, float]] = []
    by_key: dict[tuple[int, int], CaseResult] = {}
    for c in env.cases:
        ij = env.grid.index(c.speed_m_s, c.direction_rad)
        if ij is not None:
            by_key[ij] = c
    for (i, j), c in sorted(by_key.items()):
        x = c.max_downward_tip_deflection_m
        nb = [by_key.get((k, j)) for k in (i - 1, i + 1)]
        vals = [n.max_downward_tip_deflection_m for n in nb if n is not None]
        if len(vals) == 2 and x > max(vals) + jump_m:
            found.append((float(speeds[i] / KNOT_M_S), math.degrees(env.grid.directions_rad[j]) % 360, x, vals[0], vals[1]))
        elif len(vals) == 1 and i == len(speeds) - 1 and x > vals[0] + 2 * jump_m:
            found.append((float(speeds[i] / KNOT_M_S), math.degrees(env.grid.directions_rad[j]) % 360, x, vals[0],
                          float("nan")))
    return found


def envelope_section(result: StudyResult, figure: str) -> str:
    """A control-input study: safe-area change and the boundary change per direction."""
    s = result.summary
    change = s["capability_change_fraction"]
    paper = s["paper_capability_change_fraction"]
    bnd = s["boundary"]
    diff = change - paper if change is not None else None
    lines = [
        f"## {result.description}",
        "",
        f"Paper: {result.paper}.",
        "",
        "| | paper | ours |",
        "|---|---|---|",
        f"| safe-area change | {100 * paper:+.1f} % | {_fmt(100 * change if change is not None else None, 1)} % |",
        f"| safe-area fraction, baseline -> variant | - | {100 * s['safe_area_fraction_baseline']:.1f} % -> "
        f"{100 * s['safe_area_fraction_variant']:.1f} % |",
        "",
        "Highest safe speed per direction [kn]:",
        "",
        "| WOD dir [deg] | " + " | ".join(f"{b['wod_dir_deg']:.0f}" for b in bnd) + " |",
        "|---|" + "---|" * len(bnd),
        "| baseline | " + " | ".join(_boundary_row(result.envelopes["baseline"])) + " |",
        "| variant | " + " | ".join(_boundary_row(result.envelopes["variant"])) + " |",
        "| change | " + " | ".join(f"{b['change_kn']:+.0f}" for b in bnd) + " |",
        "",
    ]
    if diff is not None:
        lines.append(f"Difference from the paper: {100 * diff:+.1f} percentage points of relative change.")
    lines += ["", f"![{result.name}](figures/{figure})", ""]
    return "\n".join(lines)


def droop_section(result: StudyResult, figure: str) -> str:
    """Markdown of the droop-stop angle study, with its figure."""
    rows = result.rows
    angles = sorted({r["droop_stop_deg"] for r in rows})
    table = {(r["profile"], r["droop_stop_deg"]): r for r in rows}
    lines = [f"## {result.description}", "", f"Conditions: {result.conditions['choice']} (40 kn from 90 deg, "
             "kappa_vert = 25 %).", "", f"Paper: {result.paper}.", "",
             "| droop stop [deg] | " + " | ".join(f"{a:g}" for a in angles) + " |",
             "|---|" + "---|" * len(angles)]
    for kind in ("run-up", "run-down"):
        lines.append(f"| {kind}: max down [in] | " + " | ".join(
            f"{table[(kind, a)]['max_downward_tip_deflection_in']:.1f}" for a in angles) + " |")
    for kind in ("run-up", "run-down"):
        s = result.summary[kind]
        lines.append("")
        lines.append(f"- {kind}: {s['deflection_at_lowest_angle_m'] / INCH:.1f} in at the lowest angle, "
                     f"{s['deflection_at_highest_angle_m'] / INCH:.1f} in at 0 deg, range {s['range_m'] / INCH:.1f} in; "
                     f"{'decreasing' if s['monotone_decreasing_with_angle'] else 'not monotone'} with the angle.")
    lines += ["", f"![{result.name}](figures/{figure})", ""]
    return "\n".join(lines)


def flap_section(result: StudyResult, figure: str) -> str:
    """Markdown of the flap-stop and flap-damper study, with its figure."""
    rows = result.rows
    stops = sorted({r["flap_stop_deg"] for r in rows})
    mults = sorted({r["damper_x_lead_lag"] for r in rows})
    table = {(r["flap_stop_deg"], r["damper_x_lead_lag"]): r for r in rows}
    lines = [f"## {result.description}", "", "Run-up, linear gust 55 kn from 90 deg, kappa_vert = 25 %; damper "
             f"1 x = {LEAD_LAG_DAMPER_N_M_S_RAD:,.0f} N m s/rad (5 x = 17,500 ft-lb/(rad/s)).", "",
             f"Paper: {result.paper}.", "", "Maximum downward tip deflection [in] (S: strike):", "",
             "| flap stop [deg] \\ damper | " + " | ".join(f"{m:g} x" for m in mults) + " |",
             "|---|" + "---|" * len(mults)]
    for stop in stops:
        cells = []
        for m in mults:
            r = table[(stop, m)]
            cells.append(f"{r['max_downward_tip_deflection_in']:.1f}" + (" S" if r["strike"] else ""))
        lines.append(f"| {stop:g} | " + " | ".join(cells) + " |")
    lines += ["", "| | paper | ours |", "|---|---|---|"]
    per = {p["flap_stop_deg"]: p for p in result.summary["per_flap_stop"]}
    undamped_strikes = sum(1 for s in stops if table[(s, 0.0)]["strike"]) if 0.0 in mults else None
    if undamped_strikes is not None:
        lines.append(f"| strike without damper | every flap stop | {undamped_strikes} of {len(stops)} flap stops |")
    if 1.5 in per and "strongest_reduction_in" in per[1.5]:
        lines.append(f"| 1.5 deg, strongest damper | 5.8 in less | {per[1.5]['strongest_reduction_in']:.1f} in less |")
    if 10.0 in per and 4.0 in mults and "reduction_fraction_by_multiple" in per[10.0]:
        red = per[10.0]["reduction_fraction_by_multiple"].get("4.0")
        lines.append(f"| 10 deg, 4 x | about 40 % less, no strike | {_fmt(100 * red if red is not None else None, 0)} % "
                     f"less, {'strike' if table[(10.0, 4.0)]['strike'] else 'no strike'} |")
    best = ", ".join(f"{p['flap_stop_deg']:g} deg: {p['best_damper_x']:g} x" for p in result.summary["per_flap_stop"])
    lines.append(f"| best damper per flap stop | about 4 x (more is worse) | {best} |")
    lines += ["", f"![{result.name}](figures/{figure})", ""]
    return "\n".join(lines)


def ship_section(result: StudyResult, figure: str) -> str:
    """Markdown of the ship-roll study, with its figure."""
    rows = [r for r in result.rows if r["roll_case"]]
    combos = sorted({(r["roll_period_s"], r["roll_amplitude_deg"]) for r in rows})
    table = {(r["roll_case"], r["roll_period_s"], r["roll_amplitude_deg"]): r for r in rows}
    c = result.conditions
    lines = [f"## {result.description}", "",
             f"Run-up, {c['choice']} (40 kn from 90 deg, kappa_vert = 25 %), hub {c['hub_height_m']:g} m above the "
             f"roll axis (our choice, eq. 9). Start cases: {c['start_cases']}.", "", f"Paper: {result.paper}.", "",
             f"Without roll: {result.summary['no_roll_m'] / INCH:.1f} in. Maximum downward tip deflection [in]:", "",
             "| case | " + " | ".join(f"T {p:g} s, {a:g} deg" for p, a in combos) + " | spread | amplitude effect | "
             "period effect |", "|---|" + "---|" * (len(combos) + 3)]
    per = {p["roll_case"]: p for p in result.summary["per_case"]}
    for case in sorted(per):
        lines.append(f"| {case} | " + " | ".join(
            f"{table[(case, p, a)]['max_downward_tip_deflection_in']:.1f}" for p, a in combos)
            + f" | {per[case]['spread_m'] / INCH:.1f} | {per[case]['amplitude_effect_m'] / INCH:+.1f} | "
              f"{per[case]['period_effect_m'] / INCH:+.1f} |")
    lines += ["", "(amplitude effect: mean at 10 deg minus mean at 5 deg; period effect: mean at 9 s minus mean "
              "at 3 s.)", "", f"![{result.name}](figures/{figure})", ""]
    return "\n".join(lines)


def ship_sensitivity_section(result: StudyResult) -> str:
    """The ship-motion study again with the hub on the roll axis (no roll-rate velocity, eq. 9)."""
    per = {p["roll_case"]: p for p in result.summary["per_case"]}
    lines = ["### Sensitivity: hub on the roll axis (h = 0: disk tilt only, no roll-rate velocity)", "",
             f"Without roll: {result.summary['no_roll_m'] / INCH:.1f} in.", "",
             "| case | spread [in] | amplitude effect [in] | period effect [in] |", "|---|---|---|---|"]
    for case in sorted(per):
        p = per[case]
        lines.append(f"| {case} | {p['spread_m'] / INCH:.1f} | {p['amplitude_effect_m'] / INCH:+.1f} | "
                     f"{p['period_effect_m'] / INCH:+.1f} |")
    lines.append("")
    return "\n".join(lines)


#: The paper's Fig. 13 statements, per start case: (amplitude-sensitive, period-sensitive).
FIG13_PATTERN: dict[int, tuple[bool, bool]] = {1: (False, False), 2: (True, False), 3: (False, False),
                                               4: (True, False)}
#: An effect counts as "sensitive" from this size on [m]: 1 in, about the reading accuracy of
#: the paper's Fig. 13 (it states no threshold).
FIG13_THRESHOLD_M = INCH


def fig13_pattern(result: StudyResult) -> tuple[int, int]:
    """How many of the paper's 8 Fig. 13 statements one reading of the roll reproduces.

    Returns ``(matches, statements)``: an amplitude or period effect of a start case is
    "sensitive" when its magnitude is at least :data:`FIG13_THRESHOLD_M`; each is compared
    with :data:`FIG13_PATTERN`.
    """
    per = {p["roll_case"]: p for p in result.summary["per_case"]}
    matches = statements = 0
    for case, (amp_sensitive, period_sensitive) in FIG13_PATTERN.items():
        if case not in per:
            continue
        for effect, expected in ((per[case]["amplitude_effect_m"], amp_sensitive),
                                 (per[case]["period_effect_m"], period_sensitive)):
            statements += 1
            matches += int((abs(effect) >= FIG13_THRESHOLD_M) == expected)
    return matches, statements


def fig13_readings(options: StudyOptions, sinusoid: StudyResult | None = None,
                   on_axis: StudyResult | None = None) -> dict[str, StudyResult]:
    """The ship-motion study (Fig. 13) under each reading of the roll, by label.

    The sinusoid of eqs. 8-9 (hub at the study's height, and on the roll axis) and the roll
    held at its start value (``ShipRoll.hold``: angle and rate, or angle with rate 0). Results
    already run may be passed in; the rest run (or come from ``options.cache_dir``).
    """
    from blade_strike_ros.analysis.studies import ship_motion_study

    sinusoid = sinusoid or ship_motion_study(options, roll_hold="none")
    on_axis = on_axis or ship_motion_study(options, hub_height_m=0.0, roll_hold="none")
    readings = {f"sinusoid, hub {sinusoid.conditions['hub_height_m']:g} m": sinusoid,
                "sinusoid, hub on the roll axis": on_axis}
    for hold, label in (("start-state", "held at start: angle and rate"),
                        ("start-angle", "held at start: angle, rate 0")):
        readings[label] = ship_motion_study(options, roll_hold=hold)
    return readings


def fig13_verdict(readings: dict[str, StudyResult]) -> str:
    """One paragraph: which reading reproduces how many of the paper's 8 Fig. 13 statements."""
    scores = {label: fig13_pattern(r)[0] for label, r in readings.items()}
    best = max(scores.values())
    winners = [label for label, m in scores.items() if m == best]
    sinusoid = max((m for label, m in scores.items() if label.startswith("sinusoid")), default=0)
    held = max((m for label, m in scores.items() if label.startswith("held")), default=0)
    if held > sinusoid:
        verdict = (f"The sinusoid, as the text describes the roll, reproduces at most {sinusoid} of 8; the paper's "
                   "Fig. 13 pattern is what a roll state held at its start value during the engagement gives.")
    elif sinusoid > held:
        verdict = f"The sinusoid reproduces the pattern better than a held roll (at most {held} of 8)."
    else:
        verdict = "Neither reading reproduces the pattern better than the other."
    return (f"Best reproduced by: {', '.join(winners)} ({best} of 8). {verdict} Which one the paper computed "
            "cannot be told from its text (its sentence 'the ship motion is fixed so that as the blade started "
            "... the ship would be at a specific point in its roll motion' reads either way); the shipped model "
            "follows eqs. 8-9 (the sinusoid).")


def roll_readings_section(readings: dict[str, StudyResult]) -> str:
    """Fig. 13 under each reading of the roll (:func:`fig13_readings`), scored against the paper."""
    lines = ["### Two readings of Fig. 13: the roll as a sinusoid, or held at its start value", "",
             "The paper's text has the ship roll as the sinusoid of eqs. 8-9 during the engagement. A roll held "
             "at its start value would explain its Fig. 13 pattern: start cases 1 and 3 (through zero) then keep "
             "no tilt, and no case can feel the period except through a held roll rate. Both readings are run "
             "here (`ShipRoll.hold`, `blade-strike study ship-motion --roll-hold`). Effects [in] (amplitude "
             f"effect / period effect); an effect counts as sensitive from {FIG13_THRESHOLD_M / INCH:g} in "
             "(about the reading accuracy of Fig. 13).", "",
             "| reading | case 1 | case 2 | case 3 | case 4 | statements reproduced |", "|---|---|---|---|---|---|",
             "| paper | insensitive | amplitude | insensitive | amplitude | 8 of 8 |"]
    for label, result in readings.items():
        per = {p["roll_case"]: p for p in result.summary["per_case"]}
        matches, statements = fig13_pattern(result)
        lines.append(f"| {label} | " + " | ".join(
            f"{per[k]['amplitude_effect_m'] / INCH:+.1f} / {per[k]['period_effect_m'] / INCH:+.1f}" for k in sorted(per))
            + f" | {matches} of {statements} |")
    lines += ["", fig13_verdict(readings), ""]
    return "\n".join(lines)


def fidelity_section(result: StudyResult, figure: str) -> str:
    """Markdown of the model-fidelity study, with its figure."""
    rows = result.rows
    models = [("flap", "quasi-steady-nonlinear"), ("flap", "leishman-beddoes"),
              ("flap-torsion", "quasi-steady-nonlinear"), ("flap-torsion", "leishman-beddoes")]
    table = {(r["wod_speed_kn"], r["structure"], r["aero"]): r for r in rows}
    speeds = sorted({r["wod_speed_kn"] for r in rows})
    lines = [f"## {result.description}", "", "Run-up, linear gust from 90 deg, kappa_vert = 25 %; quasi-steady = "
             "nonlinear quasi-steady (Kirchhoff separation), as the paper's.", "", f"Paper: {result.paper}.", "",
             "| WOD [kn] | " + " | ".join(f"{s}, {'QS' if a.startswith('quasi') else 'L-B'} [in]" for s, a in models)
             + " | aero diff | structure diff |", "|---|" + "---|" * (len(models) + 2)]
    per = {p["wod_speed_kn"]: p for p in result.summary["per_speed"]}
    for v in speeds:
        p = per[v]
        lines.append(f"| {v:g} | " + " | ".join(f"{table[(v, s, a)]['max_downward_tip_deflection_in']:.1f}"
                                                for s, a in models)
                     + f" | {p['aero_difference_m'] / INCH:.1f} in "
                       f"({_fmt(100 * (p['aero_difference_fraction'] or 0), 1)} %)"
                       f" | {p['structure_difference_m'] / INCH:.1f} in "
                       f"({_fmt(100 * (p['structure_difference_fraction'] or 0), 1)} %) |")
    lines += ["", f"![{result.name}](figures/{figure})", ""]
    return "\n".join(lines)


SECTIONS = {"droop-stop": droop_section, "flap-damping": flap_section, "ship-motion": ship_section,
            "fidelity": fidelity_section}


# --------------------------------------------------------------------------- report
HEADER = """# Parametric studies (Keller & Smith 1999, Figs. 6-13)

Generated by `make validate` (`python -m blade_strike_ros.validation.studies_report`) on {date}
from `{config}`; do not edit by hand. Each study is also a command, `blade-strike study NAME
--json --plot PNG` (names: {names}). The H-46 blade data are representative, not the paper's
(its property tables, rotor-speed histories and fuselage geometry are not public; see
`config/h46.yaml`), so our numbers are compared with the paper's statements and trends;
differences are quantified in each section and discussed at the end.

Model: {settings}. Strike deflection {strike:.3f} m, criterion {criterion:.4f} m (8 in).

"""


def write_studies_report(out: Path, *, config: str | Path = "config/h46_paper.yaml", workers: int | None = None,
                         options: StudyOptions | None = None, discussion: str | None = None) -> None:
    """Run (or re-judge from the cache) every study and write ``out`` and its figures.

    Parameters
    ----------
    out
        The Markdown file (``docs/studies.md``); figures go to ``out.parent / "figures"``
        (``study_*.png``) and the case caches to ``out.parent / "data"``.
    config
        Rotor file (ignored when ``options`` is given).
    workers
        Local processes (default: one per core).
    options
        Full study options (tests: coarse settings, short profiles, small grids).
    discussion
        Closing discussion text (default: :data:`DISCUSSION`).
    """
    start = time.perf_counter()
    out = Path(out)
    figures = out.parent / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    if options is None:
        options = StudyOptions(rotor=load_rotor_config(config), workers=workers, cache_dir=out.parent / "data")
    results: dict[str, StudyResult] = {}
    missing: dict[str, str] = {}
    for name in REPORT_STUDIES:  # runs what the cache lacks (unless options.cached_only)
        try:
            results[name] = run_study(name, options)
        except CasesNotCached as exc:
            missing[name] = str(exc)
    # sensitivity: the roll-rate term of eq. 9 off (hub on the roll axis), only the disk tilt left
    from blade_strike_ros.analysis.studies import ship_motion_study

    try:
        ship_h0: StudyResult | None = ship_motion_study(options, hub_height_m=0.0)
    except CasesNotCached:
        ship_h0 = None
    baseline = next(r.envelopes["baseline"] for r in results.values() if r.envelopes)
    s = options.settings
    parts = [HEADER.format(
        date=time.strftime("%Y-%m-%d"), config=config, names=", ".join(REPORT_STUDIES),
        settings=f"{s.method}, {s.n_modes} modes, dt {BladeStrikeSimulator(options.rotor, s).dt_s:g} s"
                 f"{' (automatic)' if s.dt_s is None else ''}, {s.aero_stations} aero stations, "
                 f"aero {s.aero_model} unless the study varies it",
        strike=options.rotor.strike.strike_tip_deflection_m, criterion=baseline.criterion_m)]
    try:
        in_file = load_rotor_config(config).strike.strike_tip_deflection_m
    except (OSError, ValueError):
        in_file = None
    if in_file is not None and abs(in_file - options.rotor.strike.strike_tip_deflection_m) > 1e-9:
        parts.append(f"**Strike deflection overridden** to {options.rotor.strike.strike_tip_deflection_m:.3f} m "
                     f"(the calibrated value below); `{config}` still says {in_file:.3f} m.\n")
    parts.append(summary_table(results))
    parts.append(calibration_section(options, baseline, figures))
    for name in REPORT_STUDIES:
        if name in missing:
            parts.append(f"## {name}\n\nNot computed yet ({missing[name]}); `make validate` runs the rest.\n")
            continue
        figure = f"study_{name}.png"
        plot_study(results[name], figures / figure)
        section = envelope_section if results[name].envelopes else SECTIONS[name]
        parts.append(section(results[name], figure))
        if name == "ship-motion" and ship_h0 is not None:
            parts.append(ship_sensitivity_section(ship_h0))
            try:
                parts.append(roll_readings_section(fig13_readings(options, results[name], ship_h0)))
            except CasesNotCached as exc:
                parts.append(f"### Two readings of Fig. 13\n\nNot computed yet ({exc}).\n")
    calibration = out.parent / "data" / "calibration.json"  # written by validation.calibration
    if calibration.exists() and discussion is None:
        from blade_strike_ros.validation.calibration import calibration_markdown

        parts.append(calibration_markdown(json.loads(calibration.read_text())))
        calibration_cw = out.parent / "data" / "cw" / "calibration.json"  # reading A (cw, our convention)
        if calibration_cw.exists() and options.rotor.rotation == "ccw":
            from blade_strike_ros.validation.calibration import sense_comparison_markdown

            parts.append(sense_comparison_markdown(json.loads(calibration.read_text()),
                                                   json.loads(calibration_cw.read_text())))
            parts.append(reading_a_skill_lines(out.parent / "data" / "cw" / "skill.md"))
    parts.append(discussion if discussion is not None else discussion_section(results, ship_h0, options))
    parts.append(f"\n_Report generated in {time.perf_counter() - start:.0f} s._\n")
    out.write_text("\n".join(parts))


def reading_a_skill_lines(path: Path) -> str:
    """The 'Where it stands' bullets of reading A's archived skill report (``docs/data/cw/skill.md``)."""
    if not path.exists():
        return ""
    text = path.read_text()
    head = "## Where it stands"
    if head not in text:
        return ""
    body = text.split(head, 1)[1].split("\n## ", 1)[0]
    bullets = [line for line in body.splitlines() if line.startswith("- ")][:3]
    return "\n".join(["Reading A's advisor skill (archived report `docs/data/cw/skill.md`, with the advisor "
                      "of its time: 6 independent members sharing one random draw across the cases, "
                      "fixed in session 7; not re-scored since, `docs/skill.md` has the shipped advisor's):",
                      "", *bullets, ""])


def summary_table(results: dict[str, StudyResult]) -> str:
    """One line per study: what the paper states and what we get."""
    lines = ["## Summary", "", "| study | paper | ours |", "|---|---|---|"]
    for name in ("collective-minus-2deg", "lateral-cyclic-plus-2deg"):
        if name not in results:
            lines.append(f"| {name} | - | not computed yet |")
            continue
        s = results[name].summary
        ch = s["capability_change_fraction"]
        lines.append(f"| {name} | {100 * s['paper_capability_change_fraction']:+.1f} % safe region | "
                     f"{_fmt(100 * ch if ch is not None else None, 1)} % |")
    d = results["droop-stop"].summary
    lines.append("| droop-stop | run-up: deflection decreases as the angle rises; run-down: not at 0 deg | "
                 f"run-up {d['run-up']['deflection_at_lowest_angle_m'] / INCH:.1f} -> "
                 f"{d['run-up']['deflection_at_highest_angle_m'] / INCH:.1f} in "
                 f"({'monotone' if d['run-up']['monotone_decreasing_with_angle'] else 'not monotone'}); run-down "
                 f"{d['run-down']['deflection_at_lowest_angle_m'] / INCH:.1f} -> "
                 f"{d['run-down']['deflection_at_highest_angle_m'] / INCH:.1f} in |")
    per = {p["flap_stop_deg"]: p for p in results["flap-damping"].summary["per_flap_stop"]}
    f15 = per.get(1.5, {}).get("strongest_reduction_in")
    f10 = per.get(10.0, {}).get("reduction_fraction_by_multiple", {}).get("4.0")
    lines.append(f"| flap-damping | 1.5 deg: 5.8 in less at 5 x; 10 deg, 4 x: about 40 % less | "
                 f"1.5 deg: {_fmt(f15, 1)} in less; 10 deg, 4 x: {_fmt(100 * f10 if f10 is not None else None, 0)} % less |")
    sm = {p["roll_case"]: p for p in results["ship-motion"].summary["per_case"]}
    lines.append("| ship-motion | cases 1, 3 insensitive; 2, 4 sensitive to amplitude; period no effect | "
                 + "; ".join(f"case {k}: amplitude {v['amplitude_effect_m'] / INCH:+.1f} in, period "
                             f"{v['period_effect_m'] / INCH:+.1f} in" for k, v in sorted(sm.items())) + " |")
    fi = results["fidelity"].summary["per_speed"]
    lines.append("| fidelity | negligible at 35, 45 kn; aero models differ at 55 kn; torsion not needed | "
                 + "; ".join(f"{p['wod_speed_kn']:g} kn: aero {p['aero_difference_m'] / INCH:.1f} in, torsion "
                             f"{p['structure_difference_m'] / INCH:.1f} in" for p in fi) + " |")
    lines.append("")
    return "\n".join(lines)


def discussion_section(results: dict[str, StudyResult], ship_h0: StudyResult | None, options: StudyOptions) -> str:
    """Where and by how much we differ from the paper, from the results, then the general reasons."""
    strike = options.rotor.strike.strike_tip_deflection_m
    lines = ["## Differences from the paper, by study", ""]
    for name in ("collective-minus-2deg", "lateral-cyclic-plus-2deg"):
        if name not in results:
            continue
        s = results[name].summary
        ch = s["capability_change_fraction"]
        if ch is None:
            continue
        paper = s["paper_capability_change_fraction"]
        lines.append(f"- {name}: {100 * ch:+.1f} % against the paper's {100 * paper:+.1f} % "
                     f"({100 * (ch - paper):+.1f} points). The direction of the change "
                     f"{'agrees' if ch * paper > 0 else 'does not agree'}; the size depends on a few boundary cells "
                     "(each 5-kn cell at 35-45 kn is about 1 % of the area).")
    d = results["droop-stop"].summary
    up_trend = "decreases" if d["run-up"]["monotone_decreasing_with_angle"] else "does not decrease monotonically"
    lines.append(f"- droop-stop: run-up {up_trend} "
                 f"with the angle ({d['run-up']['range_m'] / INCH:.1f} in over -1.25..0 deg), as the paper's. Run-down "
                 f"{'also decreases at 0 deg' if d['run-down']['monotone_decreasing_with_angle'] else 'breaks the trend'}: "
                 "the paper's 0-deg exception (stop never extends) needs the blade to stay below the stop angle at Omega_DS; "
                 "in this gust our blade flaps above 0 deg there, so the stop extends.")
    fd = results["flap-damping"]
    undamped = [r for r in fd.rows if r["damper_x_lead_lag"] == 0.0]
    worst = max(r["max_downward_tip_deflection_m"] for r in undamped)
    lines.append(f"- flap-damping: the trends agree (little help at 1.5 deg, large reductions at wider flap stops, an "
                 f"optimum damper beyond which deflections grow again), but without a damper our worst deflection is "
                 f"{worst:.2f} m against a strike deflection of {strike:.2f} m, so we predict "
                 f"{sum(r['strike'] for r in undamped)} strikes where the paper predicts one at every flap stop: our "
                 "linear-gust deflections at 55 kn are smaller than our uniform-gust ones at the same speed, and the "
                 "strike deflection is calibrated to the uniform-gust envelope.")
    per10 = {p["roll_case"]: p for p in results["ship-motion"].summary["per_case"]}
    per0 = {p["roll_case"]: p for p in ship_h0.summary["per_case"]} if ship_h0 is not None else {}
    lines.append("- ship-motion: the paper finds no period effect; ours, with the hub 10 m above the roll axis, has "
                 "period effects of " + ", ".join(f"{per10[k]['period_effect_m'] / INCH:+.1f}" for k in sorted(per10))
                 + " in (cases 1-4) and, with the hub on the roll axis (disk tilt only), "
                 + ", ".join(f"{per0[k]['period_effect_m'] / INCH:+.1f}" for k in sorted(per0))
                 + " in. A 3-s roll "
                   "of 10 deg moves a 10-m-high hub at up to 3.7 m/s, a large share of a 40-kn (20.6 m/s) wind, so "
                   "the roll-rate term of eq. 9 makes our response period-dependent where the paper's is not; the "
                   "paper's hub height is not stated. The paper's split (cases 2 and 4 sensitive to amplitude, 1 "
                   "and 3 not) is not reproduced by the sinusoid: all four cases respond to amplitude in ours. With "
                   "the roll held at its start value the split and the missing period effect appear (section "
                   "'Two readings of Fig. 13').")
    fi = results["fidelity"]
    odd = []
    for v in sorted({r["wod_speed_kn"] for r in fi.rows}):
        vals = [r["max_downward_tip_deflection_m"] for r in fi.rows if r["wod_speed_kn"] == v]
        med = float(np.median(vals))
        odd += [r for r in fi.rows if r["wod_speed_kn"] == v and r["max_downward_tip_deflection_m"] > med + 0.3]
    clean = [p for p in fi.summary["per_speed"] if all(o["wod_speed_kn"] != p["wod_speed_kn"] for o in odd)]
    if clean:
        text = ("- fidelity: at the speeds without outliers (" + ", ".join(f"{p['wod_speed_kn']:g}" for p in clean)
                + " kn) torsion changes the maximum deflection by at most "
                f"{max(p['structure_difference_m'] for p in clean) / INCH:.1f} in and the aerodynamic model by at most "
                f"{max(p['aero_difference_m'] for p in clean) / INCH:.1f} in (largest at the highest speed in the "
                "paper).")
    else:
        text = "- fidelity: every speed has an outlier."
    if odd:
        text += (" Outliers (deflection far above the other models at the same speed, the droop-stop event of the "
                 "calibration section, sensitive to the discretisation): "
                 + "; ".join(f"{o['wod_speed_kn']:g} kn {o['structure']} {o['aero']}: "
                             f"{o['max_downward_tip_deflection_m']:.2f} m" for o in odd) + ".")
    lines += [text, ""]
    return "\n".join(lines) + "\n" + DISCUSSION


DISCUSSION = """## Why our numbers differ from the paper's

- The H-46 blade is representative (`config/h46.yaml`): mass and stiffness distributions, hinge
  offset, pitch-link stiffness, Omega_DS (60 % of Omega_0) and the rotor-speed profiles are our
  assumptions calibrated to the few published numbers (15.3 in static tip deflection, fan diagram),
  and the fuselage geometry (strike deflection) is calibrated to one statement of Fig. 7. Absolute
  deflections and speed limits therefore differ; the comparisons that carry over are trends and
  relative changes.
- Every study here runs on the paper configuration (`config/h46_paper.yaml`: the rotor in ccw, on the
  paper's own psi_wod axis), the sense in which our model reproduces the paper's analysis best
  (rotation-sense section). The real aft rotor turns cw (Zilliac & Long 1999): the shipped
  `config/h46.yaml` is that rotor with the calibration made here, so its envelope in our direction
  convention (90 deg = starboard) is the one here mirrored (psi_wod -> -psi_wod).
- Envelope boundaries move in 5-kn cells: each cell at 35-45 kn is about 1 % of the polar area, so
  a single direction changing by one cell moves the safe-area percentages by a point or so. Earlier
  versions of this report showed isolated 1-3 m jumps of the deflection; they were a simulator bug
  (a blade lifting off exactly at the stop angle could fall through the droop stop), fixed with a
  regression test; the baseline now has no isolated jumps.
- Lateral cyclic follows the standard convention (Johnson): theta = theta_0 + theta_1c cos psi +
  theta_1s sin psi with psi = 0 aft, theta_1c lateral and theta_1s longitudinal. With it, +2 deg of
  lateral cyclic changes our safe area by less than a percent, while the paper loses 20.7 %, mostly
  for port winds. Our criterion takes the downward deflection at any azimuth (the paper's), and a
  +/-2 deg pitch change fore and aft of the hub raises one side's deflection as much as it lowers the
  other's; the paper's sign convention for "lateral cyclic increase" and its fuselage geometry are
  not published, so this difference is open.
- Safe-area fractions are polar-area weighted (speed annulus x direction width, see
  `blade_strike_ros.analysis.envelope`); the paper does not say how its percentages were computed.
- The wind of the droop-stop and ship-motion studies is our choice (the paper's text does not state
  it): the linear gust of its Figs. 4-5, 40 kn from 90 deg; ship roll needs a hub height (10 m).
"""


def main(argv: list[str] | None = None) -> int:
    """Command-line entry: write the report."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="docs/studies.md")
    parser.add_argument("--config", default="config/h46_paper.yaml",
                        help="rotor file (default: the paper configuration, ccw)")
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--cached-only", action="store_true",
                        help="run nothing; report the studies whose cases are all in docs/data")
    parser.add_argument("--strike-tip-deflection-m", type=float, default=None,
                        help="override the rotor file's strike deflection (before the file is recalibrated)")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    out = Path(args.out)
    rotor = load_rotor_config(args.config)
    if args.strike_tip_deflection_m is not None:
        rotor = rotor.replace(strike=dataclasses.replace(rotor.strike,
                                                         strike_tip_deflection_m=args.strike_tip_deflection_m))
    options = StudyOptions(rotor=rotor, workers=args.workers,
                           cache_dir=out.parent / "data", cached_only=args.cached_only)
    write_studies_report(out, config=args.config, options=options)
    print(f"wrote {args.out} in {time.perf_counter() - start:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
