"""Transient section of the validation report: convergence study and the paper's findings.

Convergence (paper, "Analysis"): the H-46 run-up in a 40-kn linear gust (kappa_vert = 25 %)
from 90 deg, integrated in physical space (the reference) and in modal space with modal
swapping off (eq. 15) and on (eq. 16), for several time steps and numbers of modes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from blade_strike_ros.errors import ConfigError
from blade_strike_ros.model.environment import GustModel, WindOverDeck
from blade_strike_ros.model.profiles import constant_profile, standard_profile
from blade_strike_ros.model.rotor_config import RotorConfig, load_rotor_config
from blade_strike_ros.model.simulator import BladeStrikeSimulator, SimulationResult, SimulationSettings
from blade_strike_ros.units import KNOT_M_S

CONVERGENCE_WIND = WindOverDeck(40 * KNOT_M_S, math.radians(90.0))
LINEAR_GUST = GustModel("linear", kappa_vert=0.25)
UNIFORM_GUST = GustModel("uniform", alpha_w_rad=math.radians(15.0))
MODE_COUNTS = (2, 3, 4, 6, 8, 10, 12, 16)
DEFAULT_MODES = SimulationSettings().n_modes
#: Wind cases where the number of modes matters more than in the study case (envelope edges).
ROBUSTNESS_CASES = (
    ("uniform", 35.0, 75.0), ("uniform", 30.0, 45.0), ("uniform", 45.0, 60.0), ("linear", 55.0, 90.0))
TOLERANCE = 0.02
#: The paper configuration (ccw, issue 13) every transient section runs on.
PAPER_CONFIG = "config/h46_paper.yaml"


@dataclass(frozen=True)
class ConvergenceCase:
    """One run of the convergence study."""

    method: str
    n_modes: int
    dt_s: float


def run_case(rotor: RotorConfig, profile_kind: str, wind: WindOverDeck, settings: SimulationSettings) -> SimulationResult:
    """Run-up from the static state, or run-down from the steady state at Omega_0."""
    sim = BladeStrikeSimulator(rotor, settings)
    profile = standard_profile(profile_kind, rotor.nominal_rotor_speed_rad_s)
    if profile.engaging:
        sim.reset_static()
    else:
        sim.reset_steady(rotor.nominal_rotor_speed_rad_s, wind)
    return sim.run(profile, wind)


def convergence_cases(quick: bool) -> tuple[ConvergenceCase, list[ConvergenceCase]]:
    """The reference and the study cases."""
    reference = ConvergenceCase("physical", 0, 5e-4 if quick else 2e-4)
    cases = [ConvergenceCase("modal-swapping", n, 1e-3) for n in MODE_COUNTS]
    cases += [ConvergenceCase("modal-swapping", DEFAULT_MODES, dt) for dt in (4e-3, 2e-3, 5e-4, 2.5e-4)]
    cases += [ConvergenceCase("modal-hinged", n, 5e-4) for n in (6, 10, 14)]
    cases += [ConvergenceCase("modal-hinged", 10, dt) for dt in (2e-3, 1e-3, 2.5e-4)]
    cases.append(ConvergenceCase("physical", 0, 1e-3 if quick else 5e-4))
    return reference, cases


def converged_statement(cases: list[ConvergenceCase], results: dict, ref_max: float, default_dt_s: float) -> str:
    """The fewest modes and largest step from which modal swapping stays within tolerance.

    "Converged" means every case with at least that many modes (at dt = 1e-3 s) and every
    step up to that size (at the default number of modes) is within :data:`TOLERANCE` of the reference, so a lucky
    single case does not count. ``default_dt_s``: the simulator's automatic step at the default modes.
    """
    def ok(case: ConvergenceCase) -> bool:
        if case not in results:  # refused (unstable step)
            return False
        value = results[case].summary["max_downward_tip_deflection_m"]
        return abs(value - ref_max) <= TOLERANCE * abs(ref_max)

    by_modes = sorted((c for c in cases if c.method == "modal-swapping" and c.dt_s == 1e-3),
                      key=lambda c: c.n_modes)
    fewest = next((c.n_modes for i, c in enumerate(by_modes) if all(ok(d) for d in by_modes[i:])), None)
    by_dt = sorted((c for c in cases if c.method == "modal-swapping" and c.n_modes == DEFAULT_MODES),
                   key=lambda c: c.dt_s)
    largest = None
    for c in by_dt:
        if not ok(c):
            break
        largest = c.dt_s
    if fewest is None or largest is None:
        return f"**Modal swapping did not converge to within {TOLERANCE:.0%} of the reference in this study.**"
    inside = fewest <= DEFAULT_MODES and default_dt_s <= largest
    return (f"Modal swapping is within {TOLERANCE:.0%} of the physical-space maximum for every case with "
            f"{fewest} or more modes (dt = 1e-3 s) and, with {DEFAULT_MODES} modes, for every step up to "
            f"dt = {largest:g} s. The defaults ({DEFAULT_MODES} modes, automatic step dt = {default_dt_s:g} s, the "
            f"largest of 2, 1, 0.5, ... ms inside the RK4 stability limit) "
            + ("sit inside that region." if inside else "**do not sit inside that region.**"))


def _settings(case: ConvergenceCase) -> SimulationSettings:
    return SimulationSettings(method=case.method, n_modes=max(case.n_modes, 1), dt_s=case.dt_s,
                              gust=LINEAR_GUST, record_interval_s=0.01)


def convergence_section(figures_dir: Path, quick: bool = False) -> str:
    """Run the convergence study against the physical-space reference and the modes across wind
    cases (:func:`robustness_section`); return markdown (7 CPU-min on one core in session 11,
    mostly the physical-space runs at 0.2 and 0.5 ms; ``quick``: less).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rotor = load_rotor_config(PAPER_CONFIG)
    reference_case, cases = convergence_cases(quick)
    reference = run_case(rotor, "run-up", CONVERGENCE_WIND, _settings(reference_case))
    ref_max = reference.summary["max_downward_tip_deflection_m"]
    lines = ["## Transient response: convergence study", "",
             "H-46 run-up, linear gust (kappa_vert = 25 %) of 40 kn from 90 deg, quasi-steady nonlinear "
             "aerodynamics. Reference: physical space, all "
             f"{BladeStrikeSimulator(rotor, _settings(reference_case)).structure.n_dofs} DOFs per blade, "
             f"trapezoidal rule, dt = {reference_case.dt_s:g} s: maximum downward tip deflection "
             f"**{ref_max:.4f} m** at t = {reference.summary['time_of_max_downward_s']:.2f} s.", "",
             "| method | modes | dt [s] | max downward tip [m] | error vs reference | time of max [s] | "
             "droop-stop impacts | energy removed by swaps [J] | real-time factor |",
             "|---|---|---|---|---|---|---|---|---|"]
    # JIT compile (or cache load) of the kernels outside the real-time factors of the table
    BladeStrikeSimulator(rotor, SimulationSettings(gust=LINEAR_GUST)).run(constant_profile(1.0, 0.05),
                                                                          CONVERGENCE_WIND, record=False)
    results = {}
    for case in cases:
        modes = "all" if case.method == "physical" else str(case.n_modes)
        try:
            res = run_case(rotor, "run-up", CONVERGENCE_WIND, _settings(case))
        except ConfigError as exc:  # beyond the RK4 stability limit: refused, not run
            lines.append(f"| {case.method} | {modes} | {case.dt_s:g} | refused: {exc} | | | | | |")
            continue
        results[case] = res
        s = res.summary
        err = (s["max_downward_tip_deflection_m"] - ref_max) / ref_max * 100
        lines.append(f"| {case.method} | {modes} | {case.dt_s:g} | {s['max_downward_tip_deflection_m']:.4f} | "
                     f"{err:+.2f} % | {s['time_of_max_downward_s']:.2f} | {s['droop_stop_impacts']} | "
                     f"{s['energy_removed_by_switches_j']:.1f} | {s['real_time_factor']:.2f} |")
    default_dt = BladeStrikeSimulator(rotor, SimulationSettings(gust=LINEAR_GUST)).dt_s
    lines += ["", converged_statement(cases, results, ref_max, default_dt), ""]
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(reference.history["time_s"], -reference.history["tip_deflection_m"][:, 0], "k", lw=1.4,
            label="physical (reference)")
    for case in (ConvergenceCase("modal-swapping", 6, 1e-3), ConvergenceCase("modal-hinged", 6, 1e-3)):
        if case in results:
            h = results[case].history
            ax.plot(h["time_s"], -h["tip_deflection_m"][:, 0], lw=0.9, ls="--",
                    label=f"{case.method}, {case.n_modes} modes, dt {case.dt_s:g} s")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("blade 1 tip deflection [m] (up +)")
    ax.set_xlim(0, 12)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(figures_dir / "convergence_tip.png", dpi=110)
    plt.close(fig)
    lines += ["", "![convergence](figures/convergence_tip.png)", ""]
    lines.append(robustness_section(rotor))
    return "\n".join(lines)


