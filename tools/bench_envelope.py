"""Wall time of the full 11 x 24 baseline envelope (``make bench``, envelope part).

The baseline is the paper's Fig. 7 sweep: standard run-up, standard controls, uniform gust
alpha_w = 15 deg, WOD speeds 10:60:5 kn and directions 0:345:15 deg, default simulation
settings, a local process pool with one worker per core. One short warm-up case runs first,
untimed, so the numba compile is excluded. A sample of cases spread over the grid is timed next;
when the full sweep is predicted to fit in ``budget_s`` it is run and
measured, otherwise the full time is extrapolated from the sample (and the result says so).

Two modes are measured, one after the other, and named in the report: ``full`` (every case run
to the end of the profile: the whole-run maxima, as the strike calibration needs them) and
``stop_when_unsafe`` (``blade-strike envelope --stop-when-unsafe``: a case stops once its
clearance is at or below the criterion; the safe matrix is checked equal to the full sweep's),
a third, ``screened`` (``blade-strike envelope --screen``, :mod:`~blade_strike_ros.analysis.screening`:
every case on the screening level, stopped once 2 cm below the criterion, then the cases within
the default 2-cm band of the criterion again on the full model, both passes on one pool; its
safe matrix is checked equal to the full sweep's and its largest clearance difference from it,
over the cases not stopped, reported), and a fourth, ``screened_whole_runs`` (``--screen
--screen-whole-runs``: pass 1 without the stops).
The unit of ``single_run_times`` is one whole case run alone in this process
(:func:`~blade_strike_ros.analysis.cases.run_envelope_case`, 35 kn from 90 deg, best of 3).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import time
from typing import Any

import numpy as np

from blade_strike_ros.analysis.cases import EnvelopeCase, EnvelopeSetup, run_envelope_case
from blade_strike_ros.analysis.envelope import EnvelopeGrid, run_envelope
from blade_strike_ros.analysis.execution import load_batch_kernels
from blade_strike_ros.analysis.screening import DEFAULT_BAND_M, run_screened_envelope, screen_level
from blade_strike_ros.commands._grid import grid_from_options
from blade_strike_ros.model.environment import GustModel
from blade_strike_ros.model.profiles import RotorSpeedProfile, standard_profile
from blade_strike_ros.model.rotor_config import load_rotor_config
from blade_strike_ros.model.simulator import BladeStrikeSimulator, SimulationSettings
from blade_strike_ros.units import KNOT_M_S

FULL_SPEEDS_KN = "10:60:5"
FULL_DIRS_DEG = "0:345:15"
#: Goal of issue 12: about 10 s on 2 workers (<= 33 single-run times).
GOAL_S = 10.0
GOAL_SINGLE_RUNS = 33.0


def _workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover
        return max(1, os.cpu_count() or 1)


def _warm_up(setup: EnvelopeSetup) -> float:
    """Run one short case in this process before timing, so numba compiles (and writes its
    on-disk cache) outside the timed sweeps, and load the lock-step kernel of the batches
    (:func:`~blade_strike_ros.analysis.execution.load_batch_kernels`, as ``blade-strike envelope``
    does before its clock starts), which the pool's forked workers then inherit.

    Returns the warm-up wall time [s] (reported, not counted).
    """
    start = time.perf_counter()
    load_batch_kernels(setup)
    profile = setup.profile
    keep = profile.time_s <= profile.time_s[0] + 0.2
    short = RotorSpeedProfile(f"{profile.name} (warm-up)", profile.time_s[keep], profile.omega_rad_s[keep])
    run_envelope_case(EnvelopeCase(dataclasses.replace(setup, profile=short), 20.0 * KNOT_M_S, 0.0))
    return time.perf_counter() - start


def bench_envelope(config: str = "config/h46.yaml", budget_s: float = 600.0,
                   workers: int | None = None) -> dict:
    """Time the full baseline envelope, measured or extrapolated from a sample.

    Parameters
    ----------
    config
        Rotor file.
    budget_s
        Run the full sweep only when the sample predicts at most this wall time [s].
    workers
        Local processes (default: one per available core).

    Returns
    -------
    dict
        ``wall_time_s`` of the full sweep (``mode`` full), ``measured`` (False: extrapolated),
        the sample it rests on, the per-case share of the sample's wall time, one single run's
        wall time, the sweep in single-run times (``single_run_times`` = wall / single run), the
        goals, and ``stop_when_unsafe`` and ``screened``: the same figures in those modes (when
        measured).
    """
    n_workers = workers or _workers()
    rotor = load_rotor_config(config)
    settings = dataclasses.replace(SimulationSettings(gust=GustModel("uniform", alpha_w_rad=math.radians(15.0))),
                                   record_interval_s=0.0)
    setup = EnvelopeSetup(rotor, settings, standard_profile("run-up", rotor.nominal_rotor_speed_rad_s))
    full = grid_from_options(FULL_SPEEDS_KN, FULL_DIRS_DEG)
    n_full = full.shape[0] * full.shape[1]
    # sample: slowest and fastest speeds at directions a half-turn apart, one case per worker x 2
    n_dirs = max(1, n_workers)
    sample = EnvelopeGrid((full.speeds_m_s[0], full.speeds_m_s[-1]),
                          tuple(full.directions_rad[((k * len(full.directions_rad)) // n_dirs + 4) % len(full.directions_rad)]
                                for k in range(n_dirs)))
    n_sample = sample.shape[0] * sample.shape[1]
    warm_up_s = _warm_up(setup)
    start = time.perf_counter()
    sampled = run_envelope(sample, setup, workers=n_workers)
    sample_wall = time.perf_counter() - start
    per_case_share = sum(c.wall_time_s for c in sampled.cases) / n_sample
    predicted = sample_wall * n_full / n_sample
    single = EnvelopeCase(setup, 35.0 * KNOT_M_S, math.radians(90.0))
    single_run_s = math.inf
    for _ in range(3):
        t = time.perf_counter()
        run_envelope_case(single)
        single_run_s = min(single_run_s, time.perf_counter() - t)
    report: dict[str, Any] = {
        "grid": f"{full.shape[0]} speeds x {full.shape[1]} directions ({FULL_SPEEDS_KN} kn, {FULL_DIRS_DEG} deg)",
        "cases": n_full,
        "workers": n_workers,
        "settings": {"method": settings.method, "aero": settings.aero_model,
                     "dt_s": BladeStrikeSimulator(rotor, settings).dt_s,
                     "n_modes": settings.n_modes, "aero_stations": settings.aero_stations,
                     "compiled": getattr(settings, "compiled", False)},
        "warm_up_s": round(warm_up_s, 2),
        "sample_cases": n_sample,
        "sample_wall_time_s": round(sample_wall, 2),
        "wall_per_case_s": round(per_case_share, 3),
        "single_run_s": round(single_run_s, 3),
        "goal_s": GOAL_S,
        "goal_single_run_times": GOAL_SINGLE_RUNS,
        "mode": "full",
    }
    if predicted <= budget_s:
        start = time.perf_counter()
        envelope = run_envelope(full, setup, workers=n_workers)
        wall = time.perf_counter() - start
        report.update(wall_time_s=round(wall, 2), measured=True,
                      safe_area_fraction=round(envelope.safe_area_fraction(), 4),
                      note="full sweep measured, every case to the end of the profile")
        start = time.perf_counter()
        stopped = run_envelope(full, dataclasses.replace(setup, stop_when_unsafe=True), workers=n_workers)
        stop_wall = time.perf_counter() - start
        same = bool(np.array_equal(stopped.safe_matrix(), envelope.safe_matrix()))
        report["stop_when_unsafe"] = {
            "mode": "stop_when_unsafe", "wall_time_s": round(stop_wall, 2),
            "single_run_times": round(stop_wall / single_run_s, 1),
            "cases_truncated": sum(1 for c in stopped.cases if c.truncated),
            "safe_matrix_equals_full": same, "meets_goal": bool(stop_wall <= GOAL_S and same),
            "note": "cases stopped once their clearance is at or below the criterion (truncated maxima)"}
        whole = {(c.speed_m_s, c.direction_rad): c.min_clearance_m for c in envelope.cases}
        for key, stop in (("screened", True), ("screened_whole_runs", False)):
            start = time.perf_counter()
            screened = run_screened_envelope(full, setup, DEFAULT_BAND_M, stop=stop, workers=n_workers)
            screen_wall = time.perf_counter() - start
            same = bool(np.array_equal(screened.envelope.safe_matrix(), envelope.safe_matrix()))
            level = screen_level(setup.settings.aero_model)[0]
            report[key] = {
                "mode": key, "band_m": DEFAULT_BAND_M, "wall_time_s": round(screen_wall, 2),
                "single_run_times": round(screen_wall / single_run_s, 1),
                "level": f"{level.n_modes} modes @ {level.dt_s * 1e3:.3g} ms, {level.aero_stations} stations",
                "cases_rerun_full": screened.rerun, "cases_reduced": screened.cases_reduced,
                "cases_stopped": screened.cases_stopped,
                "max_clearance_difference_m": float(max(abs(c.min_clearance_m - whole[(c.speed_m_s, c.direction_rad)])
                                                        for c in screened.envelope.cases if not c.truncated)),
                "safe_matrix_equals_full": same, "meets_goal": bool(screen_wall <= GOAL_S and same),
                "meets_single_run_goal": bool(screen_wall / single_run_s <= GOAL_SINGLE_RUNS and same),
                "note": ("pass 1 every case on the screening level, stopped 2 cm below the criterion; pass 2 the full "
                         "model within the band; one pool" if stop else
                         "as screened, pass 1 run to the end (no stops)")}
    else:
        report.update(wall_time_s=round(predicted, 1), measured=False,
                      note=f"extrapolated from {n_sample} sample cases ({sample_wall:.1f} s wall on "
                           f"{n_workers} workers) x {n_full}/{n_sample}: the full sweep would exceed "
                           f"the {budget_s:.0f} s budget")
    report["single_run_times"] = round(report["wall_time_s"] / single_run_s, 1)
    report["meets_goal"] = bool(report["wall_time_s"] <= GOAL_S)
    return report


if __name__ == "__main__":
    print(json.dumps(bench_envelope(), indent=2))
