"""Envelope cases: what a case is, how it runs, and how it is judged (written once here).

A case (:class:`EnvelopeCase`) is one transient of an :class:`EnvelopeSetup` (rotor, settings,
profile, roll, criterion) in one wind over deck; :func:`run_envelope_case` runs it (top-level,
plain data: process pools and Dask workers pickle it) and :func:`judge` turns its minimum
clearance into the verdict: safe when the clearance is finite and above the criterion (8 in
= 0.2032 m unless the setup says otherwise), a strike when it is not finite or <= 0.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from blade_strike_ros.errors import ConfigError
from blade_strike_ros.model import revision
from blade_strike_ros.model.environment import ShipRoll, WindOverDeck
from blade_strike_ros.model.profiles import RotorSpeedProfile
from blade_strike_ros.model.rotor_config import RotorConfig, StrikeGeometry, load_rotor_config
from blade_strike_ros.model.simulator import BladeStrikeSimulator, SimulationSettings


def judge(clearance_m: float, criterion_m: float) -> tuple[bool, bool]:
    """``(safe, strike)`` of a minimum clearance [m] against the criterion [m].

    Safe when the clearance is finite and exceeds the criterion; a strike when it is not
    finite (the run diverged: never called safe) or <= 0.
    """
    finite = math.isfinite(clearance_m)
    return bool(finite and clearance_m > criterion_m), bool(not finite or clearance_m <= 0.0)


@dataclass(frozen=True)
class EnvelopeSetup:
    """Everything a case needs except its wind: plain, picklable data.

    Attributes
    ----------
    rotor
        Rotor model, or the path of its file (loaded by the worker).
    settings
        Simulation settings, including the gust model.
    profile
        Rotor-speed profile; an engaging profile starts from the static deflection, a
        disengaging one from the steady response at its first speed (docs/design.md, "Data flow").
    roll
        Prescribed ship roll.
    criterion_m
        Clearance criterion [m] (``None``: the rotor file's ``clearance_criterion_m``).
    ship
        Ship file whose airwake sectors set each case's gust by its direction (``None``:
        ``settings.gust``).
    turbulence
        Judge each case as an ensemble in turbulent wind
        (:class:`~blade_strike_ros.model.turbulent_runs.TurbulentCells`; ``None``: steady wind).
    stop_when_unsafe
        Stop a case once its clearance is at or below the criterion: it is unsafe whatever
        follows (the minimum over the whole run can only be lower), so the safe/unsafe verdicts
        are those of the full runs, at less cost. Such a case is marked
        :attr:`CaseResult.truncated`: its minimum clearance and maximum deflection are those of
        the run up to the stop, not of the whole run (no strike calibration from them, see
        :meth:`CaseResult.judged`), and its ``strike`` says whether it struck by then. Steady
        cases only (not with ``turbulence``).
    stop_margin_m
        With :attr:`stop_when_unsafe`: stop once the clearance is at or below the criterion
        minus this margin [m] (0 by default; >= 0, finite). Pass 1 of a screened envelope
        (:mod:`~blade_strike_ros.analysis.screening`) stops its reduced-model cases this far
        below the criterion, beyond the reduced model's validated error, so a stopped case is
        unsafe on the full model too.
    """

    rotor: RotorConfig | str
    settings: SimulationSettings
    profile: RotorSpeedProfile
    roll: ShipRoll = field(default_factory=ShipRoll)
    criterion_m: float | None = None
    ship: Any = None
    turbulence: Any = None
    stop_when_unsafe: bool = False
    stop_margin_m: float = 0.0

    def __post_init__(self) -> None:
        if self.criterion_m is not None and not (math.isfinite(self.criterion_m) and self.criterion_m >= 0):
            raise ConfigError(f"criterion: must be finite and >= 0 m, got {self.criterion_m:g} m", field="criterion")
        if self.stop_when_unsafe and self.turbulence is not None:
            raise ConfigError("stop_when_unsafe: steady cases only (a turbulent cell is judged by its members' "
                              "risk, not by one run's clearance)", field="stop_when_unsafe")
        m = self.stop_margin_m
        if not (isinstance(m, (int, float)) and math.isfinite(m) and 0.0 <= m <= 10.0):
            raise ConfigError(f"stop_margin: expected a finite margin in 0..10 m, got {m!r}", field="stop_margin")
        if m > 0.0 and not self.stop_when_unsafe:
            raise ConfigError("stop_margin: only with stop_when_unsafe", field="stop_margin")

    def stop_below_m(self, rotor: RotorConfig | None = None) -> float:
        """Clearance [m] at or below which a :attr:`stop_when_unsafe` case stops: criterion - margin."""
        return self.criterion(rotor) - float(self.stop_margin_m)

    def criterion(self, rotor: RotorConfig | None = None) -> float:
        """The clearance criterion [m]: :attr:`criterion_m`, else the rotor file's."""
        if self.criterion_m is not None:
            return float(self.criterion_m)
        return float((rotor or self.rotor_config()).strike.clearance_criterion_m)

    def rotor_config(self) -> RotorConfig:
        """The rotor model (loaded when :attr:`rotor` is a path)."""
        return self.rotor if isinstance(self.rotor, RotorConfig) else load_rotor_config(self.rotor)

    def setup_id(self) -> str:
        """Short hash of the setup, stored with each CSV row so a resume cannot mix setups.

        It includes the physics' :data:`~blade_strike_ros.model.revision.MODEL_REVISION` (from
        revision 1 on), so cases stored before a change of the model's equations are not reused.
        """
        rotor = self.rotor_config()
        rotor_data = dataclasses.asdict(rotor) | {"sources": None}
        if rotor_data.get("rotation") == "ccw":  # the default: ids from before the field existed stay valid
            del rotor_data["rotation"]
        for key, default in (("structural_damping_ratio", 0.0), ("pitch_reference_fraction", None)):
            if key in rotor_data and rotor_data[key] == default:  # defaults: ids stay valid too
                del rotor_data[key]
        data = {
            "rotor": _plain(rotor_data),
            "settings": _plain(dataclasses.asdict(self.settings)),
            "profile": [self.profile.name, _plain(self.profile.time_s), _plain(self.profile.omega_rad_s)],
            "roll": _plain({k: v for k, v in dataclasses.asdict(self.roll).items()
                            if not (k == "hold" and v == "none")}),  # the default: ids stay valid
            "criterion_m": self.criterion_m,
        }
        if self.ship is not None:  # only when set: ids of steady, ship-less setups are unchanged
            data["ship"] = _plain(dataclasses.asdict(self.ship) | {"sources": None, "path": None})
        if self.turbulence is not None:
            cells = dataclasses.asdict(self.turbulence)
            if cells.get("member_model") == "full":  # the default: ids of full-member cells stay valid
                del cells["member_model"]
            data["turbulence"] = _plain(cells)
        if self.stop_when_unsafe:  # only when set: its rows hold truncated maxima (ids of full sweeps unchanged)
            data["stop_when_unsafe"] = True
        if self.stop_margin_m:  # only when set (ids of plain stop sweeps unchanged)
            data["stop_margin_m"] = round(float(self.stop_margin_m), 12)
        data |= revision.revision_key()  # the physics' revision (none at 0: ids from before it stay valid)
        text = json.dumps(data, sort_keys=True, default=repr)
        return hashlib.sha1(text.encode()).hexdigest()[:12]

    def transient_id(self) -> str:
        """Short hash of what the transients depend on: :meth:`setup_id` without the strike
        geometry and the criterion.

        The strike geometry and the criterion only turn a run's maximum downward tip
        deflection into a clearance (:func:`rejudge_case`), so cases cached under this id stay
        valid when the rotor file's ``strike`` section is recalibrated. A setup that
        :attr:`stop_when_unsafe` keeps the flag in this id (its stops depend on the criterion).
        """
        neutral = StrikeGeometry(0.0, 0.0, None)
        return dataclasses.replace(self, rotor=self.rotor_config().replace(strike=neutral),
                                   criterion_m=None).setup_id()


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return [round(float(x), 12) for x in value.ravel()]
    if isinstance(value, (float, np.floating)):
        return round(float(value), 12)
    if isinstance(value, np.integer):
        return int(value)
    return value


