"""Speed of the transient simulator (``make bench``, part ``model``).

Real-time factor = simulated seconds / wall seconds on one core, for the H-46 run-up
(config/h46.yaml, standard ``run-up`` profile, 25 s) in a 40-kn linear gust from 90 deg, for
every aero model and method:

- modal methods, compiled path (numba kernels, ``compiled=True``) over the whole run-up at
  the converged default step (the simulator's automatic step: 2 ms for modal swapping with
  12 modes, 1 ms for modal-hinged, see docs/validation.md) and at a fixed 1 ms; the numpy
  reference path (``compiled=False``, 1 ms) over the first ``segment_s`` seconds (it runs at
  about real time);
- ``physical`` (trapezoidal, numpy only) at dt = 0.5 ms over the first ``segment_s`` seconds.

JIT compile time is excluded (a short warm-up run first; it is reported as
``warmup_s`` on the first compiled row: compile on a fresh checkout, cache load after).
``cpu_real_time_factor`` uses the process CPU time, steadier than the wall clock when the
machine is shared. Timings are reported, never asserted.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

#: Goals of issue 12 (real-time factor, modal swapping, compiled, default step).
GOALS = {"quasi-steady-nonlinear": 150.0, "quasi-steady-linear": 150.0, "leishman-beddoes": 100.0}
#: Floating-point bound of issue 12: about 3e8 flop per 25-s engagement -> about 2000x real
#: time per core.
FLOP_LIMIT_REAL_TIME_FACTOR = 2000.0


def _setup():
    from blade_strike_ros.model.environment import GustModel, WindOverDeck
    from blade_strike_ros.model.profiles import standard_profile
    from blade_strike_ros.model.rotor_config import load_rotor_config
    from blade_strike_ros.resources import resolve_resource
    from blade_strike_ros.units import KNOT_M_S

    rotor = load_rotor_config(resolve_resource("config/h46.yaml"))
    profile = standard_profile("run-up", rotor.nominal_rotor_speed_rad_s)
    wind = WindOverDeck(40.0 * KNOT_M_S, math.radians(90.0))
    return rotor, profile, wind, GustModel("linear")


def _segment(profile, duration_s: float):
    """The first ``duration_s`` seconds of a profile."""
    from blade_strike_ros.model.profiles import RotorSpeedProfile

    if duration_s >= profile.time_s[-1]:
        return profile
    keep = profile.time_s < duration_s
    times = np.append(profile.time_s[keep], duration_s)
    omegas = np.append(profile.omega_rad_s[keep], profile.omega(duration_s))
    return RotorSpeedProfile(f"{profile.name} (first {duration_s:g} s)", times, omegas)


def _timed_run(rotor, settings, profile, wind) -> dict:
    from blade_strike_ros.model.simulator import BladeStrikeSimulator

    sim = BladeStrikeSimulator(rotor, settings)
    wall0, cpu0 = time.perf_counter(), time.process_time()
    result = sim.run(profile, wind)
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    simulated = result.summary["simulated_time_s"]
    return {
        "n_modes": settings.n_modes if settings.method != "physical" else None,
        "dt_s": sim.dt_s,
        "aero_stations": settings.aero_stations,
        "simulated_s": round(simulated, 3),
        "wall_s": round(wall, 3),
        "real_time_factor": round(simulated / wall, 2),
        "cpu_real_time_factor": round(simulated / cpu, 2) if cpu > 0 else math.inf,
        "max_downward_tip_deflection_m": round(result.summary["max_downward_tip_deflection_m"], 6),
        "mode_switches": result.summary["mode_switches"],
    }


def bench_simulator(segment_s: float = 5.0, reference: bool = True,
                    aero_models: tuple[str, ...] | None = None,
                    methods: tuple[str, ...] | None = None, n_modes: int | None = None) -> list[dict]:
    """Real-time factors of the H-46 run-up for each aero model x method (see the module doc).

    Parameters
    ----------
    segment_s
        Simulated length of the numpy runs (physical method, and the modal reference).
    reference
        Also time the numpy reference path of the modal methods (the "before" figures).
    aero_models, methods
        Subsets to run (default: all).
    n_modes
        Modes per set of the modal methods (default: the SimulationSettings default).
    """
    from blade_strike_ros.model.aero import AERO_MODELS
    from blade_strike_ros.model.simulator import METHODS, SimulationSettings

    rotor, profile, wind, gust = _setup()
    segment = _segment(profile, segment_s)
    rows: list[dict] = []
    warm = False
    modes: dict[str, Any] = {} if n_modes is None else {"n_modes": n_modes}
    for aero in aero_models or AERO_MODELS:
        for method in methods or METHODS:
            base = {"aero_model": aero, "method": method}
            if method == "physical":
                settings = SimulationSettings(method=method, dt_s=5e-4, aero_model=aero, gust=gust)
                rows.append({**base, "path": "numpy", **_timed_run(rotor, settings, segment, wind)})
                continue
            for dt, label in ((None, "compiled, default step"), (1e-3, "compiled, 1 ms")):
                settings = SimulationSettings(method=method, dt_s=dt, aero_model=aero, gust=gust, compiled=True,
                                              **modes)
                row: dict[str, Any] = {**base, "path": label}
                if not warm:  # JIT compile (or cache load) outside the timings
                    start = time.perf_counter()
                    _timed_run(rotor, settings, _segment(profile, 0.05), wind)
                    row["warmup_s"] = round(time.perf_counter() - start, 2)
                    warm = True
                row.update(_timed_run(rotor, settings, profile, wind))
                if method == "modal-swapping" and dt is None:
                    row["goal_real_time_factor"] = GOALS.get(aero)
                rows.append(row)
                if row["dt_s"] == 1e-3:  # the default step is 1 ms already: no second row
                    break
            if reference:
                settings = SimulationSettings(method=method, dt_s=1e-3, aero_model=aero, gust=gust,
                                              compiled=False, **modes)
                rows.append({**base, "path": "numpy", **_timed_run(rotor, settings, segment, wind)})
    return rows


def bench_lookahead(repeats: int = 5) -> dict:
    """Wall time of one whole-engagement look-ahead (:func:`~blade_strike_ros.model.simulator.predict`).

    From the static state (rotor stopped, blades on the droop stops) along the whole 25-s
    run-up in a 40-kn linear gust from 90 deg, defaults (QS nonlinear, modal swapping, 12
    modes, automatic step): what the advisor runs for "is it safe to engage now?". Best and
    median of ``repeats`` (JIT warm).
    """
    from blade_strike_ros.model.simulator import BladeStrikeSimulator, RotorInputs, SimulationSettings, predict

    rotor, profile, wind, gust = _setup()
    sim = BladeStrikeSimulator(rotor, SimulationSettings(gust=gust))
    sim.reset_static()
    inputs = RotorInputs(omega_rad_s=0.0, wind=wind)
    predict(sim, _segment(profile, 0.05), inputs)  # JIT warm-up
    walls = sorted(predict(sim, profile, inputs).wall_time_s for _ in range(repeats))
    return {"horizon_s": float(profile.duration_s), "dt_s": sim.dt_s, "best_wall_s": round(walls[0], 3),
            "median_wall_s": round(walls[len(walls) // 2], 3)}


def bench_time_split(repeats: int = 3) -> dict:
    """Where the time of one QS-nonlinear run-up goes: CPU seconds of the whole run with the
    air loads off (structure, RK4, contact events, swaps, stops), and with each aero model.

    The differences are the section aerodynamics (kinematics, flow angles, static table,
    unsteady states, generalised loads). Best of ``repeats`` (process CPU time).
    """
    from blade_strike_ros.model.simulator import BladeStrikeSimulator, SimulationSettings

    rotor, profile, wind, gust = _setup()
    out: dict[str, Any] = {}
    for label, extra in (("air loads off", {"aerodynamics": False}),
                         ("quasi-steady-linear", {"aero_model": "quasi-steady-linear"}),
                         ("quasi-steady-nonlinear", {"aero_model": "quasi-steady-nonlinear"}),
                         ("leishman-beddoes", {"aero_model": "leishman-beddoes"})):
        sim = BladeStrikeSimulator(rotor, SimulationSettings(gust=gust, record_interval_s=0.0, **extra))
        sim.load_kernels()
        best = math.inf
        for _ in range(repeats):
            run = sim.copy()
            run.reset_static()
            cpu0 = time.process_time()
            run.run(profile, wind, record=False)
            best = min(best, time.process_time() - cpu0)
        out[label] = round(best, 3)
    total = out["quasi-steady-nonlinear"]
    out["share_aero_qs_nonlinear"] = round((total - out["air loads off"]) / total, 2)
    steps = profile.duration_s / 2e-3
    evaluations = steps * 4 * rotor.number_of_blades * 16  # RK4 stages x blades x stations
    out["ns_per_station_evaluation_qs_nonlinear"] = round((total - out["air loads off"]) / evaluations * 1e9, 1)
    out["fraction_of_flop_limit_qs_nonlinear"] = round(profile.duration_s / total / FLOP_LIMIT_REAL_TIME_FACTOR, 3)
    return out


def bench_ensemble(members: int = 32, threads: int | None = None, repeats: int = 3) -> dict:
    """Wall time of a ``members``-member ensemble of the whole 25-s run-up on the batched stepper.

    Members: turbulent wind histories (model/turbulence.py: 40 kn from 90 deg, 15 % intensity,
    2-s scale, seed 1) in the 40-kn linear gust, QS nonlinear, defaults; all threads. Measured
    in the same process beside one single run, so the ratio is fair on a shared machine, and
    paired with the reference path (``batched=False``: one single-run kernel call per member,
    from a shared queue on the same threads), run for run: ``lock_step_over_reference`` is the
    median of the pairs' ratios of wall (and of CPU) time. The members' results of the two
    paths agree to rounding (``max_clearance_difference_m``).

    ``member_model``: the same members with the reduced member of ``simulate --ensemble``
    (:mod:`blade_strike_ros.model.member_models`, the default there), timed in the same
    repeats; its ``per_member_over_single`` is against the full model's single run, and
    ``max_clearance_difference_m`` against the full-model members.
    """
    from blade_strike_ros.model.ensemble import run_members
    from blade_strike_ros.model.environment import ship_vector_from_wod
    from blade_strike_ros.model.member_models import describe, member_simulator
    from blade_strike_ros.model.simulator import BladeStrikeSimulator, SimulationSettings
    from blade_strike_ros.model.turbulence import TurbulenceStatistics, generate_ensemble

    rotor, profile, wind, gust = _setup()
    sim = BladeStrikeSimulator(rotor, SimulationSettings(gust=gust, record_interval_s=0.0))
    sim.reset_static()
    reduced, used = member_simulator(sim, "reduced")
    reduced.reset_static()
    stats = TurbulenceStatistics(tuple(float(x) for x in ship_vector_from_wod(wind)),  # type: ignore[arg-type]
                                 sigma_m_s=(0.15 * wind.speed_m_s,) * 3, time_scale_s=2.0)
    winds = generate_ensemble(stats, profile.duration_s, members, seed=1)
    compile_s = sim.load_kernels()
    compile_s += run_members(sim, _segment(profile, 0.01), winds, threads=threads).compile_s  # lock-step kernel
    compile_s += run_members(reduced, _segment(profile, 0.01), winds, threads=threads).compile_s
    singles, batches, cpus, refs, ref_cpus, red_walls, red_cpus = [], [], [], [], [], [], []
    for _ in range(repeats):
        start = time.perf_counter()
        sim.copy().run(profile, wind, record=False)
        singles.append(time.perf_counter() - start)
        cpu0 = time.process_time()
        batch = run_members(sim, profile, winds, threads=threads)
        cpus.append(time.process_time() - cpu0)  # all threads
        batches.append(batch.wall_time_s)
        cpu0 = time.process_time()
        ref = run_members(sim, profile, winds, threads=threads, batched=False)
        ref_cpus.append(time.process_time() - cpu0)
        refs.append(ref.wall_time_s)
        cpu0 = time.process_time()
        red = run_members(reduced, profile, winds, threads=threads)
        red_cpus.append(time.process_time() - cpu0)
        red_walls.append(red.wall_time_s)
    single, wall = min(singles), min(batches)
    median = np.median
    red_wall = min(red_walls)
    member_model = describe(reduced, used) | {
        "wall_s": round(red_wall, 3), "median_wall_s": round(float(median(red_walls)), 3),
        "per_member_over_single": round(red_wall / members / single, 3), "cpu_s": round(min(red_cpus), 3),
        "full_over_reduced_cpu": round(min(cpus) / min(red_cpus), 2),
        "max_clearance_difference_m": round(float(np.max(np.abs(red.min_clearance_m - batch.min_clearance_m))), 4)}
    return {"members": members, "threads": batch.threads, "horizon_s": profile.duration_s,
            "wall_s": round(wall, 3), "median_wall_s": round(float(median(batches)), 3),
            "single_run_wall_s": round(single, 3), "per_member_over_single": round(wall / members / single, 3),
            "cpu_s": round(min(cpus), 3), "cpu_over_wall": round(min(cpus) / wall, 2),
            "reference_wall_s": round(min(refs), 3), "reference_cpu_s": round(min(ref_cpus), 3),
            "lock_step_over_reference": round(float(median(np.array(batches) / np.array(refs))), 3),
            "lock_step_over_reference_cpu": round(float(median(np.array(cpus) / np.array(ref_cpus))), 3),
            "max_clearance_difference_m": float(np.max(np.abs(batch.min_clearance_m - ref.min_clearance_m))),
            "same_events": all((a.droop_stop_impacts, a.mode_switches) == (b.droop_stop_impacts, b.mode_switches)
                               for a, b in zip(batch.members, ref.members)),
            "goal_wall_s": 1.0, "compile_s": round(compile_s, 3), "member_model": member_model}


def bench_first_simulate() -> dict:
    """The first ``simulate`` in a new process (numba cache filled by ``make venv``) against
    the warm figure of the same run in this process.

    The CLI's ``blade-strike simulate --profile run-up --wod-speed-kn 40 --wod-dir-deg 90
    --gust linear --json`` in a child process (its ``real_time_factor`` excludes
    ``compile_s``, the cache load), then the same run (defaults, history recorded) twice here,
    the second timed. Goal of issue 12: the first within 20 % of the warm figure.
    """
    import json
    import subprocess
    import sys

    from blade_strike_ros.model.simulator import BladeStrikeSimulator, SimulationSettings

    cmd = [sys.executable, "-m", "blade_strike_ros.cli", "simulate", "--profile", "run-up", "--wod-speed-kn", "40",
           "--wod-dir-deg", "90", "--gust", "linear", "--json"]
    start = time.perf_counter()
    out = subprocess.run(cmd, capture_output=True, text=True, check=True, timeout=600)
    process_s = time.perf_counter() - start
    first = json.loads(out.stdout)
    rotor, profile, wind, gust = _setup()
    settings = SimulationSettings(gust=gust)
    BladeStrikeSimulator(rotor, settings).run(_segment(profile, 0.05), wind)
    sim = BladeStrikeSimulator(rotor, settings)
    start = time.perf_counter()
    result = sim.run(profile, wind)
    warm = result.summary["simulated_time_s"] / (time.perf_counter() - start)
    return {"first_real_time_factor": round(first["real_time_factor"], 1), "first_compile_s": round(first["compile_s"], 3),
            "first_wall_time_s": round(first["wall_time_s"], 3), "child_process_s": round(process_s, 2),
            "warm_real_time_factor": round(warm, 1), "first_over_warm": round(first["real_time_factor"] / warm, 2),
            "goal_first_over_warm": 0.8}


def goals(report: dict) -> list[dict]:
    """Every goal of issue 12 beside its measured figure (from a ``make bench`` report)."""
    rows: list[dict] = []

    def row(figure: str, measured: object, goal: str, met: bool | None) -> None:
        rows.append({"figure": figure, "measured": measured, "goal": goal, "met": met})

    for r in report.get("simulator_real_time_factor", []):
        if r.get("goal_real_time_factor"):
            row(f"single run-up, {r['aero_model']}, modal swapping, default step: real time factor (wall / CPU)",
                f"{r['real_time_factor']} / {r['cpu_real_time_factor']}", f">= {r['goal_real_time_factor']:g}",
                r["cpu_real_time_factor"] >= r["goal_real_time_factor"])
    split = report.get("time_split_cpu_s")
    if split:
        row("fraction of the ~2000x flop limit (QS nonlinear, CPU)", split["fraction_of_flop_limit_qs_nonlinear"],
            "reported", None)
        row("air loads share of a QS-nonlinear run-up; ns per station evaluation",
            f"{split['share_aero_qs_nonlinear']}; {split['ns_per_station_evaluation_qs_nonlinear']}", "reported", None)
    ens = report.get("ensemble_32_run_up")
    if ens:
        row("32-member ensemble of the run-up, wall on all cores [s]", ens["wall_s"], "<= 1", ens["wall_s"] <= 1.0)
        row("  per member / one single run", ens["per_member_over_single"], "<= 0.25",
            ens["per_member_over_single"] <= 0.25)
        red = ens.get("member_model")
        if red:
            row(f"32-member ensemble, reduced member ({red['n_modes']} modes, {red['dt_s'] * 1e3:.3g} ms, "
                f"{red['aero_stations']} stations; simulate --ensemble default), wall [s]", red["wall_s"], "<= 1",
                red["wall_s"] <= 1.0)
            row("  per member / one single run (full model)", red["per_member_over_single"], "<= 0.25",
                red["per_member_over_single"] <= 0.25)
            row("  CPU full / reduced; largest member clearance change [m]",
                f"{red['full_over_reduced_cpu']}; {red['max_clearance_difference_m']}", "reported", None)
        if "lock_step_over_reference" in ens:
            row("  lock-step kernel / one single-run kernel call per member (wall; CPU)",
                f"{ens['lock_step_over_reference']}; {ens['lock_step_over_reference_cpu']}", "reported", None)
    env = report.get("envelope")
    if env:
        row(f"11 x 24 envelope, {env['workers']} workers, wall [s]", env["wall_time_s"], f"<= {env['goal_s']:g}",
            env["meets_goal"])
        row("  in single-run times", env["single_run_times"], f"<= {env['goal_single_run_times']:g}",
            env["single_run_times"] <= env["goal_single_run_times"])
        stop = env.get("stop_when_unsafe")
        if stop:
            row(f"11 x 24 envelope, --stop-when-unsafe (same safe matrix: {stop['safe_matrix_equals_full']}), "
                "wall [s]", stop["wall_time_s"], f"<= {env['goal_s']:g}", stop["meets_goal"])
            row("  in single-run times", stop["single_run_times"], f"<= {env['goal_single_run_times']:g}",
                stop["single_run_times"] <= env["goal_single_run_times"])
        for key, what in (("screened", "--screen"), ("screened_whole_runs", "--screen --screen-whole-runs")):
            screen = env.get(key)
            if screen:
                stopped = f"{screen['cases_stopped']} stopped in pass 1, " if "cases_stopped" in screen else ""
                row(f"11 x 24 envelope, {what} ({stopped}{screen['cases_rerun_full']} cases re-run full; same safe "
                    f"matrix: {screen['safe_matrix_equals_full']}), wall [s]", screen["wall_time_s"],
                    f"<= {env['goal_s']:g}", screen["meets_goal"])
                row("  in single-run times", screen["single_run_times"], f"<= {env['goal_single_run_times']:g}",
                    screen["single_run_times"] <= env["goal_single_run_times"] and screen["safe_matrix_equals_full"])
    first = report.get("first_simulate")
    if first:
        row("first simulate in a new process / warm real time factor", first["first_over_warm"], ">= 0.8",
            first["first_over_warm"] >= 0.8)
    return rows


if __name__ == "__main__":
    import json
    import sys

    json.dump(bench_simulator(), sys.stdout, indent=1)
    sys.stdout.write("\n")
