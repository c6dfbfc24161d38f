"""Batched stepper: many independent members along one rotor-speed profile in one compiled call.

Members share the rotor, the settings and the profile; each has its own wind history, its own
roll and, as the run goes, its own stop states, contact events, mode swaps and aerodynamic
state. They start from the simulator's current state (copied; the simulator is not changed)
with the statistics reset, as :func:`~blade_strike_ros.model.simulator.predict` does: each
summary covers the run from its start.

The compiled path (:meth:`blade_strike_ros.model.kernels.CompiledStepper.advance_members`)
splits the members into one group per thread; each group advances in lock-step in the
``nogil`` kernel :func:`~blade_strike_ros.model.batched_kernels.advance_group` (one batched RK4
trial step of all its members a step, the section arithmetic over member x blade x station;
a member whose step holds a contact or lift-off takes it with the single-run step), so a
member's result equals its single run's (measured bit for bit; guaranteed, and tested, to
rounding with the same events: ``test/test_batched.py``, ``test/test_ensemble.py``). Every aero model
(quasi-steady and Leishman-Beddoes) runs in lock-step. ``batched=False`` runs each member as one call of the single-run kernel
:func:`~blade_strike_ros.model.kernels.simulate` instead, taken from a shared queue by the
threads: bit for bit the single run. Without a kernel (``physical`` method, or
``SimulationSettings(compiled=False)``) the members run one after the other on the numpy
reference path.

Time origin of every member's wind history and of a given :class:`ShipRoll`: the start of the
run (profile time 0), as in ``predict``.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from blade_strike_ros.errors import ConfigError
from blade_strike_ros.model.dynamics import droop_extension_wait_s, reset_run_statistics
from blade_strike_ros.model.environment import ShipRoll, WindOverDeck
from blade_strike_ros.model.profiles import RotorSpeedProfile
from blade_strike_ros.model.simulator import BladeStrikeSimulator, shift_roll
from blade_strike_ros.model.wind_history import SampledWind, WindHistory

#: A member's roll: a sinusoid (time from the run start, its own hub height), a held
#: (angle [rad], rate [rad/s]) pair (the simulator's hub height), or None (the simulator's
#: constructor roll, in simulator time, as ``run`` uses it).
MemberRoll = ShipRoll | tuple[float, float] | None


@dataclass(frozen=True)
class MemberSummary:
    """What one member's run gave (times from the run start [s], lengths [m], energy [J])."""

    min_clearance_m: float
    time_of_min_clearance_s: float
    max_downward_tip_deflection_m: float
    time_of_max_downward_s: float
    strike: bool
    droop_stop_impacts: int
    mode_switches: int
    energy_removed_by_switches_j: float
    simulated_time_s: float
    droop_extension_wait_s: float = 0.0  # dynamics.droop_extension_wait_s


@dataclass(frozen=True)
class MembersRun:
    """Summaries of all members, and what the batch cost.

    Attributes
    ----------
    members
        One :class:`MemberSummary` per member, in input order.
    wall_time_s
        Wall time of the integration [s] (kernel load / compile excluded).
    compile_s
        Time spent loading or compiling the batched kernel first [s] (0 once loaded).
    threads
        Threads the members were spread over.
    """

    members: tuple[MemberSummary, ...]
    wall_time_s: float
    compile_s: float
    threads: int

    @property
    def min_clearance_m(self) -> np.ndarray:
        """(M,) minimum clearance of each member [m]."""
        return np.array([m.min_clearance_m for m in self.members])

    @property
    def max_downward_tip_deflection_m(self) -> np.ndarray:
        """(M,) largest downward tip deflection of each member [m]."""
        return np.array([m.max_downward_tip_deflection_m for m in self.members])


def member_winds(winds: object) -> list[WindOverDeck | WindHistory]:
    """The members' winds from a sequence (WindOverDeck / WindHistory / any ``times_s`` +
    ``velocity_m_s`` history) or an ensemble with ``times_s`` (N,) and ``velocity_m_s`` (M, N, 3)
    (:class:`blade_strike_ros.model.turbulence.WindEnsemble`).
    """
    velocity = getattr(winds, "velocity_m_s", None)
    if velocity is not None and np.ndim(velocity) == 3:
        times = np.asarray(winds.times_s, dtype=np.float64)  # type: ignore[attr-defined]
        return [WindHistory(times, v) for v in np.asarray(velocity, dtype=float)]
    if not isinstance(winds, Sequence) or isinstance(winds, (str, bytes)):
        raise ConfigError("winds: expected a sequence of winds (one per member) or a wind ensemble")
    return [WindHistory.coerce(w) for w in winds]


