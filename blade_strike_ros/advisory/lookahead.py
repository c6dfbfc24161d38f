"""Look-ahead: the model interface the advisor drives, and the runners of predictions.

A look-ahead starts from a copy of the model state (taken on the caller's thread, so the
state is consistent) and simulates the rest of the engagement or disengagement. The node
uses :class:`ConcurrentLookahead` (a worker process or thread: the real-time loop keeps
running and publishing meanwhile); offline replay uses :class:`SynchronousLookahead`, which finishes at
the log time it started, so the same log always gives the same output.
"""

from __future__ import annotations

import math
import threading
import time
from concurrent.futures import Executor, Future, ProcessPoolExecutor, ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from blade_strike_ros.advisory.inputs import RotorSample, ShipMotionSample, WindSample
from blade_strike_ros.advisory.phase import RotorPhase


@dataclass(frozen=True)
class ModelInputs:
    """Held inputs the model is driven with over one interval."""

    rotor: RotorSample
    ship: ShipMotionSample
    wind: WindSample


@dataclass(frozen=True)
class ModelState:
    """What the advisor reads from the model after a step.

    Attributes
    ----------
    time_s
        Model time [s].
    omega_rad_s
        Rotor speed [rad/s].
    azimuth_rad
        Azimuth of each blade, shape (n_blades,) [rad].
    clearance_m
        Blade-to-fuselage clearance per blade, shape (n_blades,) [m].
    tip_deflection_m
        Downward tip deflection per blade, shape (n_blades,) [m].
    radius_m
        Radial stations, shape (n_nodes,) [m].
    deflection_m
        Upward flap deflection per blade and station, shape (n_blades, n_nodes) [m].
    window_clearance_m
        Clearance of the blades over the fuselage window (inf outside it), or ``None``.
    """

    time_s: float
    omega_rad_s: float
    azimuth_rad: np.ndarray
    clearance_m: np.ndarray
    tip_deflection_m: np.ndarray
    radius_m: np.ndarray
    deflection_m: np.ndarray
    window_clearance_m: np.ndarray | None = None

    @property
    def min_window_clearance_m(self) -> float:
        """Minimum clearance over the blades above the fuselage window [m] (inf if none)."""
        if self.window_clearance_m is None:
            return self.min_clearance_m
        return float(np.min(self.window_clearance_m))

    @property
    def min_clearance_m(self) -> float:
        """Minimum clearance over all blades [m] (NaN if any is not finite)."""
        c = np.asarray(self.clearance_m, dtype=float)
        if c.size == 0 or not np.all(np.isfinite(c)):
            return float("nan")
        return float(np.min(c))

    @property
    def finite(self) -> bool:
        """True when the model has not diverged: every deflection finite and, physically,
        no blade deflected by more than its radius.
        """
        return self.divergence_reason() is None

    def divergence_reason(self) -> str | None:
        """Why this state counts as diverged, or ``None`` when it has not."""
        scalars = {"time": self.time_s, "rotor speed": self.omega_rad_s}
        for name, value in scalars.items():
            if not math.isfinite(float(value)):
                return f"{name} is {value}"
        arrays = {"deflection": self.deflection_m, "clearance": self.clearance_m,
                  "tip deflection": self.tip_deflection_m, "azimuth": self.azimuth_rad}
        for name, values in arrays.items():
            if not np.all(np.isfinite(np.asarray(values, dtype=float))):
                return f"{name} not finite"
        radius = float(np.max(self.radius_m)) if np.size(self.radius_m) else math.inf
        worst = float(np.max(np.abs(self.deflection_m), initial=0.0))
        if worst > radius:
            return f"deflection {worst:.3g} m larger than the blade radius {radius:.3g} m"
        return None


@dataclass(frozen=True)
class Prediction:
    """Result of one look-ahead.

    Attributes
    ----------
    min_clearance_m
        Minimum clearance over the simulated remainder [m].
    time_of_min_s
        Time of that minimum after the look-ahead start [s].
    strike
        Whether the clearance reached zero.
    horizon_s
        Length of the simulated remainder [s].
    ensemble
        The ensemble behind the prediction (``None`` for a single look-ahead); then
        ``min_clearance_m`` is its decision quantile.
    droop_extension_wait_s
        Longest time a droop stop waited to extend after Omega fell below Omega_DS [s]
        (stop rule 2; ``model.dynamics.droop_extension_wait_s``; 0 when not reported).
    branch_clearances_m
        Minimum clearances of the extra branches of an ensemble member split before the
        droop stops may extend [m] (``droop_extension_branches``; empty: not split).
    """

    min_clearance_m: float
    time_of_min_s: float
    strike: bool
    horizon_s: float
    ensemble: EnsembleSummary | None = None
    droop_extension_wait_s: float = 0.0
    branch_clearances_m: tuple[float, ...] = ()


