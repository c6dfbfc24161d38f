"""Execution of envelope cases: in this process, on a local process pool, or on Dask.

:func:`run_cases` runs any list of :class:`~blade_strike_ros.analysis.cases.EnvelopeCase`
(each with its own setup) and calls back in this process as each finishes, so the caller can
append it to the case store (an interrupted sweep keeps its finished cases).
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any

import numpy as np

from blade_strike_ros.analysis.cases import CaseResult, EnvelopeCase, case_settings, judge, run_envelope_case
from blade_strike_ros.errors import ConfigError
from blade_strike_ros.model.environment import WindOverDeck
from blade_strike_ros.model.simulator import BladeStrikeSimulator

#: Profile time between the stop checks of a ``stop_when_unsafe`` batch [s] (the batch is
#: advanced in chunks of whole profile intervals; a member is stopped at the first chunk end
#: where its clearance is at or below the criterion).
STOP_CHECK_INTERVAL_S = 0.25

#: Most cases in one batch of a sweep (:func:`_batches`): one lock-step group, one progress step.
MAX_BATCH = 32


def run_case_batch(cases: Sequence[EnvelopeCase]) -> list[CaseResult]:
    """Run several cases sharing the work, results in order (each equal to :func:`run_envelope_case`'s).

    One frozen modal system is built per distinct rotor and settings (the simulator's set-up,
    bases and projections, is a large part of one case), and the cases in steady wind of one
    system run together as the members of one batch (:func:`run_steady_cases`); a lone steady
    case (not ``stop_when_unsafe``) runs as a single run, which a lock-step member equals.
    Turbulent cells run one by one on the shared system. Top-level and of plain data (pool, Dask).
    """
    from blade_strike_ros.model.dynamics import build_modal_system

    start = time.perf_counter()
    out: list[CaseResult | None] = [None] * len(cases)
    systems: dict[tuple[int, Any], Any] = {}
    batches: dict[tuple[int, Any], list[int]] = {}
    for index, case in enumerate(cases):
        setup = case.setup
        settings = case_settings(setup, case.direction_rad)
        key = (id(setup), settings)
        if key not in systems:
            systems[key] = build_modal_system(setup.rotor_config(), settings)
        if setup.turbulence is None:
            batches.setdefault(key, []).append(index)
        else:
            out[index] = run_envelope_case(case, system=systems[key])
    for key, indices in batches.items():
        if len(indices) == 1 and not cases[indices[0]].setup.stop_when_unsafe:
            # a lone case as a single run: the same numbers (a lock-step member is its single run),
            # 1.46x less CPU than a lock-step group of one (0.12 vs 0.176 s, H-46 run-up)
            out[indices[0]] = run_envelope_case(cases[indices[0]], system=systems[key])
            continue
        for i, result in zip(indices, run_steady_cases(systems[key], [cases[i] for i in indices])):
            out[i] = result
    share = (time.perf_counter() - start) / max(len(cases), 1)
    return [dataclasses.replace(r, wall_time_s=share) for r in out if r is not None]


def run_steady_cases(system: Any, cases: Sequence[EnvelopeCase]) -> list[CaseResult]:
    """Cases in steady wind of one setup and one modal system, as the members of one batch.

    Each member starts as :func:`run_envelope_case` starts its case
    (:meth:`~blade_strike_ros.model.simulator.BladeStrikeSimulator.start_along`: an engaging
    profile from the static deflection, a disengaging one from the steady response in the
    case's own wind) and runs along the profile with its own wind; on the compiled path the
    members advance together (:meth:`~blade_strike_ros.model.kernels.CompiledStepper.advance_members`,
    one thread: the process pool spreads the batches over the cores; quasi-steady members in
    lock-step, :mod:`~blade_strike_ros.model.batched_kernels`), otherwise one after the other on
    the numpy stepper. A member is its single run to rounding (lock-step; same safe verdicts,
    maxima within 1e-9, ``test/test_envelope.py``) or bit for bit (one ``simulate`` per member:
    Leishman-Beddoes).

    With :attr:`~blade_strike_ros.analysis.cases.EnvelopeSetup.stop_when_unsafe`, the batch is
    advanced in chunks of whole profile intervals (:data:`STOP_CHECK_INTERVAL_S`; a profile
    split at its samples is the same integration) and a member whose clearance is
    at or below the criterion (minus the setup's ``stop_margin_m``; or not finite) after a chunk leaves the batch, its result
    marked ``truncated``; the members that run to the end are the full runs. The members'
    kernel arrays are packed once and kept across the chunks (a chunk's intervals counted from
    0), so a safe batch in this mode costs what the full run costs (unpacking and repacking
    every member at each of the ~100 chunk ends of a run-up was 3 % of a batch).

    Parameters
    ----------
    system
        The :class:`~blade_strike_ros.model.dynamics.ModalSystem` of the cases' rotor and settings.
    cases
        Cases of one :class:`~blade_strike_ros.analysis.cases.EnvelopeSetup` (its profile,
        roll and criterion), in steady wind.

    Returns
    -------
    list of CaseResult
        In the order of ``cases`` (``wall_time_s`` 0: the caller shares the batch's wall time).
    """
    if not cases:
        return []
    setup = cases[0].setup
    profile = setup.profile
    criterion = setup.criterion(system.rotor)
    stop_below = setup.stop_below_m(system.rotor)  # (the criterion unless a margin is set)
    winds = [WindOverDeck(c.speed_m_s, c.direction_rad) for c in cases]
    sims = []
    for wind in winds:
        sim = BladeStrikeSimulator(system.rotor, system.settings, roll=setup.roll, system=system)
        sim.start_along(profile, wind)
        st = sim.state
        if st.time_s == 0.0 and st.omega_rad_s == 0.0 != profile.omega_rad_s[0]:  # as run() starts a profile
            st.omega_rad_s = float(profile.omega_rad_s[0])
        sims.append(sim)
    drives = [sim.drive_inputs(wind, sim.roll) for sim, wind in zip(sims, winds)]
    durations = np.diff(profile.time_s)
    omega_ends = np.asarray(profile.omega_rad_s[1:], dtype=float)
    n = durations.size
    bounds = [0, n]
    if setup.stop_when_unsafe:
        step = max(1, int(round(STOP_CHECK_INTERVAL_S / max(float(np.median(durations)), 1e-12)))) if n else 1
        bounds = [*range(0, n, step), n]
    stepper = sims[0].compiled_stepper
    if stepper is not None:
        from blade_strike_ros.model.kernels import S_IN_INTERVAL, S_INTERVAL, S_MIN_CLEAR

        sims[0].load_kernels()
        specs = np.array([stepper.roll_spec(roll) for _, roll in drives])
        tables = [stepper.wind_tables(wind) for wind, _ in drives]
        # the members' kernel arrays, packed once and kept across the chunks
        one = [stepper.state_arrays(sim.state) for sim in sims]
        packed = [np.stack([arrays[k] for arrays in one]) for k in range(len(one[0]))]
    active = list(range(len(cases)))
    truncated = [False] * len(cases)
    for a, b in zip(bounds[:-1], bounds[1:]):
        if not active:
            break
        if stepper is not None:
            whole = len(active) == len(cases)
            batch = packed if whole else [x[active] for x in packed]
            batch[0][:, S_INTERVAL] = 0.0  # the chunk's intervals count from 0 (a chunk ends at an interval end)
            batch[0][:, S_IN_INTERVAL] = 0.0
            stepper.advance_members(durations[a:b], omega_ends[a:b], specs[active], batch,
                                    [tables[m] for m in active], 1)
            if not whole:
                for x, y in zip(packed, batch):
                    x[active] = y
        else:
            for m in active:
                sims[m].stepper.advance_profile(sims[m].state, durations[a:b], omega_ends[a:b], *drives[m])
        if setup.stop_when_unsafe and b < n:
            for m in active:
                clearance = packed[0][m, S_MIN_CLEAR] if stepper is not None else sims[m].state.min_clearance_m
                truncated[m] = not clearance > stop_below
            active = [m for m in active if not truncated[m]]
    if stepper is not None:
        for m, sim in enumerate(sims):
            stepper.store_state(sim.state, *(x[m] for x in packed))
    out = []
    for case, sim, cut in zip(cases, sims, truncated):
        st = sim.state
        clearance = float(st.min_clearance_m)
        safe, strike = judge(clearance, criterion)
        out.append(CaseResult(
            speed_m_s=case.speed_m_s, direction_rad=case.direction_rad, min_clearance_m=clearance,
            max_downward_tip_deflection_m=float(st.max_downward_tip_deflection_m), safe=safe, strike=strike,
            time_of_min_clearance_s=float(st.time_of_min_clearance_s), wall_time_s=0.0,
            time_of_max_downward_s=float(st.time_of_max_downward_s), truncated=cut))
    return out


def _batches(n_cases: int, workers: int) -> list[range]:
    """Consecutive batches of cases for ``workers`` processes: the fewest batches of at most
    :data:`MAX_BATCH` cases whose number is a multiple of ``workers`` (at least two each while
    the cases last, so a worker slowed by other load hands work to the others), sizes within one.

    A batch is one lock-step group (:func:`run_steady_cases`): a member costs less in a bigger
    group (a 12-case group 2-3 % more CPU a case than 26-33, measured) and each batch builds its
    modal system once; equal batches in a multiple of the workers leave no worker idle at the
    end of a sweep of equal cases. The progress bar and a resume file advance batch by batch.
    """
    w = max(workers, 1)
    n_batches = min(n_cases, w * max(2, math.ceil(n_cases / (w * MAX_BATCH))))
    edges = [round(i * n_cases / n_batches) for i in range(n_batches + 1)] if n_batches else [0]
    return [range(a, b) for a, b in zip(edges[:-1], edges[1:])]


def default_workers() -> int:
    """One worker per core this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - non-Linux
        return max(1, os.cpu_count() or 1)


def run_cases(
    cases: Sequence[EnvelopeCase],
    *,
    workers: int | None = None,
    scheduler_address: str | None = None,
    on_result: Callable[[int, CaseResult], None] | None = None,
) -> list[CaseResult]:
    """Run any list of cases (each with its own setup) and return the results in order.

    The execution part of :func:`run_envelope`, for studies whose cases differ in rotor,
    settings, profile or roll. ``on_result(index, result)`` is called in this process as each
    case completes (completion order).

    Raises
    ------
    ConfigError
        ``workers`` < 1, or Dask requested but not installed / not reachable.
    """
    if workers is not None and not (isinstance(workers, int) and workers >= 1):
        raise ConfigError(f"workers: expected an integer >= 1, got {workers!r}", field="workers")
    todo = list(cases)
    out: list[CaseResult | None] = [None] * len(todo)

    def collect(index: int, result: CaseResult) -> None:
        out[index] = result
        if on_result is not None:
            on_result(index, result)

    if todo:
        if scheduler_address is not None:
            _run_dask(todo, scheduler_address, collect)
        else:
            n = workers if workers is not None else default_workers()
            n = min(n, len(todo))
            if n <= 1:
                for batch in _batches(len(todo), 1):
                    for index, result in zip(batch, run_case_batch([todo[i] for i in batch])):
                        collect(index, result)
            else:
                _run_pool(todo, n, collect)
    return [r for r in out if r is not None]


def load_batch_kernels(setup: Any) -> float:
    """Load (or compile) the compiled kernels of a batch of ``setup``'s cases in this process; seconds.

    A worker forked after this call inherits them (the local process pool on Linux), so each
    worker does not load the lock-step kernel (:func:`~blade_strike_ros.model.batched_kernels.advance_group`)
    from the numba cache again on its first batch (measured ~0.2-0.4 s a worker). Runs a batch of
    two steady cases of ``setup`` over the first interval of its profile (on the numpy path: one
    interval of numpy steps, nothing to load).
    """
    from blade_strike_ros.model.profiles import RotorSpeedProfile

    start = time.perf_counter()
    profile = setup.profile
    short = RotorSpeedProfile(f"{profile.name} (kernel load)", profile.time_s[:2], profile.omega_rad_s[:2])
    one = dataclasses.replace(setup, profile=short, ship=None, turbulence=None, stop_when_unsafe=False,
                              stop_margin_m=0.0)
    run_case_batch([EnvelopeCase(one, 10.0, 0.0), EnvelopeCase(one, 10.0, 1.0)])
    return time.perf_counter() - start


def interleaved(n_cases: int, workers: int) -> list[int]:
    """An order of ``n_cases`` cases that deals them out over the batches of :func:`_batches`
    (case ``k`` to batch ``k mod n_batches``), so each batch holds cases from the whole grid.

    A grid in speed-major order puts the fast winds, whose cases stop early in a
    ``stop_when_unsafe`` sweep, into the last batches; dealt out, the batches cost about the same.
    """
    n_batches = len(_batches(n_cases, workers))
    return [i for k in range(n_batches) for i in range(k, n_cases, n_batches)] if n_batches else []


def run_cases_then(
    cases: Sequence[EnvelopeCase],
    then: Callable[[list[EnvelopeCase], list[CaseResult]], Sequence[EnvelopeCase]],
    workers: int,
    on_first: Callable[[int, CaseResult], None],
    on_then: Callable[[EnvelopeCase, CaseResult], None],
) -> None:
    """Run ``cases`` and the follow-up cases they call for on ONE local process pool.

    After each batch of ``cases`` (:func:`_batches`) finishes, ``then(its cases, their results)``
    returns the cases to run next (e.g. pass 2 of a screened envelope); they go to the pool ahead of the
    batches of ``cases`` not yet submitted, split over the workers, so no second pool starts and
    no worker waits for a second pass to begin. At most ``workers + 1`` batches are in the pool
    at a time. ``on_first(index, result)`` and ``on_then(case, result)`` are called in this
    process as the results arrive.

    Raises
    ------
    ConfigError
        ``workers`` < 2 (one worker: run the passes in this process with :func:`run_cases`).
    """
    if not (isinstance(workers, int) and workers >= 2):
        raise ConfigError(f"workers: expected an integer >= 2 for a pool, got {workers!r}", field="workers")
    from collections import deque

    first: deque[list[int]] = deque(list(b) for b in _batches(len(cases), workers))
    follow: deque[list[EnvelopeCase]] = deque()
    executor = ProcessPoolExecutor(max_workers=workers)
    pending: dict[Future, tuple[list[int], list[EnvelopeCase]]] = {}  # (indices of ``cases`` | [], follow-ups)
    try:
        while first or follow or pending:
            while (follow or first) and len(pending) < workers + 1:
                if follow:  # follow-ups first
                    later = follow.popleft()
                    pending[executor.submit(run_case_batch, later)] = ([], later)
                else:
                    items = first.popleft()
                    pending[executor.submit(run_case_batch, [cases[i] for i in items])] = (items, [])
            finished, _ = wait(set(pending), return_when=FIRST_COMPLETED)
            for future in finished:
                items, later = pending.pop(future)
                results = future.result()
                if items:
                    for index, result in zip(items, results):
                        on_first(index, result)
                    more = list(then([cases[i] for i in items], results))
                    n = min(len(more), workers)
                    for k in range(n):  # spread over the workers
                        follow.append(more[k::n])
                else:
                    for case, result in zip(later, results):
                        on_then(case, result)
    except BaseException:
        executor.shutdown(wait=False, cancel_futures=True)
        raise
    executor.shutdown(wait=True)


def _run_pool(todo: list[EnvelopeCase], workers: int, collect: Callable[[int, CaseResult], None]) -> None:
    executor = ProcessPoolExecutor(max_workers=workers)
    try:
        pending: set[Future] = set()
        index_of: dict[Future, int] = {}
        batches = _batches(len(todo), workers)
        for b, batch in enumerate(batches):  # one submit per batch: the cases share one pickled setup
            future = executor.submit(run_case_batch, [todo[i] for i in batch])
            index_of[future] = b
            pending.add(future)
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in finished:
                for index, result in zip(batches[index_of[future]], future.result()):
                    collect(index, result)
    except BaseException:
        # interrupted or a case failed: keep what is done, do not wait for running cases
        executor.shutdown(wait=False, cancel_futures=True)
        raise
    executor.shutdown(wait=True)


def _run_dask(todo: list[EnvelopeCase], address: str, collect: Callable[[int, CaseResult], None]) -> None:
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise ConfigError("dask_scheduler: needs the 'distributed' package "
                          "(pip install 'dask[distributed]')", field="dask_scheduler") from None
    try:
        client = Client(address, timeout="10s", set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise ConfigError(f"dask_scheduler: cannot reach a Dask scheduler at {address!r} ({exc})",
                          field="dask_scheduler") from None
    futures = []
    try:
        batches = _batches(len(todo), 4)
        futures = client.map(run_case_batch, [[todo[i] for i in batch] for batch in batches], pure=False)
        index_of = {future.key: b for b, future in enumerate(futures)}
        for future in as_completed(futures, loop=client.loop):
            for index, result in zip(batches[index_of[future.key]], future.result()):
                collect(index, result)
    finally:
        for future in futures:
            future.cancel()
        client.close()
