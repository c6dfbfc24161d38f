"""Tail of the ensemble's minimum clearances: P(below criterion) and the decision quantile.

N members are N draws of the minimum clearance of the rest of the engagement. The advisor
needs two numbers from them (issue 11, point 4): the probability that the minimum goes below
the criterion and a low quantile of the minimum. Two estimators:

``count`` (the first ensemble advisor)
    ``P = (k + 1/2) / (N + 1)`` from k of N members below the criterion (posterior mean
    under the Jeffreys prior) and the empirical quantile. With N = 6 it takes 7 values only;
    the 10 % quantile is an interpolation between the two lowest members, and nothing beyond
    the lowest member is ever seen.
``student-t`` (shipped)
    The **predictive** distribution of one more draw from a normal population whose mean
    and variance are estimated from the N members (the reference-prior posterior predictive;
    e.g. Gelman et al., *Bayesian Data Analysis*, 3rd ed., section 3.2, or the classical
    prediction interval): ``(x_new - xbar) / (s sqrt(1 + 1/N)) ~ t_{N-1}``. So::

        P = F_t,N-1((c - xbar) / (lambda s sqrt(1 + 1/N)))
        q_p = xbar + lambda s sqrt(1 + 1/N) F^-1_t,N-1(p)

    It uses the spread of all members (not only whether they cross), so it extrapolates past
    the lowest member and its P is continuous; the ``t`` (not normal) factor is the sampling
    uncertainty of ``xbar`` and ``s`` from N members, no free constant.

    Recalibration (ensemble model output statistics, EMOS: Gneiting, Raftery, Westveld and
    Goldman, Mon. Wea. Rev. 133, 1098-1118, 2005): when the members are known to be biased
    or too narrow against the truth, the location becomes ``xbar - delta s`` and the scale
    ``lambda s sqrt(1 + 1/N)``; ``delta`` (``ensemble_location_shift``) and ``lambda``
    (``ensemble_spread_inflation``) are fitted by maximum likelihood of the truths on one
    half of the skill cases and judged on the other (``docs/skill.md``); 0 and 1 = the
    theory.

    Two guards, for what a normal tail cannot represent:

    - the members are limited at ``floor_m`` (0 m, contact) first: below contact the linear
      model (no ground, no fuselage contact) has no meaning, and a member whose droop stops
      failed to extend (paper, stop rule 2 and conclusion 5) hangs metres down; its depth
      must not blow up ``s``, only count as a strike;
    - the minimum clearance of a rotor whose droop stops may or may not extend is not one
      normal population but two: when any member reaches contact (a strike in that member),
      P is at least the counting estimate of the struck members, ``(k_0 + 1/2) / (N + 1)``,
      and the quantile at most the empirical one. (Guarding on every member below the
      criterion instead would bias P high for a plain normal population: with 6 members and
      a true P of 0.115, the mean estimate would be 0.19.)
    - a disengagement's members may be split into branches before Omega_DS
      (``droop_extension_branches``, :mod:`.ensemble`): the Student-t body stays the members'
      own runs, and the contact guard counts over all runs (members and branches).

**Antithetic members** (``ensemble_member_sampling: antithetic``, :mod:`.ensemble`): the
random members come in pairs whose normals are mirrored, so they are not N independent draws
and the iid formulas above are wrong for them (the sample variance of pairs with correlation
rho < 0 overstates sigma^2 and the spread of ``xbar`` is no longer ``sigma^2 / N``).
:func:`predictive_moments` uses the pair structure instead: from the total sum of squares A
and the within-pair sum B = sum_j (x_j - x_j')^2 / 2 of p pairs among n members, the method
of moments gives unbiased estimates of the marginal variance and the pair covariance c,
``sigma^2 = (A - 2B/n) / (n - 1 - 2p/n)`` and ``c = sigma^2 - B/p``; then
``var(xbar) = (n sigma^2 + 2 p c) / n^2`` and the predictive scale is
``sqrt(sigma^2 + var(xbar))`` (iid: ``s sqrt(1 + 1/n)``). The degrees of freedom of the t are
those of sigma^2 by Satterthwaite's approximation (within-pair part p, the rest n - 1 - p):
when a pair's members mirror each other (rho near -1) the second member adds nothing about the
spread, and the t widens accordingly. With independent members (p = 0) everything reduces to
the iid formulas above, bit for bit.

**Member 0 is not a draw.** The ensemble's member 0 runs the estimated mean wind without
turbulence (issue 11: the mean-wind member is always included); the others are random draws.
Gusts lower the minimum clearance, so member 0 is systematically the most optimistic member
(at 31.5 kn from 60 deg with 25 % turbulence: 0.80 m against a mean of 0.35 m over the draws):
counted as a draw it pulls the mean up and misstates the spread. :func:`ensemble_tail` therefore
estimates the Student-t tail from members 1..N-1 only, and member 0 enters only the contact
guard. (On the skill cases this alone brought the share of truths below the predictive 10 %
quantile from 0.19 to 0.11; docs/skill.md.)

All functions are pure (no state); :mod:`.ensemble` calls :func:`ensemble_tail`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.stats import t as student_t

#: Tail estimators ``ensemble_tail`` may name.
TAIL_METHODS = ("student-t", "count")
#: How the random members are sampled (``ensemble_member_sampling``; :mod:`.ensemble`).
MEMBER_SAMPLING = ("independent", "antithetic")
#: Members are limited at this clearance before the tail is estimated [m] (contact).
FLOOR_M = 0.0
#: Version of :func:`ensemble_tail` (stored with cached skill cases): 1 = every member in the
#: Student-t tail, 2 = the mean-wind member 0 left out of it, 3 = droop-stop branches counted
#: as runs in the contact guard, 4 = antithetic pairs (:func:`predictive_moments`).
TAIL_VERSION = 4


@dataclass(frozen=True)
class TailEstimate:
    """What the decision needs from the members.

    Attributes
    ----------
    probability_below
        Estimated P(minimum clearance < criterion).
    quantile_clearance_m
        The decision quantile of the minimum clearance [m].
    method
        ``student-t`` or ``count``.
    location_m, scale_m
        The predictive location ``xbar - delta s`` and scale ``lambda s sqrt(1 + 1/N)`` of
        the limited members [m] (``count``: ``xbar`` and ``s sqrt(1 + 1/N)``, for the record).
    """

    probability_below: float
    quantile_clearance_m: float
    method: str
    location_m: float
    scale_m: float


def counting_probability(k: int, n: int) -> float:
    """Jeffreys-smoothed estimate ``(k + 1/2) / (n + 1)`` of P(below) from k of n members."""
    if n < 1 or not 0 <= k <= n:
        raise ValueError(f"counting_probability: need 0 <= k <= n, n >= 1 (got k={k}, n={n})")
    return (k + 0.5) / (n + 1.0)


def predictive_moments(x: np.ndarray, pairs: int = 0) -> tuple[float, float, float, float]:
    """Mean, marginal standard deviation, standard error of the mean and degrees of freedom
    of n member values whose first ``2 * pairs`` form antithetic pairs (0, 1), (2, 3), ...
    (the rest independent): see the module doc. ``pairs`` 0 (or too few values to separate
    the pair covariance: n - 1 - 2p/n <= 0): the iid ``(xbar, s, s / sqrt(n), n - 1)``.

    The estimates are moment estimates for any pair-exchangeable population (no normality
    needed; sigma^2 and c are unbiased, var(xbar) is limited at 0); the t degrees of freedom
    (Satterthwaite) are approximate.
    """
    x = np.asarray(x, dtype=float).ravel()
    n = int(x.size)
    mean = float(x.mean())
    if n < 2:
        return mean, 0.0, 0.0, 0.0
    p = max(0, min(int(pairs), n // 2))
    denom = n - 1.0 - 2.0 * p / n
    if p == 0 or denom <= 0.0:
        s = float(x.std(ddof=1))
        return mean, s, s / math.sqrt(n), float(n - 1)
    a = float(np.sum((x - mean) ** 2))
    b = 0.5 * float(np.sum((x[0:2 * p:2] - x[1:2 * p:2]) ** 2))
    v_within = b / (2.0 * p)  # sigma^2 (1 - rho) / 2, from p pair differences
    var = (a - 2.0 * b / n) / denom  # > 0: a >= b (a holds the within-pair sum)
    c = var - b / p  # the pair covariance (unbiased; may stray below -var by chance)
    var_mean = max(0.0, (n * var + 2.0 * p * c) / (n * n))
    rest = n - 1 - p
    v_rest = max(0.0, var - v_within)
    if var <= 0.0:
        dof = float(n - 1)
    else:
        den = v_within ** 2 / p + (v_rest ** 2 / rest if rest > 0 else 0.0)
        dof = float(np.clip(var * var / den, 1.0, n - 1)) if den > 0.0 else float(n - 1)
    return mean, math.sqrt(var), math.sqrt(var_mean), dof


def ensemble_tail(member_clearances_m: np.ndarray | list[float] | tuple[float, ...],
                  criterion_m: float, quantile: float, method: str = "student-t",
                  spread_inflation: float = 1.0, floor_m: float = FLOOR_M,
                  location_shift: float = 0.0,
                  marginal: np.ndarray | list[bool] | tuple[bool, ...] | None = None,
                  branches: tuple[tuple[float, ...], ...] | None = None,
                  pairs: int = 0, contact_guard: bool = True) -> TailEstimate:
    """:func:`tail_estimate` of an ensemble whose member 0 is the mean-wind member.

    ``student-t``: the tail of the random members 1..N-1 (with at least 2 of them), a strike
    in member 0 counting in the contact guard; ``count``: all N members, as the first
    ensemble advisor. Arguments as :func:`tail_estimate`; ``marginal`` (N flags, ``student-t``
    only): members whose droop stops extended only late (stop rule 2,
    :func:`marginal_extension`) count in the contact guard as possible strikes; ``branches``
    (N tuples, ``student-t`` only): each member's extra branches from the split before the
    droop stops may extend (member 0's are ignored: the mean wind has no gusts to branch).
    The Student-t body stays that of the members' own winds (one draw each, as fitted).
    ``pairs``: antithetic pairs among the random members 1..N-1 (members 1, 2 / 3, 4 / ...;
    :func:`predictive_moments`).
    """
    x = np.asarray(member_clearances_m, dtype=float).ravel()
    if method == "count" or x.size < 3:
        return tail_estimate(x, criterion_m, quantile, method, spread_inflation, floor_m,
                             location_shift=location_shift)
    flags = np.zeros(x.size, bool) if marginal is None else np.asarray(marginal, bool).ravel()
    if flags.size != x.size:
        raise ValueError(f"ensemble_tail: {flags.size} marginal flags for {x.size} members")
    return tail_estimate(x[1:], criterion_m, quantile, method, spread_inflation, floor_m,
                         also_struck=int(x[0] <= floor_m or flags[0]), location_shift=location_shift,
                         flagged=int(np.count_nonzero(flags[1:] & (x[1:] > floor_m))),
                         branches=None if branches is None else tuple(tuple(b) for b in branches[1:]),
                         pairs=pairs, contact_guard=contact_guard)


def marginal_extension(waits_s: np.ndarray | list[float] | tuple[float, ...],
                       droop_stop_speed_rad_s: float, revolutions: float = 1.0) -> np.ndarray:
    """Which members' droop stops extended only after ``revolutions`` turns at Omega_DS.

    Stop rule 2 lets a droop stop extend only once its blade flaps above the stop angle. A
    blade that stays below it for a whole revolution at Omega_DS (``2 pi / Omega_DS``) is not
    held up by its 1/rev flapping any more: whether it still comes up before the rotor slows
    is a threshold event of the gusts, and the member that made it says little about the
    truth (paper, conclusion 5: a stop that fails to extend lets the blade flap to the
    ground). Such members count as possible strikes in the contact guard. ``revolutions``
    <= 0 (or no Omega_DS) turns the guard off (all False).
    """
    w = np.asarray(waits_s, dtype=float).ravel()
    if not (droop_stop_speed_rad_s > 0.0 and revolutions > 0.0):
        return np.zeros(w.size, bool)
    return w > revolutions * 2.0 * math.pi / droop_stop_speed_rad_s


def tail_estimate(clearances_m: np.ndarray | list[float] | tuple[float, ...], criterion_m: float,
                  quantile: float, method: str = "student-t", spread_inflation: float = 1.0,
                  floor_m: float = FLOOR_M, also_struck: int = 0,
                  location_shift: float = 0.0, flagged: int = 0,
                  branches: tuple[tuple[float, ...], ...] | None = None,
                  pairs: int = 0, contact_guard: bool = True) -> TailEstimate:
    """P(below criterion) and the decision quantile from the members' minimum clearances.

    Parameters
    ----------
    clearances_m
        Minimum clearance of each member [m] (N >= 1 finite values).
    criterion_m
        Clearance criterion [m].
    quantile
        Decision quantile in [0, 0.5] (0: the lowest member, with either method).
    method
        ``student-t`` (predictive tail, the default) or ``count`` (see the module doc).
    spread_inflation
        lambda >= 1 multiplying the predictive scale (``student-t`` only).
    floor_m
        Members are limited at this clearance first [m] (``student-t`` only; must be below
        the criterion).
    location_shift
        delta >= 0: the location moves down by delta member standard deviations
        (``student-t`` only).
    also_struck
        Further members at contact that are not in ``clearances_m`` (the mean-wind member),
        counted in the contact guard.
    flagged
        Members of ``clearances_m`` above contact that count in the contact guard as
        possible strikes (droop-stop extension marginal).
    branches
        Per member of ``clearances_m``, the minimum clearances of its extra branches (the
        member split before its droop stops may extend, :func:`ensemble_tail`; ``student-t``
        only). The contact guard then counts runs, not members: ``(k + 1/2) / (R + 1)`` of the
        k of all R runs (members and branches) at contact; each branch is a whole run in
        distribution, and on the skill cases the runs of one member are as different as those
        of different members (intra-member correlation of contact about 0, ``docs/skill.md``),
        so the runs count as independent draws. ``flagged`` members count their own run. The
        empirical quantile is that of all runs, each member weighing 1/N in total.
    pairs
        The first ``2 * pairs`` clearances are antithetic pairs (``student-t`` only; the
        location, scale and degrees of freedom of :func:`predictive_moments`).
    contact_guard
        False: no contact guard (the Student-t alone; for the skill study's comparison only,
        the advisor always guards).

    Raises
    ------
    ValueError
        Empty or non-finite clearances, an unknown method, a quantile outside [0, 0.5], an
        inflation below 1 or a floor not below the criterion.
    """
    x = np.asarray(clearances_m, dtype=float).ravel()
    if x.size == 0 or not np.all(np.isfinite(x)):
        raise ValueError("tail_estimate: need at least one finite member clearance")
    if method not in TAIL_METHODS:
        raise ValueError(f"tail_estimate: method {method!r}, expected one of {TAIL_METHODS}")
    if not 0.0 <= quantile <= 0.5:
        raise ValueError(f"tail_estimate: quantile {quantile!r}, expected [0, 0.5]")
    if not (math.isfinite(spread_inflation) and spread_inflation >= 1.0):
        raise ValueError(f"tail_estimate: spread_inflation {spread_inflation!r}, expected >= 1")
    if not (math.isfinite(location_shift) and location_shift >= 0.0):
        raise ValueError(f"tail_estimate: location_shift {location_shift!r}, expected >= 0")
    if not floor_m < criterion_m:
        raise ValueError(f"tail_estimate: floor_m {floor_m!r} must be below the criterion "
                         f"{criterion_m!r}")
    n = int(x.size)
    k = int(np.count_nonzero(x < criterion_m))
    p_count = counting_probability(k, n)
    if method == "count":  # the raw members, as the first ensemble advisor
        s_raw = float(x.std(ddof=1)) if n >= 2 else 0.0
        return TailEstimate(p_count, float(np.quantile(x, quantile)), method, float(x.mean()),
                            s_raw * math.sqrt(1.0 + 1.0 / n))
    x = np.maximum(x, floor_m)
    q_empirical = float(np.quantile(x, quantile))
    centre, s, se_mean, dof_t = predictive_moments(x, pairs)
    mean = centre - location_shift * s
    scale = spread_inflation * (s * math.sqrt(1.0 + 1.0 / n) if pairs <= 0
                                else math.sqrt(s * s + se_mean * se_mean))
    if n < 2 or scale <= 1e-12 * max(1.0, abs(mean)):
        # no spread to extrapolate from (one member, or all identical: steady wind): the
        # members are the answer (one member: the count, 1/4 or 3/4; a cut-short ensemble
        # gives no GO anyway, core.py)
        p = float(mean < criterion_m) if n >= 2 else p_count
        q = min(mean, q_empirical)
    else:
        p = float(student_t.cdf((criterion_m - mean) / scale, dof_t))
        q = float(mean + scale * student_t.ppf(quantile, dof_t)) if quantile > 0.0 else q_empirical
    struck = int(np.count_nonzero(x <= floor_m))
    runs = n
    if branches is not None:
        if len(branches) != n:
            raise ValueError(f"tail_estimate: {len(branches)} branch sets for {n} members")
        struck += sum(int(np.count_nonzero(np.asarray(b, dtype=float) <= floor_m)) for b in branches)
        runs += sum(len(b) for b in branches)
        q_empirical = min(q_empirical, weighted_quantile(x, branches, quantile, floor_m))
    struck += int(also_struck) + int(flagged)
    if struck > 0 and contact_guard:  # a second mode (a strike; droop stop failed to extend): at least the count
        total = runs + int(also_struck)
        p = max(p, counting_probability(min(struck, total), total))
        q = min(q, q_empirical)
    return TailEstimate(p, q, method, mean, scale)


def branch_strike_shares(clearances_m: np.ndarray, branches: tuple[tuple[float, ...], ...],
                         floor_m: float = FLOOR_M) -> list[float]:
    """Per member, the share of its branches (the member itself and its extra branches) at contact."""
    out = []
    for c, extra in zip(np.asarray(clearances_m, dtype=float), branches):
        b = np.asarray((c, *extra), dtype=float)
        out.append(float(np.count_nonzero(b <= floor_m)) / b.size)
    return out


def weighted_quantile(clearances_m: np.ndarray, branches: tuple[tuple[float, ...], ...], quantile: float,
                      floor_m: float = FLOOR_M) -> float:
    """The ``quantile`` of all branches (limited at ``floor_m``), each member's weighing 1/N in total.

    The lower empirical quantile of the mixture: the smallest branch value whose cumulative
    weight reaches ``quantile``.
    """
    values, weights = [], []
    n = len(branches)
    for c, extra in zip(np.asarray(clearances_m, dtype=float), branches):
        b = np.maximum(np.asarray((c, *extra), dtype=float), floor_m)
        values.extend(b.tolist())
        weights.extend([1.0 / (n * b.size)] * b.size)
    order = np.argsort(values)
    cum = np.cumsum(np.asarray(weights)[order])
    i = int(np.searchsorted(cum, quantile - 1e-12))
    return float(np.asarray(values)[order][min(i, order.size - 1)])