def robustness_section(rotor: RotorConfig) -> str:
    """Modes needed across wind cases: modal swapping at 8 / default / 16 modes vs physical."""
    counts = sorted({6, 8, DEFAULT_MODES, 16})
    lines = ["### Number of modes across wind cases", "",
             "Envelope conditions where the droop-stop contact sequence is rich. Maximum downward tip "
             "deflection [m], run-up, modal swapping at the automatic step (in the column head) against "
             "the physical-space solution (dt = 5e-4 s):", "",
             "| gust | WOD | physical | " + " | ".join(
                 f"{n} modes, {BladeStrikeSimulator(rotor, SimulationSettings(n_modes=n)).dt_s * 1e3:g} ms"
                 for n in counts) + " |",
             "|---|---|---|" + "---|" * len(counts)]
    worst = {n: 0.0 for n in counts}
    for gust_kind, speed_kn, direction_deg in ROBUSTNESS_CASES:
        gust = LINEAR_GUST if gust_kind == "linear" else UNIFORM_GUST
        wind = WindOverDeck(speed_kn * KNOT_M_S, math.radians(direction_deg))
        physical = run_case(rotor, "run-up", wind, SimulationSettings(method="physical", dt_s=5e-4, gust=gust,
                                                                      record_interval_s=0.0))
        ref = physical.summary["max_downward_tip_deflection_m"]
        cells = []
        for n in counts:
            res = run_case(rotor, "run-up", wind, SimulationSettings(n_modes=n, gust=gust, record_interval_s=0.0))
            value = res.summary["max_downward_tip_deflection_m"]
            error = (value - ref) / ref * 100
            worst[n] = max(worst[n], abs(error))
            cells.append(f"{value:.3f} ({error:+.1f} %)")
        lines.append(f"| {gust_kind} | {speed_kn:g} kn from {direction_deg:g} deg | {ref:.3f} | " + " | ".join(cells) + " |")
    lines += ["", "Largest error over these cases: " + ", ".join(f"{n} modes {worst[n]:.1f} %" for n in counts)
              + f" (default: {DEFAULT_MODES} modes).", ""]
    return "\n".join(lines)