def _summary(sim: BladeStrikeSimulator, t0: float) -> MemberSummary:
    st = sim.state
    return MemberSummary(
        min_clearance_m=float(st.min_clearance_m), time_of_min_clearance_s=float(st.time_of_min_clearance_s - t0),
        max_downward_tip_deflection_m=float(st.max_downward_tip_deflection_m),
        time_of_max_downward_s=float(st.time_of_max_downward_s - t0), strike=bool(st.min_clearance_m <= 0.0),
        droop_stop_impacts=int(st.droop_stop_impacts), mode_switches=int(st.mode_switches),
        energy_removed_by_switches_j=float(st.energy_removed_by_switches_j), simulated_time_s=float(st.time_s - t0),
        droop_extension_wait_s=droop_extension_wait_s(st))


def _member_drive(sim: BladeStrikeSimulator, wind: WindOverDeck | WindHistory, roll: MemberRoll, t0: float):
    """(wind in simulator time, roll, hub height) of one member, as the stepper sees them
    (through :meth:`BladeStrikeSimulator.drive_inputs`: mirrored for a cw rotor).
    """
    if isinstance(wind, WindHistory):
        wind = wind.shifted(t0)
    hub: float | None = None
    drive_roll: ShipRoll | tuple[float, float]
    if roll is None:
        drive_roll = sim.roll
    elif isinstance(roll, ShipRoll):
        drive_roll, hub = shift_roll(roll, t0), roll.hub_height_m
    else:
        angle, rate = (float(x) for x in roll)
        if not (math.isfinite(angle) and math.isfinite(rate)):
            raise ConfigError(f"member roll: (angle rad, rate rad/s) must be finite, got {roll!r}")
        drive_roll = (angle, rate)
    return (*sim.drive_inputs(wind, drive_roll), hub)


def _start(simulator: BladeStrikeSimulator) -> BladeStrikeSimulator:
    """A copy with the statistics reset (the summaries cover the run from now)."""
    sim = simulator.copy()
    reset_run_statistics(sim.state)
    return sim


def run_member(simulator: BladeStrikeSimulator, profile: RotorSpeedProfile,
               wind: WindOverDeck | WindHistory | SampledWind,
               roll: MemberRoll = None) -> MemberSummary:
    """One member as a single run (the reference of :func:`run_members`)."""
    sim = _start(simulator)
    t0 = sim.state.time_s
    drive_wind, drive_roll, hub = _member_drive(sim, WindHistory.coerce(wind), roll, t0)
    sim.stepper.advance_profile(sim.state, np.diff(profile.time_s), profile.omega_rad_s[1:], drive_wind, drive_roll,
                                hub_height_m=hub)
    return _summary(sim, t0)


def _rolls_and_threads(rolls: MemberRoll | Sequence[MemberRoll], n_members: int,
                       threads: int | None) -> tuple[list[MemberRoll], int]:
    """One roll per member (a single roll is shared) and the thread count, validated."""
    if isinstance(rolls, (ShipRoll, tuple)) or rolls is None:
        roll_list: list[MemberRoll] = [rolls] * n_members
    else:
        roll_list = list(rolls)
        if len(roll_list) != n_members:
            raise ConfigError(f"rolls: expected one per member ({n_members}), got {len(roll_list)}")
    max_threads = max(os.cpu_count() or 1, 1)
    n_threads = max_threads if threads is None else int(threads)
    if not 1 <= n_threads <= max_threads:
        raise ConfigError(f"threads: expected 1..{max_threads}, got {threads}")
    return roll_list, n_threads