@dataclass(frozen=True)
class EnvelopeCase:
    """One grid point of an envelope (the argument of :func:`run_envelope_case`)."""

    setup: EnvelopeSetup
    speed_m_s: float
    direction_rad: float


@dataclass(frozen=True)
class CaseResult:
    """Outcome of one envelope case.

    Attributes
    ----------
    speed_m_s, direction_rad
        The wind over deck of the case.
    min_clearance_m
        Smallest blade-to-fuselage clearance over the run [m].
    max_downward_tip_deflection_m
        Largest downward tip deflection over the run [m].
    safe
        ``min_clearance_m > criterion``.
    strike
        ``min_clearance_m <= 0``.
    time_of_min_clearance_s
        When the minimum clearance occurred [s from the start of the profile].
    wall_time_s
        Wall time of the case [s].
    time_of_max_downward_s
        When the largest downward tip deflection occurred [s from the start of the profile];
        NaN when not known (cases stored before it was kept).
    truncated
        The run was stopped once its clearance reached the criterion
        (:attr:`EnvelopeSetup.stop_when_unsafe`): ``safe`` (False) is final, but the minimum
        clearance, the maximum deflection, their times and ``strike`` are those of the run up
        to the stop (the whole run's minimum clearance is at most this one, its maximum
        deflection at least this one).
    model
        The model that produced the case: ``"full"`` (the setup's own settings) or
        ``"reduced"``: pass 1 of a screened envelope (its screening level,
        :mod:`~blade_strike_ros.analysis.screening`), or an ensemble cell whose members ran on the
        reduced member of :mod:`~blade_strike_ros.model.member_models`
        (:attr:`TurbulentCells.member_model <blade_strike_ros.model.turbulent_runs.TurbulentCells>`).
    """

    speed_m_s: float
    direction_rad: float
    min_clearance_m: float
    max_downward_tip_deflection_m: float
    safe: bool
    strike: bool
    time_of_min_clearance_s: float
    wall_time_s: float
    time_of_max_downward_s: float = math.nan
    truncated: bool = False
    model: str = "full"

    def judged(self, criterion_m: float, strike_tip_deflection_m: float | None = None) -> CaseResult:
        """The case judged against ``criterion_m``; with ``strike_tip_deflection_m``, its
        clearance first recomputed from the maximum downward tip deflection (the paper's
        criterion, no azimuth window: the same transient, another strike geometry).

        Raises
        ------
        ConfigError
            ``strike_tip_deflection_m`` given for a :attr:`truncated` case (its maximum
            deflection is not the whole run's), or a truncated case judged against a criterion
            below its clearance (the stop was decided by a larger one).
        """
        clearance = self.min_clearance_m
        if self.truncated and (strike_tip_deflection_m is not None or (math.isfinite(clearance) and clearance > criterion_m)):
            raise ConfigError("truncated case (stopped once unsafe): its maxima are not the whole run's, "
                              "so it cannot be judged with another strike deflection or a smaller criterion; "
                              "rerun the sweep without stop_when_unsafe", field="stop_when_unsafe")
        if strike_tip_deflection_m is not None:
            clearance = float(strike_tip_deflection_m) - self.max_downward_tip_deflection_m
        safe, strike = judge(clearance, criterion_m)
        return dataclasses.replace(self, min_clearance_m=clearance, safe=safe, strike=strike)


