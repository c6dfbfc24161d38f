"""Offline ensembles of whole engagements in turbulent wind (``simulate --ensemble``, envelopes).

Each member is one complete run along the rotor-speed profile through its own wind history,
drawn from :class:`~blade_strike_ros.model.turbulence.TurbulenceStatistics` with
:func:`~blade_strike_ros.model.turbulence.generate_ensemble`; member 0 is always the steady
mean wind. The ship's airwake (the settings' gust model) acts on the instantaneous wind.

How the tail is estimated from N members
----------------------------------------
- ``probability_below_criterion`` is the fraction ``k / N`` of members whose minimum
  clearance went below the criterion; ``probability_below_criterion_upper90`` is its
  one-sided 90 % Clopper-Pearson upper bound (``beta.ppf(0.9, k + 1, N - k)``), which is
  what N members can honestly exclude (with k = 0 it is ``1 - 0.1^(1/N)``: 13.4 % for N = 16).
- Quantiles of the member minima are the empirical ones with linear interpolation between
  order statistics (numpy's default); a p-quantile with p < 1/N is close to the sample
  minimum and is no better resolved than that.

All members run in one batch on the compiled ensemble stepper
(:func:`blade_strike_ros.model.ensemble.run_members`, threads over members; a member equals
its single run bit for bit), from one initial state: the static state for an engagement,
the steady response in the mean wind for a disengagement. They run with the single run's
model, or (``member_model="reduced"``/``"auto"``, the default of ``simulate --ensemble``)
with the reduced member of :mod:`blade_strike_ros.model.member_models` (8 modes, 10/3-ms
step, 8 stations: within 1 cm of the full model on the validation's cases and members, about
2.3x less CPU); the output's ``member_model`` says which. The cells of an ensemble envelope
(``envelope --ensemble``, :class:`TurbulentCells`) run on the member model of
:attr:`TurbulentCells.member_model` (the CLI's ``--member-model``, default ``auto`` as here).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.stats import beta

from blade_strike_ros.errors import ConfigError
from blade_strike_ros.model.environment import WindOverDeck
from blade_strike_ros.model.profiles import RotorSpeedProfile
from blade_strike_ros.model.simulator import BladeStrikeSimulator
from blade_strike_ros.model.turbulence import TurbulenceStatistics, generate_ensemble

#: Quantiles reported [fraction].
QUANTILES: tuple[float, ...] = (0.01, 0.05, 0.10, 0.50, 0.90)
#: Largest ensemble a command runs.
MAX_MEMBERS = 10_000


@dataclass(frozen=True)
class EnsembleRun:
    """Minima of every member of an ensemble.

    Attributes
    ----------
    min_clearance_m
        (N,) minimum blade-to-fuselage clearance per member [m]; member 0 = mean wind.
    max_downward_tip_deflection_m
        (N,) maximum downward tip deflection per member [m].
    criterion_m
        Clearance criterion [m].
    wall_time_s
        Integration time of all members [s] (kernel compilation excluded).
    compile_s
        Kernel load/compile time [s].
    member_model
        The members' discretisation (:func:`blade_strike_ros.model.member_models.describe`;
        empty when not recorded).
    """

    min_clearance_m: np.ndarray
    max_downward_tip_deflection_m: np.ndarray
    criterion_m: float
    wall_time_s: float
    compile_s: float
    member_model: dict[str, Any] = field(default_factory=dict)

    @property
    def members(self) -> int:
        """Number of members N."""
        return int(self.min_clearance_m.size)

    @property
    def below(self) -> int:
        """Members whose minimum clearance went below the criterion."""
        return int(np.count_nonzero(self.min_clearance_m < self.criterion_m))

    @property
    def probability_below_criterion(self) -> float:
        """Estimated probability of going below the criterion, ``k / N``."""
        return self.below / self.members

    @property
    def probability_upper90(self) -> float:
        """One-sided 90 % Clopper-Pearson upper bound of that probability."""
        k, n = self.below, self.members
        return 1.0 if k >= n else float(beta.ppf(0.9, k + 1, n - k))

    def quantile_m(self, p: float) -> float:
        """Empirical ``p``-quantile of the member minimum clearances [m]."""
        return float(np.quantile(self.min_clearance_m, p))

    def decision_index(self, max_risk: float) -> int:
        """0-based rank ``floor(max_risk N)`` of the order statistic that decides (see :meth:`decision_clearance_m`)."""
        return min(self.members - 1, int(math.floor(check_max_risk(max_risk) * self.members + 1e-9)))

    def decision_clearance_m(self, max_risk: float) -> float:
        """The clearance an ensemble cell is judged by [m].

        ``min(c_(j), c_mean)`` with ``c_(j)`` the ``j = floor(max_risk N) + 1``-th smallest
        member minimum and ``c_mean`` the mean-wind member's: it is above the criterion
        exactly when at most ``max_risk N`` members go below it (``k / N <= max_risk``) and
        the mean-wind member does not, so "safe = clearance > criterion" holds for ensemble
        cells as for steady ones.
        """
        ordered = np.sort(self.min_clearance_m)
        return float(min(ordered[self.decision_index(max_risk)], self.min_clearance_m[0]))

    def decision_tip_deflection_m(self, max_risk: float) -> float:
        """The member maximum downward tip deflection of the same rank from the top [m]."""
        ordered = np.sort(self.max_downward_tip_deflection_m)[::-1]
        return float(max(ordered[self.decision_index(max_risk)], self.max_downward_tip_deflection_m[0]))

    def safe(self, max_risk: float) -> bool:
        """Ensemble criterion: ``k / N <= max_risk`` and the mean-wind member above the criterion."""
        return bool(self.decision_clearance_m(max_risk) > self.criterion_m)

    def as_json(self, max_risk: float | None = None) -> dict[str, Any]:
        """The ``ensemble`` object of the command outputs."""
        out: dict[str, Any] = {
            "members": self.members,
            "includes_mean_member": True,
            "wall_time_s": self.wall_time_s,
            "compile_s": self.compile_s,
            "min_clearance_quantiles_m": {f"p{round(100 * p):02d}": self.quantile_m(p) for p in QUANTILES},
            "probability_below_criterion": self.probability_below_criterion,
            "probability_below_criterion_upper90": self.probability_upper90,
            "members_below_criterion": self.below,
            "criterion_m": self.criterion_m,
            "member_min_clearance_m": self.min_clearance_m,
            "member_max_downward_tip_deflection_m": self.max_downward_tip_deflection_m,
        }
        if self.member_model:
            out["member_model"] = self.member_model
        if max_risk is not None:
            out["max_risk"] = max_risk
            out["decision_clearance_m"] = self.decision_clearance_m(max_risk)
            out["safe"] = self.safe(max_risk)
        return out


@dataclass(frozen=True)
class TurbulentCells:
    """Envelope cells judged as ensembles in turbulent wind (``envelope/study --ensemble``).

    Each cell's statistics are :meth:`TurbulenceStatistics.from_wod` around the cell's steady
    wind; every cell uses the same ``seed`` (common random numbers: neighbouring cells differ
    by their wind, not by their draws). A cell's clearance is
    :meth:`EnsembleRun.decision_clearance_m`, so it is safe when at most ``max_risk`` of its
    members go below the criterion and its mean-wind member does not.

    ``member_model`` is the model every member of a cell runs on (the mean-wind member too):
    ``"full"`` (the setup's settings) or ``"reduced"`` (the validated reduced member,
    :func:`blade_strike_ros.model.member_models.member_settings`; docs/validation.md "Reduced
    member model"). It is the model *used*: ``envelope --member-model auto`` resolves to one of
    the two before the cells are built, so ``auto`` and ``reduced`` cells are the same cells.
    """

    members: int
    seed: int
    intensity: float
    time_scale_s: float = 2.0
    wander_sigma_rad: float = 0.0
    wander_time_scale_s: float = 20.0
    vertical_ratio: float = 1.0
    max_risk: float = 0.1
    member_model: str = "full"

    def __post_init__(self) -> None:
        check_members(self.members)
        check_max_risk(self.max_risk)
        if self.member_model not in ("full", "reduced"):
            raise ConfigError(f"member_model: expected 'full' or 'reduced' (the model used; resolve 'auto' with "
                              f"member_models.member_simulator first), got {self.member_model!r}",
                              field="member_model")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ConfigError(f"--seed: expected an integer >= 0, got {self.seed!r}")
        TurbulenceStatistics.from_intensity((0.0, 1.0, 0.0), self.intensity, self.time_scale_s,
                                            self.wander_sigma_rad, self.wander_time_scale_s, self.vertical_ratio)

    def statistics(self, wind: WindOverDeck) -> TurbulenceStatistics:
        """The statistics of a cell with steady wind ``wind``."""
        return TurbulenceStatistics.from_wod(wind, self.intensity, self.time_scale_s, self.wander_sigma_rad,
                                             self.wander_time_scale_s, self.vertical_ratio)

    def describe(self) -> dict[str, Any]:
        """JSON-ready parameters."""
        return {"members": self.members, "seed": self.seed, "intensity": self.intensity,
                "time_scale_s": self.time_scale_s, "wander_deg": math.degrees(self.wander_sigma_rad),
                "wander_time_scale_s": self.wander_time_scale_s, "vertical_ratio": self.vertical_ratio,
                "max_risk": self.max_risk, "member_model": self.member_model}


def run_cell(simulator: BladeStrikeSimulator, profile: RotorSpeedProfile, wind: WindOverDeck,
             cells: TurbulentCells, criterion_m: float) -> tuple[float, float]:
    """(decision clearance [m], decision tip deflection [m]) of one envelope cell (one thread).

    ``simulator`` is already on the cells' member model (built with the settings of
    :func:`blade_strike_ros.analysis.cases.case_settings`), so its members run as it is.
    """
    run = run_ensemble(simulator, profile, cells.statistics(wind), cells.members, cells.seed, criterion_m,
                       threads=1, member_model="full")
    return run.decision_clearance_m(cells.max_risk), run.decision_tip_deflection_m(cells.max_risk)


def check_members(members: int, option: str = "--ensemble") -> int:
    """Validate a member count (2..10000: the mean member plus at least one drawn)."""
    if isinstance(members, bool) or not isinstance(members, (int, np.integer)) or not 2 <= members <= MAX_MEMBERS:
        raise ConfigError(f"{option}: expected an integer in [2, {MAX_MEMBERS}] (members, the mean-wind one "
                          f"included), got {members!r}")
    return int(members)


def check_max_risk(max_risk: float, option: str = "--max-risk") -> float:
    """Validate an acceptable probability of going below the criterion (0..1)."""
    if not (math.isfinite(max_risk) and 0.0 <= max_risk <= 1.0):
        raise ConfigError(f"{option}: expected a probability in [0, 1], got {max_risk!r}")
    return float(max_risk)


def run_ensemble(
    simulator: BladeStrikeSimulator,
    profile: RotorSpeedProfile,
    stats: TurbulenceStatistics,
    members: int,
    seed: int,
    criterion_m: float,
    wind_dt_s: float = 0.05,
    threads: int | None = None,
    member_model: str = "full",
) -> EnsembleRun:
    """Run ``members`` whole engagements (or disengagements) through drawn wind histories.

    Parameters
    ----------
    simulator
        A prepared simulator (rotor, settings with the airwake gust, prescribed roll); not
        modified (each member runs on a copy).
    profile
        Rotor-speed profile; engaging from the static state, disengaging from the steady
        response in the mean wind.
    stats
        Wind statistics (ship frame); member 0 is their steady mean.
    members, seed
        Ensemble size (>= 2) and the seed of the draws (same seed, same result).
    criterion_m
        Clearance criterion [m].
    wind_dt_s
        Sample interval of the wind histories [s].
    threads
        Threads of the batch (default: the cores).
    member_model
        The members' discretisation (:data:`~blade_strike_ros.model.member_models.MEMBER_MODEL_CHOICES`):
        ``full`` = ``simulator``'s, ``reduced`` = the validated reduced member
        (:mod:`blade_strike_ros.model.member_models`), ``auto`` = reduced where validated.
    """
    from blade_strike_ros.model.ensemble import run_members
    from blade_strike_ros.model.environment import wod_from_ship_vector
    from blade_strike_ros.model.member_models import describe, member_simulator

    members = check_members(members)
    ens = generate_ensemble(stats, float(profile.duration_s), members, seed, dt_s=wind_dt_s, include_mean=True)
    model, used = member_simulator(simulator, member_model)
    sim = model.copy()
    sim.start_along(profile, wod_from_ship_vector(stats.mean_wind_m_s))
    batch = run_members(sim, profile, ens, rolls=None, threads=threads)
    clear = np.array(batch.min_clearance_m, dtype=float)
    tip = np.array(batch.max_downward_tip_deflection_m, dtype=float)
    clear.setflags(write=False)
    tip.setflags(write=False)
    return EnsembleRun(clear, tip, float(criterion_m), float(batch.wall_time_s), float(batch.compile_s),
                       describe(model, used))