def run_members(simulator: BladeStrikeSimulator, profile: RotorSpeedProfile,
                winds: Sequence[WindOverDeck | WindHistory | SampledWind] | object,
                rolls: MemberRoll | Sequence[MemberRoll] = None, threads: int | None = None,
                batched: bool = True) -> MembersRun:
    """Run M members along ``profile`` from ``simulator``'s current state, in one batch.

    Parameters
    ----------
    simulator
        Rotor, settings and the initial state of every member (not modified).
    profile
        Omega(t), shared by all members; time 0 is the start of the run.
    winds
        One wind per member: constant :class:`WindOverDeck`, or a wind history (ship-frame air
        velocity over the deck [m/s], times [s] from the run start, linear, held); or a wind
        ensemble (``times_s`` (N,), ``velocity_m_s`` (M, N, 3)).
    rolls
        One roll for all members or one per member (:data:`MemberRoll`).
    threads
        Threads to spread the members over, 1..cores (default: the cores).
    batched
        Lock-step kernel (:mod:`~blade_strike_ros.model.batched_kernels`; results equal to
        single runs' to rounding, same events, in practice bit for bit); ``False``: each member
        as one single run (bit for bit by construction; the reference).

    Returns
    -------
    MembersRun
        Per-member summaries (minimum clearance, its time, maximum downward deflection,
        impacts, mode switches, ...) and the wall and compile times.
    """
    wind_list = member_winds(winds)
    n_members = len(wind_list)
    if n_members == 0:
        raise ConfigError("winds: at least one member expected")
    roll_list, n_threads = _rolls_and_threads(rolls, n_members, threads)
    stepper = simulator.compiled_stepper
    if stepper is None:  # numpy reference path, one member after the other
        start = time.perf_counter()
        members = tuple(run_member(simulator, profile, w, r) for w, r in zip(wind_list, roll_list))
        return MembersRun(members, time.perf_counter() - start, 0.0, 1)
    base = _start(simulator)
    t0 = base.state.time_s
    drives = [_member_drive(base, w, r, t0) for w, r in zip(wind_list, roll_list)]
    durations = np.diff(profile.time_s)
    omega_ends = np.asarray(profile.omega_rad_s[1:], dtype=float)
    compile_s = simulator.load_kernels()  # timed apart (0 once loaded in this process)
    if batched:
        compile_s += stepper.load_batched(base.state)
    start = time.perf_counter()
    batch = _batch(stepper, base, durations, omega_ends, drives, n_threads, batched)
    return MembersRun(tuple(batch), time.perf_counter() - start, compile_s, n_threads)


def _batch(stepper, base: BladeStrikeSimulator, durations: np.ndarray, omega_ends: np.ndarray, drives: list,
           n_threads: int, batched: bool) -> list[MemberSummary]:
    """Pack the members, run the batched kernel, unpack the summaries."""
    n_members = len(drives)
    t0 = base.state.time_s
    one = stepper.state_arrays(base.state)
    batch = [np.array(np.broadcast_to(a, (n_members, *a.shape)), order="C") for a in one]  # writable copies
    specs = np.array([stepper.roll_spec(roll, hub) for _, roll, hub in drives])
    tables = [stepper.wind_tables(w) for w, _, _ in drives]
    stepper.advance_members(durations, omega_ends, specs, batch, tables, n_threads, batched)
    summaries = []
    scratch = base.copy()
    for m in range(n_members):
        stepper.store_state(scratch.state, *(a[m] for a in batch))
        summaries.append(_summary(scratch, t0))
    return summaries


@dataclass(frozen=True)
class BranchedRun:
    """Members split into branches at one time of the profile (:func:`run_branched`).

    Attributes
    ----------
    branches
        Per member, the summaries of its branches (in input order); every summary covers the
        whole run from its start (the member's part before the split included).
    split_time_s
        Profile time of the split [s] (a sample time of the profile).
    wall_time_s, compile_s, threads
        As :class:`MembersRun` (both stages together).
    """

    branches: tuple[tuple[MemberSummary, ...], ...]
    split_time_s: float
    wall_time_s: float
    compile_s: float
    threads: int


def split_profile(profile: RotorSpeedProfile, split_time_s: float) -> int:
    """Index of the profile sample the split is put at: the last sample at or before
    ``split_time_s``, kept inside (1, n-2) so both stages have at least one interval.

    Splitting at a sample (not between two) keeps every interval of the profile whole, so a
    branch that continues with its member's own wind is the unsplit member bit for bit.
    """
    t = np.asarray(profile.time_s, dtype=float) - float(profile.time_s[0])
    if not math.isfinite(split_time_s):
        raise ConfigError(f"split_time_s: expected a finite time in the profile, got {split_time_s!r}")
    if t.size < 3:
        raise ConfigError(f"profile {profile.name}: a split needs >= 3 samples, got {t.size}")
    return int(np.clip(np.searchsorted(t, split_time_s, side="right") - 1, 1, t.size - 2))