@dataclass(frozen=True)
class EnsembleSummary:
    """What an ensemble look-ahead found (see :mod:`blade_strike_ros.advisory.ensemble`).

    Attributes
    ----------
    members
        Members simulated N (member 0 is the mean wind).
    requested
        Members asked for (more than ``members`` when the time budget ran out).
    below
        Members whose minimum clearance went below the criterion, k.
    probability_below_criterion
        Estimated P(min clearance < criterion) by the ``ensemble_tail`` estimator
        (:mod:`.tail`: the Student-t predictive tail, or the count ``(k + 1/2) / (N + 1)``).
    probability_upper_90
        One-sided 90 % Clopper-Pearson upper bound of k of N (reported).
    quantile
        Decision quantile q (0..0.5).
    quantile_clearance_m
        q-quantile of the members' minimum clearances [m] (linear interpolation).
    mean_member_clearance_m
        Minimum clearance of the mean-wind member [m].
    lowest_clearance_m
        Lowest member minimum clearance [m].
    criterion_m
        Criterion the members were counted against [m].
    max_risk
        Largest P(below criterion) that still allows GO.
    wind_mean_m_s, wind_sigma_m_s
        Mean wind vector and turbulence per axis the members were drawn from (ship frame) [m/s].
    wind_time_scale_s
        Turbulence time scale used [s].
    roll_phase_spread
        ``"none"`` (roll held), ``"fitted"`` (phases within the fit's error) or ``"uniform"``
        (fit uncertain: phases spread over the whole cycle).
    member_clearances_m
        Minimum clearance of every member [m].
    member_extension_waits_s
        Every member's longest droop-stop extension wait [s] (see :class:`Prediction`).
    marginal_extension_members
        Members whose wait exceeded one revolution at Omega_DS (counted as possible strikes).
    branch_clearances_m
        Per member, the minimum clearances of its extra branches from the split before
        Omega_DS [m] (empty tuples: not split; ``droop_extension_branches``).
    split_time_s
        Time of that split after the look-ahead start [s] (``None``: not split).
    branch_strike_fraction
        Mean over the random members of the share of their branches (the member itself
        included) that reached contact (0 when not split).
    member_sampling
        How the random members were drawn: ``independent`` or ``antithetic`` pairs (members
        1, 2 / 3, 4 / ...; ``ensemble_member_sampling``).
    member_model
        The members' discretisation: ``full`` (the live model's) or ``reduced``
        (``lookahead_member_model``; :mod:`blade_strike_ros.model.member_models`).
    """

    members: int
    requested: int
    below: int
    probability_below_criterion: float
    probability_upper_90: float
    quantile: float
    quantile_clearance_m: float
    mean_member_clearance_m: float
    lowest_clearance_m: float
    criterion_m: float
    max_risk: float
    wind_mean_m_s: tuple[float, float, float]
    wind_sigma_m_s: tuple[float, float, float]
    wind_time_scale_s: float
    roll_phase_spread: str
    member_clearances_m: tuple[float, ...]
    member_extension_waits_s: tuple[float, ...] = ()
    marginal_extension_members: int = 0
    branch_clearances_m: tuple[tuple[float, ...], ...] = ()
    split_time_s: float | None = None
    branch_strike_fraction: float = 0.0
    member_sampling: str = "independent"
    member_model: str = "full"


class AdvisorModel(Protocol):
    """What the advisor needs from the simulator (implemented by ``model_adapter``)."""

    nominal_rotor_speed_rad_s: float
    clearance_criterion_m: float

    def reset(self) -> None:
        """Rotor stopped, blades at rest on the droop stops, model time 0."""

    def advance(self, duration_s: float, inputs: ModelInputs) -> None:
        """Advance by ``duration_s`` holding ``inputs`` (Omega ramps from its last value)."""

    def state(self) -> ModelState:
        """The current state."""

    def copy(self) -> AdvisorModel:
        """An independent deep copy (for the look-ahead)."""

    def predict(self, phase: RotorPhase, inputs: ModelInputs) -> Prediction:
        """Simulate the rest of ``phase`` from this state (a copy: this model may change)."""

    # Optional: ``reinitialise(phase, inputs) -> str`` re-initialises a diverged model from
    # its static or steady state and says which; without it the advisor calls ``reset()``.


@dataclass(frozen=True)
class LookaheadResult:
    """A finished look-ahead, stamped with the time of the state it started from.

    Attributes
    ----------
    started_at_s
        Advisor time (node clock or log time) of the state the prediction started from.
    phase
        Phase at the start.
    prediction
        The prediction, or ``None`` if it failed.
    error
        The failure, if any.
    duration_wall_s
        Wall-clock time the computation took [s].
    """

    started_at_s: float
    phase: RotorPhase
    prediction: Prediction | None
    error: str | None
    duration_wall_s: float