def findings_section(rotor: RotorConfig, figures_dir: Path) -> str:
    """The paper's qualitative findings (Figs. 4-5) with our numbers."""
    from blade_strike_ros.plots.transient_plot import plot_transient

    settings = SimulationSettings(gust=LINEAR_GUST, record_interval_s=0.01)
    up = run_case(rotor, "run-up", CONVERGENCE_WIND, settings)
    down = run_case(rotor, "run-down", CONVERGENCE_WIND, settings)
    uniform = run_case(rotor, "run-up", CONVERGENCE_WIND, SimulationSettings(gust=UNIFORM_GUST, record_interval_s=0.01))
    omega0 = rotor.nominal_rotor_speed_rad_s
    for name, res, title in (("finding_run_up.png", up, "run-up, linear gust 40 kn from 90 deg"),
                             ("finding_run_down.png", down, "run-down, linear gust 40 kn from 90 deg"),
                             ("finding_uniform.png", uniform, "run-up, uniform gust 40 kn from 90 deg")):
        plot_transient(res.history, str(figures_dir / name), title, omega0,
                       rotor.strike.strike_tip_deflection_m, rotor.droop_stop_angle_rad)

    def omega_at(res: SimulationResult, t: float) -> float:
        return float(np.interp(t, res.history["time_s"], res.history["omega_rad_s"]))

    t_up = up.summary["time_of_max_downward_s"]
    t_down = down.summary["time_of_max_downward_s"]
    h = down.history
    worst = np.max(h["tip_deflection_m"], axis=1)
    before = worst[(h["time_s"] > 5.0) & (h["time_s"] < 15.0)]
    after = worst[h["time_s"] >= 15.0]
    t_uni = uniform.summary["time_of_max_downward_s"]
    hl = up.history
    first_up = hl["time_s"][np.argmax(np.max(hl["hinge_angle_rad"], axis=1) > 0.0)]
    up_frac = omega_at(up, t_up) / omega0
    up_holds = abs(t_up - 7.0) <= 1.0 and 0.15 <= up_frac <= 0.25
    down_holds = t_down > 15.0 and np.mean(after) > np.mean(before)
    uni_holds = t_uni <= 2.0
    linear_holds = first_up < t_up and up.summary["droop_stop_impacts"] > 0

    def verdict(ok: bool) -> str:
        return "holds" if ok else "**does not hold**"

    lines = ["## Transient response: the paper's qualitative findings", "",
             "Each statement is checked against a stated tolerance (last column); a verdict is 'holds' only",
             "inside it. Linear gust 40 kn from 90 deg unless noted; H-46 representative blade.", "",
             "| finding (paper) | this model | residual | tolerance | verdict |", "|---|---|---|---|---|",
             f"| run-up: the largest downward deflection about 7 s into the engagement, near 20 % rotor speed "
             f"(Figs. 4a, 12) | max {up.summary['max_downward_tip_deflection_m']:.3f} m at t = {t_up:.2f} s, "
             f"Omega = {100 * up_frac:.1f} % | {t_up - 7.0:+.2f} s, {100 * up_frac - 20.0:+.1f} points of Omega_0 "
             f"| 7 +- 1 s and 15-25 % | {verdict(up_holds)} |",
             f"| run-down: deflection grows, fastest after the brake; maximum in the last seconds (Fig. 4b) | "
             f"max {down.summary['max_downward_tip_deflection_m']:.3f} m at t = {t_down:.2f} s; mean worst-blade "
             f"deflection 5-15 s {np.mean(before):.3f} m, after brake {np.mean(after):.3f} m | "
             f"after/before {np.mean(after) / np.mean(before):.2f} | max after 15 s and after > before "
             f"| {verdict(down_holds)} |",
             f"| uniform gust: worst deflection almost at once (Fig. 5a) | max at t = {t_uni:.2f} s | "
             f"{t_uni:+.2f} s | within 2 s of the start | {verdict(uni_holds)} |",
             f"| linear gust: the blade rises above the hub, then strikes the droop stop (Fig. 5b) | first positive hinge "
             f"angle at t = {first_up:.2f} s, {up.summary['droop_stop_impacts']} droop-stop impacts, max after it at "
             f"{t_up:.2f} s | - | rise before the maximum, impacts > 0 | {verdict(linear_holds)} |",
             "",
             "These verdicts are for the paper configuration (`config/h46_paper.yaml`: the shipped rotor in ccw,",
             "on the paper's psi_wod axis; docs/studies.md, rotation sense) and the standard run-up. The run-up",
             "timing is a residual of the representative model, not a reproduction: the time of the maximum",
             "depends on the assumed run-up profile shape, Omega_DS and the blade's damping. Issue 13, point 4",
             "fits those and the other unknowns together against all of the paper's statements: docs/studies.md,",
             "\"Joint calibration of the unknowns\" (every statement's residual before and after, and",
             "`config/h46_calibrated.yaml`).",
             "", "![run-up](figures/finding_run_up.png)", "", "![run-down](figures/finding_run_down.png)", "",
             "![uniform gust](figures/finding_uniform.png)", ""]
    return "\n".join(lines)


