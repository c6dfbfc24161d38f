"""Screening levels of ``envelope --screen``: the clearance *trajectory* against the full model's.

    python -m blade_strike_ros.validation.screen_trajectory --update docs/validation.md

(``--update`` rewrites only this section of the report, as ``validation.report --update
docs/validation.md --sections screen_trajectory`` does; ``make validate`` writes it with the whole
report, ``python -m blade_strike_ros.validation.report``.)

Pass 1 of a screened envelope (:mod:`~blade_strike_ros.analysis.screening`) stops a case on the
screening level once its *running* minimum clearance ``m(t) = min_{s <= t} c(s)`` is at or below
the criterion minus the band, at the stop checks of
:data:`~blade_strike_ros.analysis.execution.STOP_CHECK_INTERVAL_S`, and calls it unsafe. That is
sound when the full model's running minimum at that time is within the band of the level's:
``m_full(t) <= m_level(t) + e(t) < criterion`` whenever ``e(t) = |m_level(t) - m_full(t)|`` is
below the band. The reduced member's validation (docs/validation.md, "Reduced member model")
bounds the error of the whole run's minimum only (``m`` at the end); this study measures ``e(t)``
at every stop check of every case, and the instantaneous clearance ``c(t) = strike - max_b
w_down,b(t)`` (eq. 15's tip deflection of the worst blade against the strike deflection)
sampled at every 10-ms profile sample, on:

- the 264 cases of the baseline envelope (run-up, uniform gust alpha_w = 15 deg, 11 x 24);
- the deterministic cases of the member-model study (run-ups and run-downs, linear and
  uniform gusts, droop-stop-rich cases; :data:`~blade_strike_ros.validation.member_model.CASES`).

Levels are searched in rounds (:data:`ROUNDS`), each with bars fixed before its runs; the
cheapest candidate of a round passing every bar becomes the level (:data:`CHOSEN`):

- stop soundness: ``e(t) <= 10 mm`` at every stop check of every case (so a band of at least
  the validated 10 mm, the screen's minimum, stops only unsafe cases);
- what the reduced member was validated to on these cases: the whole run's minimum clearance
  and maximum downward tip deflection within 10 mm of the full model's;
- pass 1 with stops cheaper in CPU than the round's reference (paired, one process): round 1
  against the reduced ensemble member (8 modes @ 10/3 ms, 8 stations) >= 1.3x, round 2 against
  round 1's pick (6 modes @ 5 ms, 8 stations) >= 1.2x.

The runs go through :meth:`~blade_strike_ros.model.simulator.BladeStrikeSimulator.run` chunk by
chunk (a profile split at its samples is the same integration; checked: each case's chunked
minimum equals its one-piece run's). About 4 CPU minutes on one core.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from blade_strike_ros.analysis.execution import STOP_CHECK_INTERVAL_S
from blade_strike_ros.model.environment import WindOverDeck
from blade_strike_ros.model.member_models import REDUCED_MEMBERS, MemberModel
from blade_strike_ros.model.profiles import RotorSpeedProfile, standard_profile
from blade_strike_ros.model.rotor_config import RotorConfig, load_rotor_config
from blade_strike_ros.model.simulator import BladeStrikeSimulator, SimulationSettings
from blade_strike_ros.resources import resolve_resource
from blade_strike_ros.units import KNOT_M_S

ROTOR_FILE = "config/h46.yaml"
#: The reduced ensemble member (pass 1 of ``--screen`` in session 10; the reference of round 1).
SHIPPED = REDUCED_MEMBERS["quasi-steady-nonlinear"]
#: Round 1's candidate (passed; the reference of round 2).
CHEAPER = MemberModel(n_modes=6, dt_s=5e-3, aero_stations=8)
#: Clearance samples of the pointwise comparison [s] (the profiles' sample spacing).
SAMPLE_S = 0.01


@dataclass(frozen=True)
class Bars:
    """Pass bars of a candidate, fixed before the comparison (session 11)."""

    running_min_m: float = 0.01  # e(t) at every stop check of every case
    final_m: float = 0.01  # |d min clearance|, |d max tip| over the whole run
    min_speed_up: float = 1.3  # pass-1 CPU with stops, round reference / candidate


@dataclass(frozen=True)
class Round:
    """One round of the level search: a reference level, candidates, the speed bar.

    The cheapest candidate passing every bar becomes the screening level (else the reference stays).
    """

    reference: MemberModel
    candidates: tuple[MemberModel, ...]
    bars: Bars


#: The rounds, each with bars fixed before its runs (round 2's on the team board at 20:31 UTC,
#: after round 1 had picked :data:`CHEAPER`). 10 ms is 94 % of the 4-mode RK4 limit (10.7 ms).
ROUNDS: tuple[Round, ...] = (
    Round(SHIPPED, (CHEAPER,), Bars()),
    Round(CHEAPER, (MemberModel(6, 5e-3, 6), MemberModel(4, 1e-2, 8), MemberModel(4, 1e-2, 6)),
          Bars(min_speed_up=1.2)),
)
#: The outcome of :data:`ROUNDS` (docs/validation.md): the level of
#: :data:`~blade_strike_ros.analysis.screening.SCREEN_LEVELS` (a test keeps the two equal).
CHOSEN = MemberModel(n_modes=4, dt_s=1e-2, aero_stations=6)


def label(level: MemberModel) -> str:
    """``"8 modes @ 3.33 ms, 8 stations"``."""
    return f"{level.n_modes} modes @ {level.dt_s * 1e3:.3g} ms, {level.aero_stations} stations"


def trajectory(rotor: RotorConfig, settings: SimulationSettings, profile: RotorSpeedProfile,
               wind: WindOverDeck) -> dict[str, Any]:
    """One case run chunk by chunk: running minimum at each stop check, clearance every 10 ms.

    Returns
    -------
    dict
        ``check_s`` and ``running_min_m`` (at the end of every chunk of whole profile intervals,
        as :func:`~blade_strike_ros.analysis.execution.run_steady_cases` checks), ``sample_s`` and
        ``clearance_m`` (strike deflection minus the worst blade's downward tip deflection),
        ``min_clearance_m`` and ``max_downward_tip_deflection_m`` of the whole run.
    """
    sim = BladeStrikeSimulator(rotor, dataclasses.replace(settings, record_interval_s=SAMPLE_S))
    sim.start_along(profile, wind)
    durations = np.diff(profile.time_s)
    step = max(1, int(round(STOP_CHECK_INTERVAL_S / float(np.median(durations)))))
    bounds = [*range(0, durations.size, step), durations.size]
    strike = rotor.strike.strike_tip_deflection_m
    checks, running, times, clear = [], [], [], []
    for a, b in zip(bounds[:-1], bounds[1:]):
        chunk = RotorSpeedProfile(profile.name, profile.time_s[a:b + 1], profile.omega_rad_s[a:b + 1])
        t0 = sim.state.time_s
        hist = sim.run(chunk, wind).history
        keep = slice(1, None) if a > 0 else slice(None)  # (a chunk's first sample is the last one's end)
        times.append(np.asarray(hist["time_s"][keep]) + t0)
        clear.append(strike - np.max(np.asarray(hist["tip_deflection_m"][keep]), axis=1))
        checks.append(float(profile.time_s[b]))
        running.append(float(sim.state.min_clearance_m))
    return {"check_s": checks, "running_min_m": running, "sample_s": np.concatenate(times).tolist(),
            "clearance_m": np.concatenate(clear).tolist(), "min_clearance_m": float(sim.state.min_clearance_m),
            "max_downward_tip_deflection_m": float(sim.state.max_downward_tip_deflection_m)}


def compare_trajectories(level: dict[str, Any], full: dict[str, Any], criterion_m: float,
                         band_m: float) -> dict[str, Any]:
    """Errors of one case's level trajectory against the full model's.

    ``running_min_error_m``: largest ``|m_level - m_full|`` over the stop checks;
    ``clearance_error_m``: largest ``|c_level - c_full|`` over the common 10-ms samples;
    ``stops_at_s``: first check with ``m_level <= criterion - band_m`` (``None``: none before the
    end); ``unsound``: it stops although the full model's whole run is safe.
    """
    m_l, m_f = np.asarray(level["running_min_m"]), np.asarray(full["running_min_m"])
    t_l = np.round(np.asarray(level["sample_s"]), 6)
    t_f = np.round(np.asarray(full["sample_s"]), 6)
    common, i_l, i_f = np.intersect1d(t_l, t_f, return_indices=True)
    c_full = np.asarray(full["clearance_m"])[i_f]
    c_err = np.abs(np.asarray(level["clearance_m"])[i_l] - c_full)
    worst = int(np.argmax(c_err)) if c_err.size else 0
    below = np.flatnonzero(~(m_l[:-1] > criterion_m - band_m))  # (no stop at the last check: the run is done)
    stop = float(level["check_s"][below[0]]) if below.size else None
    return {"running_min_error_m": float(np.max(np.abs(m_l - m_f))),
            "clearance_error_m": float(np.max(c_err)) if c_err.size else math.nan,
            "samples_compared": int(common.size),
            "clearance_error_at_s": float(common[worst]) if c_err.size else math.nan,
            "full_clearance_there_above_min_m": float(c_full[worst] - full["min_clearance_m"]) if c_err.size else math.nan,
            "final_error_m": abs(level["min_clearance_m"] - full["min_clearance_m"]),
            "tip_error_m": abs(level["max_downward_tip_deflection_m"] - full["max_downward_tip_deflection_m"]),
            "stops_at_s": stop, "unsound": bool(stop is not None and full["min_clearance_m"] > criterion_m)}


def cases(rotor: RotorConfig) -> list[tuple[str, SimulationSettings, RotorSpeedProfile, WindOverDeck]]:
    """The baseline envelope's 264 cases and the member-model study's deterministic cases."""
    from blade_strike_ros.analysis.studies import StudyOptions, baseline_envelope_setup
    from blade_strike_ros.validation.member_model import CASES

    options = StudyOptions(rotor=rotor, workers=1)
    setup = baseline_envelope_setup(options)
    out = [(f"envelope {v / KNOT_M_S:.0f} kn / {math.degrees(d):.0f} deg", setup.settings, setup.profile,
            WindOverDeck(v, d)) for v, d in options.grid.points()]
    for c in CASES:
        out.append((c.label, dataclasses.replace(SimulationSettings(gust=c.gust), record_interval_s=0.0),
                    standard_profile(c.profile, rotor.nominal_rotor_speed_rad_s), c.wind))
    return out


def pass1_cpu(rotor: RotorConfig, levels: tuple[MemberModel, ...], band_m: float, repeats: int = 2) -> dict[str, float]:
    """Pass-1 CPU [s] of the baseline envelope on each level with stops below criterion - band
    (one process, interleaved level by level, best of ``repeats``).
    """
    from blade_strike_ros.analysis.envelope import run_envelope
    from blade_strike_ros.analysis.studies import StudyOptions, baseline_envelope_setup

    options = StudyOptions(rotor=rotor, workers=1)
    setup = baseline_envelope_setup(options)
    best = {label(lv): math.inf for lv in levels}
    for _ in range(repeats):
        for lv in levels:
            s = dataclasses.replace(setup, settings=lv.apply(setup.settings), stop_when_unsafe=True, stop_margin_m=band_m)
            start = time.process_time()
            run_envelope(options.grid, s, workers=1)
            best[label(lv)] = min(best[label(lv)], time.process_time() - start)
    return best


def study(band_m: float = 0.02, rounds: tuple[Round, ...] = ROUNDS) -> dict[str, Any]:
    """Run every case on the full model and each level of ``rounds``; errors per case, speed, verdicts."""
    from blade_strike_ros.analysis.cases import EnvelopeCase, EnvelopeSetup, run_envelope_case

    levels = tuple(dict.fromkeys(lv for r in rounds for lv in (r.reference, *r.candidates)))
    rotor = load_rotor_config(resolve_resource(ROTOR_FILE))
    criterion = float(rotor.strike.clearance_criterion_m)
    start = time.process_time()
    rows = []
    chunked_vs_whole = 0.0
    for name, settings, profile, wind in cases(rotor):
        full = trajectory(rotor, settings, profile, wind)
        whole = run_envelope_case(EnvelopeCase(EnvelopeSetup(rotor, settings, profile), wind.speed_m_s,
                                               wind.direction_rad))
        chunked_vs_whole = max(chunked_vs_whole, abs(whole.min_clearance_m - full["min_clearance_m"]))
        row: dict[str, Any] = {"case": name, "full_min_clearance_m": full["min_clearance_m"]}
        for lv in levels:
            row[label(lv)] = compare_trajectories(trajectory(rotor, lv.apply(settings), profile, wind), full,
                                                  criterion, band_m)
        rows.append(row)
    study_cpu = time.process_time() - start
    cpu = pass1_cpu(rotor, levels, band_m)
    verdicts: dict[str, Any] = {}
    for lv in levels:
        name = label(lv)
        errs = [r[name] for r in rows]
        safe_big = [e for r, e in zip(rows, errs) if e["clearance_error_m"] > 0.05 and r["full_min_clearance_m"] > criterion]
        stopped = [e["stops_at_s"] for e in errs if e["stops_at_s"] is not None]
        verdicts[name] = {
            "running_min_error_max_m": max(e["running_min_error_m"] for e in errs),
            "clearance_error_max_m": max(e["clearance_error_m"] for e in errs),
            "clearance_error_p99_m": float(np.percentile([e["clearance_error_m"] for e in errs], 99)),
            "final_error_max_m": max(max(e["final_error_m"], e["tip_error_m"]) for e in errs),
            "stops": len(stopped), "median_stop_s": float(np.median(stopped)) if stopped else math.nan,
            "unsound_stops": sum(1 for e in errs if e["unsound"]),
            "clearance_error_over_5cm": sum(1 for e in errs if e["clearance_error_m"] > 0.05),
            "clearance_error_over_5cm_unsafe": sum(1 for e in errs if e["clearance_error_m"] > 0.05) - len(safe_big),
            "clearance_error_over_5cm_safe_times_s": [round(e["clearance_error_at_s"], 2) for e in safe_big],
            "clearance_error_over_5cm_safe_min_above_min_m": min(
                [e["full_clearance_there_above_min_m"] for e in safe_big] or [math.nan]),
            "pass1_cpu_s": cpu[name]}
    round_rows, chosen = choose(rounds, verdicts)
    return {"band_m": band_m, "criterion_m": criterion, "cases": len(rows), "levels": [label(lv) for lv in levels],
            "shipped": label(rounds[0].reference), "rounds": round_rows, "chosen": chosen, "rows": rows,
            "verdicts": verdicts, "chunked_vs_whole_max_m": chunked_vs_whole, "study_cpu_s": study_cpu}


def choose(rounds: tuple[Round, ...], verdicts: dict[str, Any]) -> tuple[list[dict[str, Any]], str]:
    """Each round's candidates judged against its bars (``verdicts`` per level label: the
    running-minimum and whole-run errors, ``pass1_cpu_s``); returns the rounds' rows and the
    level chosen: the cheapest passer of the last round that had one, else the first reference.
    """
    rows: list[dict[str, Any]] = []
    chosen = label(rounds[0].reference)
    for r in rounds:
        ref = label(r.reference)
        results: list[dict[str, Any]] = []
        passed: list[str] = []
        for lv in r.candidates:
            v = verdicts[label(lv)]
            speed_up = verdicts[ref]["pass1_cpu_s"] / v["pass1_cpu_s"]
            ok = (v["running_min_error_max_m"] <= r.bars.running_min_m and v["final_error_max_m"] <= r.bars.final_m
                  and speed_up >= r.bars.min_speed_up)
            results.append({"level": label(lv), "speed_up": speed_up, "passes": ok})
            if ok:
                passed.append(label(lv))
        if passed:
            chosen = min(passed, key=lambda name: verdicts[name]["pass1_cpu_s"])
        rows.append({"reference": ref, "bars": dataclasses.asdict(r.bars), "candidates": results, "chosen": chosen})
    return rows, chosen


BEGIN, END = "<!-- screen-trajectory:begin -->", "<!-- screen-trajectory:end -->"


def section_markdown(data: dict[str, Any]) -> str:
    """The markdown section of the study."""
    mm = 1e3

    def envelope(r: dict[str, Any]) -> bool:
        return str(r["case"]).startswith("envelope")

    def near(r: dict[str, Any]) -> bool:
        return abs(r["full_min_clearance_m"] - data["criterion_m"]) < 0.3

    lines = [BEGIN, "## Screening levels: the clearance trajectory (envelope --screen)", "",
             "Pass 1 of `blade-strike envelope --screen` stops a case on the screening level once its running "
             "minimum clearance is at or below the criterion minus the band (stop checks every "
             f"{STOP_CHECK_INTERVAL_S:g} s of profile) and calls it unsafe "
             "(`blade_strike_ros/validation/screen_trajectory.py`, module docstring). That is sound when the "
             "full model's running minimum at each check is within the band of the level's, so this section "
             "measures that error at every check, not only the whole run's minimum, and the instantaneous "
             "clearance (strike deflection minus the worst blade's downward tip deflection) at every 10-ms "
             f"profile sample, on {data['cases']} cases (the 264 baseline-envelope cases and the "
             "deterministic cases of the member-model study; pass-1 CPU: the baseline envelope with stops, "
             f"band {data['band_m'] * mm:g} mm, one process). Levels were searched in rounds, each with its bars "
             "fixed before its runs: the cheapest candidate passing every bar of a round becomes the level.", "",
             "| level | running-min error max [mm] | clearance error max / p99 of cases [mm] | whole-run max "
             "[mm] | cases stopped (median time) | unsound stops | pass-1 CPU [s] |",
             "|---|---|---|---|---|---|---|"]
    for name in data["levels"]:
        v = data["verdicts"][name]
        role = (" (reduced ensemble member, pass 1 in session 10)" if name == data["shipped"] else
                " (**the `--screen` level**)" if name == data["chosen"] else "")
        lines.append(f"| {name}{role} | "
                     f"{v['running_min_error_max_m'] * mm:.2f} | {v['clearance_error_max_m'] * mm:.1f} / "
                     f"{v['clearance_error_p99_m'] * mm:.1f} | {v['final_error_max_m'] * mm:.2f} | "
                     f"{v['stops']} ({v['median_stop_s']:.2f} s) | {v['unsound_stops']} | {v['pass1_cpu_s']:.2f} |")
    lines += ["", "| round | reference | bars (running min; whole run; pass-1 speed-up) | candidate: speed-up, "
              "passes | chosen |", "|---|---|---|---|---|"]
    for k, r in enumerate(data["rounds"], 1):
        b = r["bars"]
        lines.append(f"| {k} | {r['reference']} | <= {b['running_min_m'] * mm:g} mm; <= {b['final_m'] * mm:g} mm; "
                     f">= {b['min_speed_up']:g}x | " + "; ".join(
                         f"{c['level']}: {c['speed_up']:.2f}x, {'yes' if c['passes'] else 'no'}" for c in r["candidates"])
                     + f" | {r['chosen']} |")
    lines.append("")
    worst: dict[str, dict[str, Any]] = {}
    for name in data["levels"]:
        for r in data["rows"]:
            if name not in worst or r[name]["running_min_error_m"] > worst[name][name]["running_min_error_m"]:
                worst[name] = r
    lines += ["Largest running-minimum error per level: " + "; ".join(
        f"{name}: {worst[name]['case']} ({worst[name][name]['running_min_error_m'] * mm:.2f} mm, full-model minimum "
        f"{worst[name]['full_min_clearance_m']:.3f} m)" for name in data["levels"]) + ".",
        "",
        "- The instantaneous clearance is NOT pointwise close: " + "; ".join(
            f"{name}: {data['verdicts'][name]['clearance_error_over_5cm']} cases differ by more than 5 cm at some "
            f"sample, {data['verdicts'][name]['clearance_error_over_5cm_unsafe']} of them unsafe on the full model"
            for name in data["levels"]) + ". In the safe ones the largest difference lies at " + "; ".join(
            f"{_span(data['verdicts'][name]['clearance_error_over_5cm_safe_times_s'])} ({name}), where the full "
            f"model's clearance is at least {data['verdicts'][name]['clearance_error_over_5cm_safe_min_above_min_m']:.2f} m "
            "above the case's minimum" for name in data["levels"]
            if data["verdicts"][name]["clearance_error_over_5cm_safe_times_s"]) + "; in the strike cases in the blades' "
        "bouncing on the stops: events a step apart shift the motion briefly. What the stop uses, the running "
        "minimum, stays close, and the bar is on it; a rule on the instantaneous clearance would not be sound.",
        "- Where the errors sit: " + "; ".join(
            f"{name}: running minimum within {_worst(data, name, envelope) * mm:.2f} mm on the 264 envelope cases "
            f"and {_worst(data, name, near) * mm:.2f} mm on the {sum(1 for r in data['rows'] if near(r))} cases within 30 cm "
            "of the criterion" for name in (data["shipped"], data["chosen"])) + "; the largest errors are in the run-downs "
        "(and in strike cases far below the criterion, where only the stop uses the level).",
        f"- The chunked runs equal the one-piece runs: largest difference of the whole-run minimum "
        f"{data['chunked_vs_whole_max_m']:.1e} m.",
        f"- Study CPU (trajectories): {data['study_cpu_s']:.0f} s on one core.", "", END]
    return "\n".join(lines) + "\n"


def _worst(data: dict[str, Any], name: str, keep: Any) -> float:
    """Largest running-minimum error of level ``name`` over the rows ``keep`` selects [m]."""
    return max((r[name]["running_min_error_m"] for r in data["rows"] if keep(r)), default=math.nan)


def _span(times: list[float]) -> str:
    return f"{min(times):.2f}-{max(times):.2f} s" if times else "-"


def screen_trajectory_section(data: dict[str, Any] | None = None) -> str:
    """Run the study (unless ``data`` is given) and return the markdown section."""
    return section_markdown(data if data is not None else study())


def main(argv: list[str] | None = None) -> int:
    """Run the study, keep its raw numbers (``--json-out``) and rewrite its section of the report."""
    from blade_strike_ros.validation.report import write_sections

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--update", default="docs/validation.md", help="report whose section is rewritten")
    parser.add_argument("--json-out", default="build/screen_trajectory.json", help="raw numbers of the study")
    args = parser.parse_args(argv)
    data = study()
    out = Path(args.json_out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(data, indent=1))
    write_sections(Path(args.update), {"screen_trajectory": section_markdown(data)}, update=True)  # (stamped)
    print(f"wrote {args.update} (section 'Screening levels: the clearance trajectory') and {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