def run_prediction(
    model: AdvisorModel, phase: RotorPhase, inputs: ModelInputs, started_at_s: float,
    request: Any = None,
) -> LookaheadResult:
    """Run one prediction on ``model`` (already a copy), catching model failures.

    With ``request`` (an :class:`~blade_strike_ros.advisory.ensemble.EnsembleRequest`, or any
    object with ``run(model, phase, inputs) -> Prediction``) the ensemble look-ahead runs
    instead of the single one; this module does not import the ensemble (no import circle).
    """
    t0 = time.perf_counter()
    try:
        if request is not None:
            prediction = request.run(model, phase, inputs)
        else:
            prediction = model.predict(phase, inputs)
        error = None
    except Exception as exc:  # noqa: BLE001 - a model failure must reach the advisory
        prediction, error = None, f"{type(exc).__name__}: {exc}"
    return LookaheadResult(started_at_s, phase, prediction, error, time.perf_counter() - t0)


class LookaheadRunner(Protocol):
    """Starts look-aheads and hands back finished ones."""

    @property
    def busy(self) -> bool:
        """A look-ahead is running."""

    def start(self, model: AdvisorModel, phase: RotorPhase, inputs: ModelInputs,
              started_at_s: float, request: Any = None) -> bool:
        """Start a prediction on ``model`` (a copy) unless one is running; return whether it
        did (``request``: an ensemble, see :func:`run_prediction`).
        """

    def poll(self) -> LookaheadResult | None:
        """The result finished since the last poll, if any."""

    def shutdown(self) -> None:
        """Stop accepting work; do not wait for a running job."""


class SynchronousLookahead:
    """Runs each look-ahead to completion in :meth:`start` (offline replay, tests)."""

    def __init__(self) -> None:
        self._result: LookaheadResult | None = None

    @property
    def busy(self) -> bool:
        """Never: each prediction finishes inside :meth:`start`."""
        return False

    def start(self, model: AdvisorModel, phase: RotorPhase, inputs: ModelInputs,
              started_at_s: float, request: Any = None) -> bool:
        """Run the prediction to completion; always accepted."""
        self._result = run_prediction(model, phase, inputs, started_at_s, request)
        return True

    def poll(self) -> LookaheadResult | None:
        """The result of the last :meth:`start`, once."""
        result, self._result = self._result, None
        return result

    def shutdown(self) -> None:
        """Drop an unpolled result."""
        self._result = None


class ConcurrentLookahead:
    """Runs look-aheads one at a time beside the real-time loop (the node).

    Parameters
    ----------
    use_process
        Run in a worker process (spawned; the model copy is pickled to it): the look-ahead
        then uses another core and never competes with the real-time loop for the GIL.
        ``False`` uses a worker thread.
    """

    def __init__(self, use_process: bool = True) -> None:
        if use_process:
            import multiprocessing

            self._pool: Executor = ProcessPoolExecutor(
                max_workers=1, mp_context=multiprocessing.get_context("spawn"))
        else:
            self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="lookahead")
        self.use_process = use_process
        self._future: Future[LookaheadResult] | None = None
        self._lock = threading.Lock()
        self._closed = False
        self._started: tuple[float, RotorPhase] = (0.0, RotorPhase.STOPPED)

    @property
    def busy(self) -> bool:
        """A look-ahead is running in the worker."""
        with self._lock:
            return self._future is not None and not self._future.done()

    def start(self, model: AdvisorModel, phase: RotorPhase, inputs: ModelInputs,
              started_at_s: float, request: Any = None) -> bool:
        """Submit a prediction unless one is running or unpolled; return whether it did."""
        with self._lock:
            if self._closed or self._future is not None:
                return False  # running, or finished and not yet polled
            self._future = self._pool.submit(run_prediction, model, phase, inputs, started_at_s,
                                             request)
            self._started = (started_at_s, phase)
            return True

    def poll(self) -> LookaheadResult | None:
        """The finished result, if any (a worker failure becomes a result with its reason)."""
        with self._lock:
            if self._future is None or not self._future.done():
                return None
            future, self._future = self._future, None
        try:
            return future.result()
        except Exception as exc:  # noqa: BLE001 - e.g. the worker process died
            started_at_s, phase = self._started
            return LookaheadResult(started_at_s, phase, None, f"{type(exc).__name__}: {exc}",
                                   float("nan"))

    def shutdown(self) -> None:
        """Stop accepting work and cancel what has not started; do not wait."""
        with self._lock:
            self._closed = True
        self._pool.shutdown(wait=False, cancel_futures=True)