def run_branched(simulator: BladeStrikeSimulator, profile: RotorSpeedProfile,
                 winds: Sequence[WindOverDeck | WindHistory | SampledWind] | object,
                 rolls: MemberRoll | Sequence[MemberRoll], split_time_s: float,
                 branch_winds: Sequence[Sequence[WindOverDeck | WindHistory | SampledWind]],
                 threads: int | None = None, batched: bool = True) -> BranchedRun:
    """Run M members to ``split_time_s``, then continue each from its own state in K_m branches.

    Splitting (multilevel splitting of rare-event simulation: the members are copied where
    the rare branch of their future is decided, and each copy continues with fresh noise)
    samples an event that is decided in a short window more often than M whole runs would,
    at the cost of the rest of the run only. Every branch is a whole run in distribution:
    the member's state at the split is a draw of the state there, and the branch's wind after
    the split is a draw of the future given the member's past.

    Parameters
    ----------
    simulator, profile, winds, rolls, threads, batched
        As :func:`run_members`; ``winds`` drive the members up to the split.
    split_time_s
        Profile time of the split [s] (moved to the last profile sample at or before it,
        :func:`split_profile`).
    branch_winds
        Per member, the winds of its branches (>= 1 each; histories from the run start like
        ``winds``; only their part after the split matters, so each should continue the
        member's wind). A branch keeps its member's roll.

    Returns
    -------
    BranchedRun
        Per member, one summary per branch (the whole run from the start).
    """
    wind_list = member_winds(winds)
    n_members = len(wind_list)
    if n_members == 0:
        raise ConfigError("winds: at least one member expected")
    if len(branch_winds) != n_members:
        raise ConfigError(f"branch_winds: expected one sequence per member ({n_members}), got {len(branch_winds)}")
    branch_lists = [member_winds(list(b)) for b in branch_winds]
    if any(len(b) == 0 for b in branch_lists):
        raise ConfigError("branch_winds: every member needs at least one branch")
    roll_list, n_threads = _rolls_and_threads(rolls, n_members, threads)
    k = split_profile(profile, split_time_s)
    durations = np.diff(profile.time_s)
    omega_ends = np.asarray(profile.omega_rad_s[1:], dtype=float)
    first, rest = slice(0, k), slice(k, None)
    split_at = float(profile.time_s[k] - profile.time_s[0])
    stepper = simulator.compiled_stepper
    base = _start(simulator)
    t0 = base.state.time_s
    if stepper is None:  # numpy reference path, one run after the other
        start = time.perf_counter()
        out = []
        for w, r, bws in zip(wind_list, roll_list, branch_lists):
            sim = base.copy()
            wind, roll, hub = _member_drive(sim, w, r, t0)
            sim.stepper.advance_profile(sim.state, durations[first], omega_ends[first], wind, roll, hub_height_m=hub)
            summaries = []
            for bw in bws:
                branch = sim.copy()
                b_wind, b_roll, b_hub = _member_drive(branch, bw, r, t0)
                branch.stepper.advance_profile(branch.state, durations[rest], omega_ends[rest], b_wind, b_roll,
                                               hub_height_m=b_hub)
                summaries.append(_summary(branch, t0))
            out.append(tuple(summaries))
        return BranchedRun(tuple(out), split_at, time.perf_counter() - start, 0.0, 1)
    drives = [_member_drive(base, w, r, t0) for w, r in zip(wind_list, roll_list)]
    compile_s = simulator.load_kernels()
    if batched:
        compile_s += stepper.load_batched(base.state)
    from blade_strike_ros.model.kernels import S_INTERVAL

    start = time.perf_counter()
    one = stepper.state_arrays(base.state)
    batch = [np.array(np.broadcast_to(a, (n_members, *a.shape)), order="C") for a in one]
    specs = np.array([stepper.roll_spec(roll, hub) for _, roll, hub in drives])
    stepper.advance_members(durations[first], omega_ends[first], specs, batch,
                            [stepper.wind_tables(w) for w, _, _ in drives], n_threads, batched)
    parent = np.repeat(np.arange(n_members), [len(b) for b in branch_lists])
    b_batch = [np.array(a[parent], order="C") for a in batch]
    b_batch[0][:, S_INTERVAL] = 0.0  # the kernel's interval counter: the rest starts at its interval 0
    b_drives = [_member_drive(base, bw, r, t0) for bws, r in zip(branch_lists, roll_list) for bw in bws]
    b_specs = np.array([stepper.roll_spec(roll, hub) for _, roll, hub in b_drives])
    stepper.advance_members(durations[rest], omega_ends[rest], b_specs, b_batch,
                            [stepper.wind_tables(w) for w, _, _ in b_drives], n_threads, batched)
    scratch = base.copy()
    flat = []
    for m in range(parent.size):
        stepper.store_state(scratch.state, *(a[m] for a in b_batch))
        flat.append(_summary(scratch, t0))
    out, pos = [], 0
    for b in branch_lists:
        out.append(tuple(flat[pos:pos + len(b)]))
        pos += len(b)
    return BranchedRun(tuple(out), split_at, time.perf_counter() - start, compile_s, n_threads)