def roll_readings_section(rotor: RotorConfig, cache_dir: Path | None = None) -> str:
    """Fig. 13 read two ways: a rolling ship (eqs. 8-9) and a ship held at its start roll.

    The ship-motion study (run-up, linear gust 40 kn from 90 deg, periods 3 and 9 s,
    amplitudes 5 and 10 deg, start cases 1-4) under each reading of
    :func:`~blade_strike_ros.validation.studies_report.fig13_readings`, scored against the
    paper's 8 statements; the table of effects is in docs/studies.md. ``cache_dir``: the
    studies' case cache (``None``: run them here).
    """
    from blade_strike_ros.analysis.studies import StudyOptions
    from blade_strike_ros.validation.studies_report import fig13_pattern, fig13_readings, fig13_verdict

    readings = fig13_readings(StudyOptions(rotor=rotor, workers=1, cache_dir=cache_dir))
    lines = ["### Ship roll (Fig. 13) read two ways", "",
             "Paper: cases 1 and 3 insensitive to period and amplitude, cases 2 and 4 sensitive to amplitude, no",
             "period effect (8 statements; an effect counts from 1 in). The ship-motion study under each reading",
             "of the roll (table of effects: docs/studies.md, 'Two readings of Fig. 13'):", ""]
    lines += [f"- {label}: {fig13_pattern(r)[0]} of {fig13_pattern(r)[1]} statements" for label, r in readings.items()]
    lines += ["", fig13_verdict(readings), ""]
    return "\n".join(lines)
