"""Ensemble look-ahead: N whole remaining engagements or disengagements (issue 11, point 4).

Each member runs the rest of the current phase from a copy of the live model state:

- **wind**: member 0 is the estimated mean wind, held. Every other member's history is drawn
  from the estimated statistics with the documented turbulence model of
  :mod:`blade_strike_ros.model.turbulence` (first-order Gauss-Markov per ship axis,
  exponential autocorrelation with time scale T, exact discretisation). Parameter
  uncertainty is carried into the members: each draws its own mean from ``N(m, se_m)`` and
  its own sigma from ``N(sigma, se_sigma)`` (:mod:`.statistics`; ``parameter_draws:
  posterior``: mean, sigma and time scale per axis from the window's posterior,
  :class:`~.statistics.GaussMarkovPosterior`), so the spread shrinks as the window fills
  and the advice sharpens;
- **start** (``member_start``, ``ensemble_member_start``): ``stationary`` (shipped) starts
  each random member's Gauss-Markov process from a fresh stationary draw, ``present`` continues
  it from the newest wind sample (measured on the skill cases, not shipped: docs/skill.md).
  The process is Markov, so given a member's mean and
  sigma the present sample is all the window says about its future: the exact conditional
  law is ``u(0) ~ N(a_l u_obs, 1 - a_l^2)``, ``u_obs = (v_newest - m_j) / sigma_j``,
  ``a_l = exp(-lag / T)`` over the sample's age (:func:`member_draws`). A stationary start
  forgets the gust now blowing and so widens the members over the first few time scales;
- **antithetic pairs** (``member_sampling: antithetic``, shipped): random members 1, 2 / 3, 4
  / ... mirror each other's Gauss-Markov normals and mean offset and share the sigma, so their
  winds mirror about the estimated mean; the mean and sigma offsets are stratified over the
  pairs (:func:`symmetric_stratified_normals`). Each member keeps an independent draw's law;
  the tail accounts for the pairing (:func:`.tail.predictive_moments`);
- **seed**: :func:`situation_seed` (``ensemble_seed``, the look-ahead's index and the
  estimated statistics), so different situations draw independently and a replayed log
  draws the same members;
- **roll**: continues as the fitted sinusoid (eqs. 8-9, roll-rate wind at the model's hub
  height). While the fit is certain each member draws amplitude, period and phase within
  their standard errors (the phase error grows with the extrapolation); while it is
  uncertain (:meth:`RollEstimate.uncertain`) the phases are spread evenly over the whole
  cycle (stratified, random offset); member 0 uses the fitted values.

- **droop-stop branches** (a disengagement, ``extension_branches`` K > 1): whether the
  droop stops extend (stop rule 2) is decided around the moment Omega falls below Omega_DS,
  and a failure is a rare branch of the gusts there. Every random member runs to
  ``branch_lead_s`` before that moment and continues from its own state in K runs: its own
  wind and K - 1 continuations of its Gauss-Markov wind with fresh innovations
  (:func:`branch_winds`; :func:`blade_strike_ros.model.ensemble.run_branched`). The members'
  own runs are those of the unsplit ensemble; the contact guard counts all runs.

**Tail estimate** (:mod:`.tail`, ``ensemble_tail``): shipped, the Student-t predictive
distribution of the random members' minimum clearances (1..N-1: the mean-wind member 0 is
not a draw and is the most optimistic one; limited at contact, 0 m), recalibrated by
``ensemble_location_shift`` and ``ensemble_spread_inflation`` (EMOS), with the counting
estimate ``(k_0 + 1/2) / (N + 1)`` of the members that reach contact as a floor; or the
count ``(k + 1/2) / (N + 1)`` of the members below the criterion and the empirical quantile
(``count``: a GO needs k = 0 of N >= 5). The one-sided 90 % Clopper-Pearson upper bound of
k of N is reported beside it. **Decision**
(:func:`~blade_strike_ros.advisory.decision.decide_advisory`):
GO only when P <= ``max_risk`` and the ``decision_quantile`` of the members' minimum
clearances >= criterion + margin; NO-GO when P > ``max_risk`` or the quantile < criterion;
CAUTION between. ``predicted_min_clearance`` publishes that quantile.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.stats import beta

from blade_strike_ros.advisory.lookahead import EnsembleSummary, ModelInputs, Prediction
from blade_strike_ros.advisory.phase import RotorPhase
from blade_strike_ros.advisory.statistics import (
    RollEstimate,
    StatisticsSnapshot,
    WindEstimate,
)
from blade_strike_ros.advisory.tail import (
    MEMBER_SAMPLING,
    branch_strike_shares,
    counting_probability,
    ensemble_tail,
    marginal_extension,
)

#: Sample interval of the member wind histories [s] (T >= 0.5 s is resolved).
WIND_DT_S = 0.1
#: Largest roll amplitude a member may take (the simulator's limit) [rad].
MAX_ROLL_RAD = math.pi / 4
#: Where the random members' Gauss-Markov processes start (``ensemble_member_start``).
MEMBER_START = ("present", "stationary")


@dataclass(frozen=True)
class EnsembleRequest:
    """What a look-ahead needs to run an ensemble (pickled to the worker process).

    Attributes
    ----------
    statistics
        The estimates at the start.
    start_time_s
        Advisor time the look-ahead starts from (roll phase reference) [s].
    members
        N (>= 1; 1 = the mean-wind member only).
    seed
        Seed of this ensemble's draws.
    criterion_m, max_risk, quantile
        Decision settings (see the module doc).
    horizon_s
        Length of the drawn wind histories [s] (held after the end).
    mean_only
        Run only the mean-wind member and return a plain prediction (the mean-wind
        look-ahead of ``lookahead_mode: mean-wind``).
    time_budget_s
        Wall-clock budget [s] (the node: ``lookahead_period_s``): no member is started that
        would not finish within it (judged from the members so far); the summary then holds
        fewer members than requested and the advisor gives no GO on it. ``None`` (replay,
        studies): always all members, so a log always gives the same result.
    tail, spread_inflation, location_shift
        Tail estimator, its spread factor lambda and location shift delta
        (:func:`.tail.ensemble_tail`).
    """

    statistics: StatisticsSnapshot
    start_time_s: float
    members: int
    seed: int
    criterion_m: float
    max_risk: float
    quantile: float
    horizon_s: float = 40.0
    mean_only: bool = False
    time_budget_s: float | None = None
    tail: str = "student-t"
    spread_inflation: float = 1.0
    location_shift: float = 0.0
    extension_guard_rev: float = 0.0  # droop_extension_guard_rev (0: off)
    extension_branches: int = 1  # droop_extension_branches (1: no split)
    parameter_draws: str = "point"  # ensemble_parameter_draws (point | posterior)
    branch_lead_s: float = 2.0  # droop_extension_branch_lead_s
    member_sampling: str = "independent"  # ensemble_member_sampling (independent | antithetic)
    member_start: str = "stationary"  # ensemble_member_start (present | stationary)

    def run(self, model: Any, phase: RotorPhase, inputs: ModelInputs) -> Prediction:
        """Run this ensemble on ``model`` (:func:`run_ensemble`); the look-ahead runners call it."""
        return run_ensemble(model, phase, inputs, self)


def situation_seed(base: int, index: int, statistics: StatisticsSnapshot) -> int:
    """Seed of one look-ahead's draws: ``ensemble_seed``, the look-ahead's index and the
    estimated statistics it draws from, mixed by :class:`numpy.random.SeedSequence`.

    A seed from the index alone (``seed + i``) gives *every* situation whose verdict is read
    at the same look-ahead (e.g. each skill case's rotor start) the same member noise, so the
    ensembles' sampling errors are one draw shared by all of them, not independent draws
    (measured: docs/skill.md). With the statistics mixed in, different situations draw
    independently, while the same inputs (a replayed log) still give the same members.

    Parameters
    ----------
    base
        ``ensemble_seed`` (>= 0).
    index
        Number of look-aheads started before this one (>= 0).
    statistics
        The estimates the members are drawn from (their float bits are the entropy).

    Returns
    -------
    int
        A seed in [0, 2^31).
    """
    words = [int(base), int(index)]
    values: list[float] = []
    if statistics.wind is not None:
        w = statistics.wind
        values += [*w.mean_m_s, *w.sigma_m_s, w.time_scale_s, w.span_s]
    if statistics.roll is not None:
        r = statistics.roll
        values += [r.amplitude_rad, r.period_s, r.phase_rad, r.t_ref_s]
    for v in np.asarray(values, dtype="<f8").view("<u4"):
        words.append(int(v))
    return int(np.random.SeedSequence(words).generate_state(1)[0]) % (2**31)


def probability_below(k: int, n: int) -> float:
    """Jeffreys-smoothed estimate of P(below criterion) from k of n members."""
    return counting_probability(k, n)


def clopper_pearson_upper(k: int, n: int, confidence: float = 0.9) -> float:
    """One-sided Clopper-Pearson upper bound of a binomial proportion."""
    if k >= n:
        return 1.0
    return float(beta.ppf(confidence, k + 1, n - k))


def member_winds(wind: WindEstimate, members: int, horizon_s: float,
                 rng: np.random.Generator, posterior: bool = False,
                 sampling: str = "independent", start: str = "stationary",
                 start_time_s: float | None = None) -> np.ndarray:
    """Wind histories of the members, (members, n, 3) ship frame [m/s]; member 0 the mean.

    Random members (:func:`member_draws`): each draws its own mean, sigma and time scale per
    axis (:func:`member_parameters`), then a stationary Gauss-Markov history with them
    (:mod:`blade_strike_ros.model.turbulence`, exact recursion ``a = exp(-dt/T)``).
    """
    return member_draws(wind, members, horizon_s, rng, posterior, sampling, start, start_time_s).winds


@dataclass(frozen=True)
class MemberDraws:
    """The members' wind histories and what they were drawn from (for branch continuations).

    Attributes
    ----------
    winds
        (members, n, 3) ship-frame wind [m/s], member 0 the mean.
    unit
        (members - 1, n, 3) unit-variance Gauss-Markov histories of the random members.
    means, sigmas, time_scales_s
        (members - 1, 3) each random member's drawn mean [m/s], sigma [m/s] and time scale
        T [s] per axis.
    """

    winds: np.ndarray
    unit: np.ndarray
    means: np.ndarray
    sigmas: np.ndarray
    time_scales_s: np.ndarray


def antithetic_pairs(n_random: int, sampling: str) -> int:
    """Number of antithetic pairs among ``n_random`` random members (members 1, 2 / 3, 4 /
    ...; an odd last member is independent): ``n_random // 2`` for ``antithetic``, else 0.
    """
    if sampling not in MEMBER_SAMPLING:
        raise ValueError(f"member sampling {sampling!r}, expected one of {MEMBER_SAMPLING}")
    return max(0, int(n_random)) // 2 if sampling == "antithetic" else 0


def paired_normals(rng: np.random.Generator, n_random: int, shape: tuple[int, ...],
                   antithetic: bool) -> np.ndarray:
    """Standard normals ``(n_random, *shape)``: independent, or antithetic pairs.

    Antithetic (Hammersley and Morton 1956; e.g. Glasserman, *Monte Carlo Methods in
    Financial Engineering*, 2004, section 4.2): random member 2j+1 takes minus the normals
    of member 2j (j < n_random // 2), an odd last member its own. Every member is still
    exactly N(0, 1) per element (its marginal is the independent one), and the two members
    of a pair are exchangeable; the mean of a pair of any odd functional of the normals is
    exact, and that of a monotone one has a smaller variance than two independent draws'.
    """
    if not antithetic:
        return rng.standard_normal((n_random, *shape))
    p = n_random // 2
    z = rng.standard_normal((p + n_random % 2, *shape))
    out = np.empty((n_random, *shape))
    out[0:2 * p:2] = z[:p]
    out[1:2 * p:2] = -z[:p]
    if n_random % 2:
        out[-1] = z[p]
    return out


def symmetric_stratified_normals(rng: np.random.Generator, n_random: int, columns: int,
                                 mirror: bool = True) -> np.ndarray:
    """Standard normals ``(n_random, columns)`` of a symmetric Latin hypercube over pairs.

    Each column (a low-order driver: one axis of the members' mean or sigma offset) is
    stratified over the p = n_random // 2 pairs (Latin hypercube: McKay, Beckman and Conover,
    Technometrics 21, 1979; symmetric: Ye, Li and Sudjianto, J. Stat. Plan. Inference 90,
    2000). ``mirror`` (a location driver, the mean offset): pair j takes ``+-|z_j|`` with
    ``|z_j|`` the half-normal quantile of ``(pi_j + U_j) / p`` (pi a random permutation of the
    strata, U uniform) and a random sign; not ``mirror`` (a scale driver, the sigma offset,
    which must not flip with the gusts): both members of pair j take ``z_j``, the normal
    quantile of ``(pi_j + U_j) / p``. An odd last member draws its own N(0, 1). So each member
    is marginally exactly N(0, 1), and the pairs cover the driver's distribution evenly
    instead of clustering (the members' mean offsets no longer all fall on one side by chance).
    """
    from scipy.stats import norm

    p = n_random // 2
    out = np.empty((n_random, columns))
    if p:
        u = (np.argsort(rng.random((columns, p)), axis=1) + rng.random((columns, p))) / p
        u = np.clip(u, 1e-12, 1.0 - 1e-12).T  # (p, columns)
        if mirror:
            z = norm.ppf(0.5 + 0.5 * u) * np.where(rng.random((p, columns)) < 0.5, -1.0, 1.0)
            out[0:2 * p:2], out[1:2 * p:2] = z, -z
        else:
            z = norm.ppf(u)
            out[0:2 * p:2], out[1:2 * p:2] = z, z
    if n_random % 2:
        out[-1] = rng.standard_normal(columns)
    return out


def member_parameters(wind: WindEstimate, n_random: int, rng: np.random.Generator,
                      posterior: bool = False,
                      antithetic: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each random member's (mean, sigma, T) per axis, each (n_random, 3).

    Default (``ensemble_parameter_draws: point``): mean ~ N(m, se_m), sigma ~ N(sigma,
    se_sigma) clipped at 0, T the point estimate (:mod:`.statistics`). ``posterior`` (and a
    window posterior, :attr:`WindEstimate.posterior`): draws from it, so the members' spread
    holds the whole uncertainty of the parameters (a predictive distribution that integrates
    it: the mean's error grows with T and shrinks with the window, sigma's and T's errors
    likewise); an axis without one (no turbulence) keeps its estimated mean, sigma 0.
    """
    mean = np.asarray(wind.mean_m_s, dtype=float)
    scale = float(np.clip(wind.time_scale_s, 0.05, 600.0))
    means = np.empty((n_random, 3))
    sigmas = np.empty((n_random, 3))
    scales = np.full((n_random, 3), scale)
    if not posterior or wind.posterior is None:
        if antithetic:  # stratified over the pairs; mean offsets +-z, sigma shared by a pair
            z_mean = symmetric_stratified_normals(rng, n_random, 3)
            z_sigma = symmetric_stratified_normals(rng, n_random, 3, mirror=False)
        else:
            z_mean = rng.standard_normal((n_random, 3))
            z_sigma = rng.standard_normal((n_random, 3))
        means[:] = mean + np.asarray(wind.mean_stderr_m_s) * z_mean
        sigmas[:] = np.clip(np.asarray(wind.sigma_m_s)
                            + np.asarray(wind.sigma_stderr_m_s) * z_sigma, 0.0, None)
        return means, sigmas, scales
    for axis, post in enumerate(wind.posterior):
        if post is None:
            means[:, axis], sigmas[:, axis] = mean[axis], 0.0
            continue
        means[:, axis], sigmas[:, axis], scales[:, axis] = post.draw(rng, n_random)
    return means, sigmas, scales


def member_draws(wind: WindEstimate, members: int, horizon_s: float,
                 rng: np.random.Generator, posterior: bool = False,
                 sampling: str = "independent", start: str = "stationary",
                 start_time_s: float | None = None) -> MemberDraws:
    """:func:`member_winds` with what they were drawn from (:class:`MemberDraws`).

    ``sampling`` (``ensemble_member_sampling``): ``independent`` draws, or ``antithetic``
    pairs of random members (1, 2 / 3, 4 / ...): the second of a pair takes minus the first's
    standard normals of the Gauss-Markov history (its stationary start and every
    innovation, so with the same T its unit history is exactly minus the first's) and of its
    mean offset, and the same sigma, so a pair's two winds mirror each other about the
    estimated mean (the pair's mean of a functional linear in the wind is exact); the mean
    and sigma offsets are also stratified over the pairs
    (:func:`symmetric_stratified_normals`; with ``posterior`` draws only the histories are
    paired). Each member keeps exactly the marginal distribution of an independent draw;
    what changes is their joint draw, which :func:`.tail.predictive_moments` accounts for.

    ``start`` (``ensemble_member_start``): ``stationary``, each unit history starts from
    ``u_0 ~ N(0, 1)``; ``present``, from the newest sample ``wind.latest_m_s`` (taken at
    ``wind.latest_time_s``; ``start_time_s`` is the look-ahead's start, the sample's age is
    the lag): member j's unit start is ``a_l u_obs + sqrt(1 - a_l^2) z``, ``u_obs = (v_newest
    - m_j) / sigma_j``, ``a_l = exp(-lag / T_j)``, z its first normal (the exact conditional
    law of a Gauss-Markov process given its value ``lag`` earlier: Gillespie 1996), so at lag
    0 every random member starts at the wind now blowing and relaxes to its own mean over its
    time scale. An axis whose drawn sigma is 0, or an estimate without a newest sample, starts
    stationary. An antithetic pair stays symmetric about its common conditional mean path.
    """
    from scipy.signal import lfilter

    mean = np.asarray(wind.mean_m_s)
    n_random = members - 1
    times_n = math.ceil(horizon_s / WIND_DT_S - 1e-9) + 1
    out = np.empty((members, times_n, 3))
    out[0] = mean
    if n_random <= 0:
        empty = np.empty((0, 3))
        return MemberDraws(out, np.empty((0, times_n, 3)), empty, empty, empty)
    if start not in MEMBER_START:
        raise ValueError(f"member start {start!r}, expected one of {MEMBER_START}")
    antithetic = antithetic_pairs(n_random, sampling) > 0
    means, sigmas, scales = member_parameters(wind, n_random, rng, posterior, antithetic)
    observed = None  # (n_random, 3) unit deviation of the newest sample from each member's mean
    lag = 0.0
    if start == "present" and wind.latest_m_s is not None:
        dev = np.asarray(wind.latest_m_s, dtype=float)[None, :] - means
        safe = np.where(sigmas > 0.0, sigmas, 1.0)
        observed = np.where(sigmas > 0.0, dev / safe, 0.0)
        if start_time_s is not None and wind.latest_time_s is not None:
            lag = max(0.0, float(start_time_s) - float(wind.latest_time_s))
    # unit-variance stationary Gauss-Markov per member and axis, each with its own T (the
    # exact recursion of model/turbulence.py: u_0 ~ N(0, 1), u_k = a u_{k-1} + sqrt(1-a^2) xi)
    noise = paired_normals(rng, n_random, (3, times_n), antithetic)
    u = np.empty((n_random, times_n, 3))
    for j in range(n_random):
        for axis in range(3):
            a = math.exp(-WIND_DT_S / float(scales[j, axis]))
            xi = noise[j, axis].copy()
            if observed is not None and sigmas[j, axis] > 0.0:
                a_lag = math.exp(-lag / float(scales[j, axis]))
                xi[0] = a_lag * observed[j, axis] + math.sqrt(max(0.0, 1.0 - a_lag * a_lag)) * xi[0]
            xi[1:] *= math.sqrt(max(0.0, 1.0 - a * a))
            u[j, :, axis] = lfilter([1.0], [1.0, -a], xi)
    out[1:] = means[:, None, :] + sigmas[:, None, :] * u
    return MemberDraws(out, u, means, sigmas, scales)


def branch_winds(draws: MemberDraws, split_time_s: float, branches: int,
                 rng: np.random.Generator) -> np.ndarray:
    """Fresh continuations of the random members' winds after ``split_time_s``.

    Each continuation equals its member's history up to the last wind sample at or before
    the split, then continues the member's unit Gauss-Markov process from there with fresh
    innovations (exact recursion ``u_{k+1} = a u_k + sqrt(1 - a^2) xi``, ``a = exp(-dt/T)``
    with the member's own T per axis) and the member's own drawn mean and sigma: a draw of
    the member's future given its past.

    Returns
    -------
    numpy.ndarray
        (members - 1, branches, n, 3) ship-frame wind [m/s].
    """
    u = draws.unit
    n_random, n, _ = u.shape
    k0 = int(np.clip(math.floor(split_time_s / WIND_DT_S + 1e-9), 0, n - 1))
    a = np.exp(-WIND_DT_S / draws.time_scales_s)[:, None, :]  # (members - 1, 1, 3)
    b = np.sqrt(np.clip(1.0 - a * a, 0.0, None))
    cont = np.empty((n_random, branches, n, 3))
    cont[:, :, :k0 + 1] = u[:, None, :k0 + 1]
    xi = rng.standard_normal((n_random, branches, n - k0 - 1, 3))
    for j in range(k0 + 1, n):
        cont[:, :, j] = a * cont[:, :, j - 1] + b * xi[:, :, j - k0 - 1]
    return draws.means[:, None, None, :] + draws.sigmas[:, None, None, :] * cont


def member_rolls(roll: RollEstimate | None, start_time_s: float, members: int, horizon_s: float,
                 hub_height_m: float, rng: np.random.Generator,
                 antithetic: bool = False) -> tuple[list[Any], str]:
    """Roll of each member (``ShipRoll`` from the look-ahead start, or ``None`` = held) and
    how the phases were spread (``"none"``, ``"fitted"``, ``"uniform"``); ``antithetic``:
    the normals of phase, amplitude and period in pairs (:func:`paired_normals`).
    """
    from blade_strike_ros.model.environment import ShipRoll

    if roll is None:
        return [None] * members, "none"
    phase0 = roll.phase_at(start_time_s)
    uncertain = roll.uncertain(start_time_s, horizon_s)
    out: list[Any] = [ShipRoll(min(roll.amplitude_rad, MAX_ROLL_RAD), roll.period_s, phase0,
                               hub_height_m)]
    n_random = members - 1
    if n_random <= 0:
        return out, "uniform" if uncertain else "fitted"
    if uncertain:
        phases = 2.0 * math.pi * (np.arange(n_random) + rng.uniform()) / n_random
        rng.shuffle(phases)
    else:
        phases = (phase0 + roll.phase_stderr_at(start_time_s)
                  * paired_normals(rng, n_random, (), antithetic))
    amps = np.clip(roll.amplitude_rad + roll.amplitude_stderr_rad
                   * paired_normals(rng, n_random, (), antithetic), 0.0, MAX_ROLL_RAD)
    periods = np.clip(roll.period_s + roll.period_stderr_s
                      * paired_normals(rng, n_random, (), antithetic),
                      0.5 * roll.period_s, 2.0 * roll.period_s)
    for a, p, ph in zip(amps, periods, phases):
        out.append(ShipRoll(float(a), float(p), float(ph % (2.0 * math.pi)), hub_height_m))
    return out, "uniform" if uncertain else "fitted"


def _branches(model: Any, phase: RotorPhase, inputs: ModelInputs, request: EnsembleRequest,
              draws: MemberDraws, times: np.ndarray) -> tuple[float | None, list[list[Any]]]:
    """Split time and per member the extra branch winds (anemometer histories from now).

    Only when ``request.extension_branches`` > 1, the model runs batched members with
    branches (``branch_split_time_s``) and the rest of the phase falls below Omega_DS (a
    disengagement); member 0 (the mean wind, no gusts) gets no extra branch. The branch
    draws come from their own generator (seeded from the request's seed), so the members'
    own winds and rolls are those of an ensemble without branches.
    """
    from blade_strike_ros.model.wind_history import WindHistory

    locate = getattr(model, "branch_split_time_s", None)
    n = draws.winds.shape[0]
    if request.extension_branches <= 1 or request.mean_only or n < 2 or locate is None:
        return None, []
    split = locate(phase, inputs, request.branch_lead_s)
    if split is None:
        return None, []
    rng = np.random.default_rng([int(request.seed), 1])
    cont = branch_winds(draws, float(split), int(request.extension_branches) - 1, rng)
    extra: list[list[Any]] = [[]]
    extra.extend([WindHistory(times, b) for b in member] for member in cont)
    return float(split), extra


def run_ensemble(model: Any, phase: RotorPhase, inputs: ModelInputs,
                 request: EnsembleRequest) -> Prediction:
    """Run the ensemble of ``request`` on ``model`` (a copy; it is not changed).

    ``model`` must offer ``predict(phase, inputs, wind=WindHistory | None,
    roll=ShipRoll | None)``; a ``predict_members(phase, inputs, winds, rolls)`` returning one
    :class:`Prediction` per member is used when present (a batched stepper).

    Raises
    ------
    ValueError
        When the request has no wind estimate (the core never starts one then).
    """
    from blade_strike_ros.model.wind_history import WindHistory

    stats = request.statistics
    if stats.wind is None:
        raise ValueError("ensemble: no wind statistics yet")
    n = 1 if request.mean_only else max(1, int(request.members))
    rng = np.random.default_rng(int(request.seed))
    draws = member_draws(stats.wind, n, request.horizon_s, rng,
                         posterior=request.parameter_draws == "posterior",
                         sampling=request.member_sampling, start=request.member_start,
                         start_time_s=request.start_time_s)
    winds_arr = draws.winds
    hub = float(getattr(model, "hub_height_m", 0.0) or 0.0)
    rolls, spread = member_rolls(stats.roll, request.start_time_s, n, request.horizon_s, hub, rng,
                                 antithetic=antithetic_pairs(n - 1, request.member_sampling) > 0)
    times = WIND_DT_S * np.arange(winds_arr.shape[1])
    winds = [WindHistory(times, winds_arr[i]) for i in range(n)]
    batched = getattr(model, "predict_members", None)
    # with a batched stepper, members run a chunk (one per core) at a time, so the budget
    # can stop between chunks as it does between single members
    chunk = max(1, os.cpu_count() or 1) if batched is not None else 1
    split, extra = _branches(model, phase, inputs, request, draws, times)

    def run_chunk(lo: int, hi: int) -> list[Prediction]:
        ws, rs = winds[lo:hi], rolls[lo:hi]
        if batched is not None and split is not None:
            return list(batched(phase, inputs, ws, rs, branch_winds=extra[lo:hi], split_time_s=split))
        if batched is not None:
            return list(batched(phase, inputs, ws, rs))
        return [model.predict(phase, inputs, wind=w, roll=r) for w, r in zip(ws, rs)]

    if request.time_budget_s is None:
        preds = run_chunk(0, n)
    else:
        preds = []
        # a member split into branches costs about its number of runs (member 0: one)
        cost = np.cumsum([0] + [1 + len(extra[i]) if split is not None else 1 for i in range(n)])
        start = time.perf_counter()
        while len(preds) < n:
            done = len(preds)
            step = min(chunk, n - done)
            if done:
                per_run = (time.perf_counter() - start) / cost[done]
                if per_run * cost[done + step] > request.time_budget_s:
                    break  # the next chunk would not finish within the budget
            preds.extend(run_chunk(done, done + step))
        n = len(preds)
    clear = np.array([p.min_clearance_m for p in preds], dtype=float)
    if not np.all(np.isfinite(clear)):
        bad = int(np.count_nonzero(~np.isfinite(clear)))
        raise FloatingPointError(f"ensemble: {bad} of {n} members gave a non-finite clearance")
    mean_pred = preds[0]
    if request.mean_only:
        return Prediction(mean_pred.min_clearance_m, mean_pred.time_of_min_s, mean_pred.strike,
                          mean_pred.horizon_s)
    k = int(np.count_nonzero(clear < request.criterion_m))
    waits = np.array([p.droop_extension_wait_s for p in preds], dtype=float)
    marginal = marginal_extension(waits, float(getattr(model, "droop_stop_speed_rad_s", 0.0) or 0.0),
                                  request.extension_guard_rev)
    branch_sets = tuple(tuple(p.branch_clearances_m) for p in preds) if split is not None else None
    tail = ensemble_tail(clear, request.criterion_m, request.quantile, request.tail,
                         request.spread_inflation, location_shift=request.location_shift,
                         marginal=marginal, branches=branch_sets,
                         pairs=antithetic_pairs(n - 1, request.member_sampling))
    shares = (branch_strike_shares(clear[1:], branch_sets[1:]) if branch_sets is not None and n > 1
              else [])
    q = tail.quantile_clearance_m
    # time of the minimum: of the member closest to the quantile
    closest = preds[int(np.argmin(np.abs(clear - q)))]
    summary = EnsembleSummary(
        members=n, requested=int(request.members), below=k, probability_below_criterion=tail.probability_below,
        probability_upper_90=clopper_pearson_upper(k, n), quantile=request.quantile,
        quantile_clearance_m=q, mean_member_clearance_m=float(clear[0]),
        lowest_clearance_m=float(clear.min()), criterion_m=request.criterion_m,
        max_risk=request.max_risk, wind_mean_m_s=stats.wind.mean_m_s,
        wind_sigma_m_s=stats.wind.sigma_m_s, wind_time_scale_s=stats.wind.time_scale_s,
        roll_phase_spread=spread, member_clearances_m=tuple(float(c) for c in clear),
        member_extension_waits_s=tuple(float(w) for w in waits),
        marginal_extension_members=int(np.count_nonzero(marginal)),
        branch_clearances_m=branch_sets if branch_sets is not None else (),
        split_time_s=split, branch_strike_fraction=float(np.mean(shares)) if shares else 0.0,
        member_sampling=request.member_sampling,
        member_model=str(getattr(model, "member_model_for", lambda _phase: "full")(phase)),
    )
    return Prediction(q, closest.time_of_min_s, q <= 0.0, mean_pred.horizon_s,
                      ensemble=summary)