def case_settings(setup: EnvelopeSetup, direction_rad: float) -> SimulationSettings:
    """The settings a case's runs use: the setup's, with the gust of the case's airwake sector
    (:attr:`EnvelopeSetup.ship`) and, for ensemble cells on the reduced member
    (``setup.turbulence.member_model == "reduced"``), the reduced member's discretisation
    (:func:`~blade_strike_ros.model.member_models.member_settings`; a :class:`ConfigError` where it
    is not validated).
    """
    settings = setup.settings
    if setup.ship is not None:
        settings = dataclasses.replace(settings, gust=setup.ship.gust_for(direction_rad))
    if setup.turbulence is not None and setup.turbulence.member_model == "reduced":
        from blade_strike_ros.model.member_models import member_settings

        settings = member_settings(settings, "reduced")[0]
    return settings


def run_envelope_case(case: EnvelopeCase, system: Any = None) -> CaseResult:
    """Run one envelope case: the transient along the profile in this wind over deck.

    Top-level and of plain data so process pools and Dask workers can pickle it. ``system``:
    a :class:`~blade_strike_ros.model.dynamics.ModalSystem` already built for the case's rotor
    and :func:`case_settings` (shared by :func:`~blade_strike_ros.analysis.execution.run_case_batch`).
    An ensemble cell runs its members on :func:`case_settings` (its member model) and is marked
    with that model (:attr:`CaseResult.model`).
    """
    start = time.perf_counter()
    setup = case.setup
    rotor = setup.rotor_config()
    settings = case_settings(setup, case.direction_rad)
    model = "full"
    if system is not None:
        rotor = system.rotor
    sim = BladeStrikeSimulator(rotor, settings, roll=setup.roll, system=system)
    wind = WindOverDeck(case.speed_m_s, case.direction_rad)
    profile = setup.profile
    criterion = setup.criterion(rotor)
    if setup.turbulence is not None:
        from blade_strike_ros.model.turbulent_runs import run_cell

        clearance, tip = run_cell(sim, profile, wind, setup.turbulence, criterion)
        model = setup.turbulence.member_model
        time_of_min = time_of_max = math.nan  # order statistics of the members: no single time
    else:
        sim.start_along(profile, wind)
        summary = sim.run(profile, wind, record=False).summary
        clearance = float(summary["min_clearance_m"])
        tip = float(summary["max_downward_tip_deflection_m"])
        time_of_min = float(summary["time_of_min_clearance_s"])
        time_of_max = float(summary["time_of_max_downward_s"])
    safe, strike = judge(clearance, criterion)
    return CaseResult(
        speed_m_s=case.speed_m_s,
        direction_rad=case.direction_rad,
        min_clearance_m=clearance,
        max_downward_tip_deflection_m=tip,
        safe=safe,
        strike=strike,
        time_of_min_clearance_s=time_of_min,
        wall_time_s=time.perf_counter() - start,
        time_of_max_downward_s=time_of_max,
        model=model,
    )


def rejudge_case(result: CaseResult, strike_tip_deflection_m: float, criterion_m: float) -> CaseResult:
    """The case judged with another strike deflection and criterion (same transient).

    The clearance is ``strike_tip_deflection_m - max_downward_tip_deflection_m`` (the paper's
    criterion, no azimuth window), safe when it exceeds ``criterion_m``, a strike when <= 0.
    """
    return result.judged(criterion_m, strike_tip_deflection_m)
