"""The rotor simulator behind the advisor's :class:`AdvisorModel` protocol.

Wraps :class:`blade_strike_ros.model.simulator.BladeStrikeSimulator`: converts held inputs
(ship-frame wind vector, IMU roll, rotor speed) into the simulator's ``RotorInputs`` and runs
the look-ahead with :func:`blade_strike_ros.model.simulator.predict` on the rest of the
rotor-speed profile of the current phase (``model.profiles.remaining_profile``).

The deck environment is the ship file's (``ship_file`` parameter,
:mod:`blade_strike_ros.model.ship_config`), the same one ``simulate``, ``envelope`` and
``study`` use:

- the airwake gust model of the wind's direction sector (unless ``gust_model`` names one
  model for every wind); the model switches simulator when the wind crosses into a sector
  with another gust, carrying the blade state over;
- the hub height above the roll axis, so the measured roll rate adds the lateral wind of
  eq. 9 (``h dphi/dt``) in the real-time model and the look-ahead;
- the anemometer-to-hub map (:meth:`ShipConfig.hub_wind`) on every wind sample.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from blade_strike_ros.advisory.config import AdvisorConfig
from blade_strike_ros.advisory.lookahead import ModelInputs, ModelState, Prediction
from blade_strike_ros.advisory.phase import RotorPhase


class SimulatorModel:
    """:class:`~blade_strike_ros.advisory.lookahead.AdvisorModel` backed by the simulator.

    Parameters
    ----------
    config
        Advisor settings (rotor file, ship file, aero and gust models, modes, time step).
    """

    def __init__(self, config: AdvisorConfig, _sim: Any | None = None, _rotor: Any | None = None,
                 _ship: Any | None = None, _templates: dict[Any, Any] | None = None) -> None:
        from blade_strike_ros.model.rotor_config import load_rotor_config
        from blade_strike_ros.model.ship_config import load_ship_config

        self.config = config
        self.rotor = _rotor if _rotor is not None else load_rotor_config(config.rotor_file)
        self.ship = _ship if _ship is not None else load_ship_config(config.ship_file)
        self.nominal_rotor_speed_rad_s = float(self.rotor.nominal_rotor_speed_rad_s)
        self.clearance_criterion_m = float(self.rotor.strike.clearance_criterion_m)
        #: un-advanced simulators per gust model (shared by copies; never stepped themselves)
        self._templates: dict[Any, Any] = _templates if _templates is not None else {}
        if _sim is not None:
            self.sim = _sim
        else:
            self.sim = self._template(self.gust_for(None)).copy()
            self.sim.reset_static()
            self.sim.warm_up()  # kernels loaded now, not on the node's first update tick
            # the members' model now: a refused choice (reduced where it is not validated)
            # fails at start-up naming the parameter, not at the first look-ahead
            self._member_template(self.gust_for(None))

    # ----------------------------------------------------------------- deck environment
    def gust_for(self, wod: Any | None) -> Any:
        """The gust model for the wind ``wod`` (a WindOverDeck; None: the ship's default)."""
        from blade_strike_ros.model.environment import GustModel

        if self.config.gust_model != "ship":
            return GustModel(kind=self.config.gust_model)
        return self.ship.default_gust if wod is None else self.ship.gust_for_wind(wod)

    def _template(self, gust: Any) -> Any:
        from blade_strike_ros.model.environment import ShipRoll
        from blade_strike_ros.model.simulator import (
            BladeStrikeSimulator,
            SimulationSettings,
        )

        sim = self._templates.get(gust)
        if sim is None:
            settings = SimulationSettings(
                aero_model=self.config.aero_model,
                gust=gust,
                method="modal-swapping" if self.config.modal_swapping else "modal-hinged",
                n_modes=self.config.n_modes,
                dt_s=self.config.dt_s if self.config.dt_s > 0.0 else None,  # 0: the automatic step
            )
            sim = BladeStrikeSimulator(self.rotor, settings, ShipRoll(hub_height_m=self.ship.hub_height_m))
            sim.reset_static()
            self._templates[gust] = sim
        return sim

    def _member_template(self, gust: Any) -> Any | None:
        """The un-advanced simulator of the look-ahead's members for ``gust`` (``None``: the
        full model's, :meth:`_template`), by ``lookahead_member_model``
        (:func:`blade_strike_ros.model.member_models.member_simulator`).

        Raises
        ------
        ConfigError
            ``reduced`` where the reduced member is not validated (names the parameter).
        """
        from blade_strike_ros.errors import ConfigError
        from blade_strike_ros.model.member_models import (
            LIVE_STATE_VALIDATED,
            member_simulator,
            not_validated_because,
        )

        choice = self.config.lookahead_member_model
        if choice == "full":
            return None
        key = ("members", gust)
        if key not in self._templates:
            full = self._template(gust)
            why = not_validated_because(full.settings)
            if why is None and full.settings.aero_model not in LIVE_STATE_VALIDATED:
                why = (f"look-aheads from the live state with aero model {full.settings.aero_model!r} "
                       f"(validated: {', '.join(LIVE_STATE_VALIDATED)}; auto runs it from rest only)")
            if why is not None and choice == "reduced":
                raise ConfigError(f"lookahead_member_model: 'reduced' is not validated for {why}; "
                                  "use 'full' or 'auto'", field="lookahead_member_model")
            try:
                sim, used = member_simulator(full, choice)
            except ConfigError as exc:
                raise ConfigError(f"lookahead_member_model: 'reduced': {exc}",
                                  field="lookahead_member_model") from None
            self._templates[key] = sim if used == "reduced" else None
        return self._templates[key]

    def member_model_for(self, phase: RotorPhase) -> str:
        """The members' model a look-ahead of ``phase`` runs now: ``"reduced"`` or ``"full"``.

        ``lookahead_member_model`` ``full``: always the full model. ``reduced`` / ``auto``: the
        reduced member (where it is validated, :meth:`_member_template`), from rest for a stopped
        rotor and from the live state mapped onto its modes otherwise
        (:func:`~blade_strike_ros.model.member_models.map_state`; docs/validation.md, "Reduced
        member in the look-ahead"), the latter only for the section models of
        :data:`~blade_strike_ros.model.member_models.LIVE_STATE_VALIDATED` (``auto`` keeps full
        members there; ``reduced`` refuses such a model at start-up).
        """
        from blade_strike_ros.model.member_models import LIVE_STATE_VALIDATED

        if self._member_template(self.sim.settings.gust) is None:
            return "full"
        if phase is not RotorPhase.STOPPED and self.sim.settings.aero_model not in LIVE_STATE_VALIDATED:
            return "full"  # the live-state map is validated for these section models only
        return "reduced"

    def members_start(self, phase: RotorPhase, inputs: ModelInputs) -> tuple[Any, Any, str]:
        """The simulator the ensemble's members start from, the simulator inputs, and its model.

        :meth:`lookahead_start` for the full model; for the reduced member a copy of its
        template at the static state (rotor stopped: the same convention) or holding the live
        state mapped onto its modes.
        """
        from blade_strike_ros.model.member_models import map_state

        rotor_inputs = self._rotor_inputs(inputs)  # first: it may switch self.sim to another gust
        template = self._member_template(self.sim.settings.gust)
        if template is None or self.member_model_for(phase) == "full":
            start, _ = self.lookahead_start(phase, inputs)
            return start, rotor_inputs, "full"
        start = template.copy()
        if phase is RotorPhase.STOPPED:
            start.reset_static()
        else:
            start.state = map_state(self.sim.state, self.sim.system, start.system)
        return start, rotor_inputs, "reduced"

    def _use_gust(self, gust: Any) -> None:
        """Switch the live simulator to ``gust`` (blade state, time and statistics carried over)."""
        import copy

        if self.sim.settings.gust == gust:
            return
        other = self._template(gust).copy()
        other.state = copy.deepcopy(self.sim.state)
        self.sim = other
        self._member_template(gust)  # built here (the live loop), so the look-ahead's copies share it

    def hub_wind(self, inputs: ModelInputs) -> Any:
        """The held wind sample mapped to the hub (ship file's anemometer), as a WindOverDeck."""
        from blade_strike_ros.model.environment import wod_from_ship_vector

        w = inputs.wind
        v = self.ship.hub_wind((w.x_m_s, w.y_m_s, w.z_m_s), inputs.ship.roll_rate_rad_s)
        return wod_from_ship_vector(v)

    def hub_wind_history(self, history: Any) -> Any:
        """A ``wind``-topic WindHistory mapped to the hub (speed factor, offset, vertical factor).

        The roll-motion correction of a not motion-corrected anemometer applies to measured
        samples only (:meth:`hub_wind`); a drawn future history is already deck-relative.
        """
        from dataclasses import replace

        from blade_strike_ros.model.wind_history import WindHistory

        if self.ship.anemometer_is_identity:
            return history
        linear = replace(self.ship, anemometer=replace(self.ship.anemometer, motion_corrected=True))
        mapped = np.array([linear.hub_wind(v) for v in history.air_velocity_m_s])
        return WindHistory(history.time_s, mapped)

    def reset(self) -> None:
        """Rotor stopped, blades at rest on the droop stops."""
        self.sim.reset_static()

    #: Below this fraction of Omega_0 a diverged model restarts from the static state.
    STATIC_REINIT_FRACTION = 0.03
    #: Settling time of the steady state a diverged model restarts from [s].
    STEADY_SETTLE_S = 1.0

    def reinitialise(self, phase: RotorPhase, inputs: ModelInputs) -> str:
        """Re-initialise after a divergence: static state when the rotor is stopped (or
        nearly), else the steady response at the measured rotor speed in the held wind.

        Returns
        -------
        str
            Which state was used (for the advisory reason).
        """
        omega = float(inputs.rotor.omega_rad_s)
        if (phase is RotorPhase.STOPPED
                or omega < self.STATIC_REINIT_FRACTION * self.nominal_rotor_speed_rad_s):
            self.sim.reset_static()
            return "static state (blades at rest on the droop stops)"
        wod = self.hub_wind(inputs)
        self._use_gust(self.gust_for(wod))
        self.sim.reset_steady(omega, wod, settle_s=self.STEADY_SETTLE_S)
        return f"steady state at {omega:.3g} rad/s"

    def _rotor_inputs(self, inputs: ModelInputs) -> Any:
        """Simulator inputs from the held inputs; also selects the gust of the wind's sector."""
        from blade_strike_ros.model.simulator import RotorInputs

        wod = self.hub_wind(inputs)
        self._use_gust(self.gust_for(wod))
        return RotorInputs(
            omega_rad_s=inputs.rotor.omega_rad_s,
            azimuth_rad=inputs.rotor.azimuth_rad,
            roll_rad=inputs.ship.roll_rad,
            roll_rate_rad_s=inputs.ship.roll_rate_rad_s,
            wind=wod,
        )

    def advance(self, duration_s: float, inputs: ModelInputs) -> None:
        """Advance ``duration_s`` holding ``inputs``."""
        rotor_inputs = self._rotor_inputs(inputs)  # first: it may switch self.sim to another gust
        self.sim.advance(duration_s, rotor_inputs)

    def state(self) -> ModelState:
        """Current snapshot."""
        snap = self.sim.snapshot()
        return ModelState(
            time_s=float(snap.time_s),
            omega_rad_s=float(snap.omega_rad_s),
            azimuth_rad=np.asarray(snap.azimuth_rad, dtype=float),
            clearance_m=np.asarray(snap.clearance_m, dtype=float),
            tip_deflection_m=np.asarray(snap.tip_deflection_m, dtype=float),
            radius_m=np.asarray(snap.radius_m, dtype=float),
            deflection_m=np.asarray(snap.deflection_m, dtype=float),
            window_clearance_m=np.asarray(snap.window_clearance_m, dtype=float),
        )

    def copy(self) -> SimulatorModel:
        """Independent copy (simulator state deep-copied)."""
        return SimulatorModel(self.config, _sim=self.sim.copy(), _rotor=self.rotor, _ship=self.ship,
                              _templates=self._templates)

    def lookahead_start(self, phase: RotorPhase, inputs: ModelInputs) -> tuple[Any, Any]:
        """The simulator a look-ahead starts from, and the simulator inputs (held sample).

        Rotor stopped: a copy at the static state (blades at rest on the droop stops) with the
        wind from the start of the engagement, the convention of the envelope (paper, Fig. 7)
        on which the strike geometry (``strike_tip_deflection_m``) is calibrated; so the
        advisor's verdict for a stopped rotor in steady wind is the envelope's (issue 11). A
        stopped blade pre-loaded by the wind (the live state) clears a few cm more at the
        boundary (40 kn from 90 deg: 0.223 m instead of 0.169 m), i.e. starting from the
        live state would be less conservative than the calibration. Otherwise: a copy of
        the live state. Both with the gust of the wind's sector.
        """
        rotor_inputs = self._rotor_inputs(inputs)  # first: it may switch self.sim to another gust
        start = self.sim.copy()
        if phase is RotorPhase.STOPPED:
            start.reset_static()
        return start, rotor_inputs

    @property
    def droop_stop_speed_rad_s(self) -> float:
        """Omega_DS of the rotor [rad/s] (the ensemble's droop-stop extension guard)."""
        return float(self.rotor.droop_stop_speed_rad_s)

    @property
    def hub_height_m(self) -> float:
        """Height of the hub above the roll axis (eq. 9) the model uses [m]."""
        return float(self.sim.roll.hub_height_m)

    def remaining_profile(self, phase: RotorPhase, inputs: ModelInputs) -> Any:
        """Omega(t) of the rest of ``phase`` from now (a whole disengagement when at speed)."""
        from blade_strike_ros.model.profiles import remaining_profile

        kind = "run-up" if phase in (RotorPhase.STOPPED, RotorPhase.ENGAGING) else "run-down"
        omega_now = 0.0 if phase is RotorPhase.STOPPED else inputs.rotor.omega_rad_s
        if phase is RotorPhase.AT_SPEED:
            omega_now = self.nominal_rotor_speed_rad_s  # a whole disengagement from now
        return remaining_profile(kind, self.nominal_rotor_speed_rad_s, omega_now)

    def branch_split_time_s(self, phase: RotorPhase, inputs: ModelInputs, lead_s: float) -> float | None:
        """Time from now at which the look-ahead's members are split into branches (or None).

        ``lead_s`` before the rotor speed of the rest of the phase falls below Omega_DS (stop
        rule 2: the droop stops may extend from then on), not before now; ``None`` when the
        rest of the phase never falls below Omega_DS (an engagement, or already below).
        """
        profile = self.remaining_profile(phase, inputs)
        below = np.flatnonzero(np.asarray(profile.omega_rad_s) < self.droop_stop_speed_rad_s)
        if profile.engaging or below.size == 0 or below[0] == 0:
            return None
        t_ds = float(profile.time_s[below[0]] - profile.time_s[0])
        return max(t_ds - float(lead_s), 0.0)

    def predict_members(self, phase: RotorPhase, inputs: ModelInputs, winds: list[Any],
                        rolls: list[Any], branch_winds: list[list[Any]] | None = None,
                        split_time_s: float | None = None) -> list[Prediction]:
        """:meth:`predict` for every member at once on the batched stepper (``model/ensemble.py``).

        Member ``i`` equals ``predict(phase, inputs, wind=winds[i], roll=rolls[i])`` bit for
        bit (``winds[i]``/``rolls[i]`` ``None``: the held sample / roll, as there).

        With ``branch_winds`` (per member, the winds of its extra branches, anemometer
        histories from now; :func:`blade_strike_ros.model.ensemble.run_branched`) and
        ``split_time_s``: every member runs to the split, then its own wind and each extra
        branch continue from its state there; member ``i``'s prediction is its own wind's
        (the unsplit member) and ``branch_clearances_m`` holds its extra branches' minima.
        """
        from blade_strike_ros.model.ensemble import run_branched, run_members

        profile = self.remaining_profile(phase, inputs)
        start, rotor_inputs, _ = self.members_start(phase, inputs)
        member_winds = [rotor_inputs.wind if w is None else self.hub_wind_history(w) for w in winds]
        held = (rotor_inputs.roll_rad, rotor_inputs.roll_rate_rad_s)
        member_rolls = [held if r is None else r for r in rolls]
        horizon = float(profile.duration_s)
        if branch_winds is None or split_time_s is None:
            batch = run_members(start, profile, member_winds, member_rolls)
            return [Prediction(min_clearance_m=float(m.min_clearance_m), time_of_min_s=float(m.time_of_min_clearance_s),
                               strike=bool(m.strike), horizon_s=horizon,
                               droop_extension_wait_s=float(m.droop_extension_wait_s)) for m in batch.members]
        if len(branch_winds) != len(winds):
            raise ValueError(f"branch_winds: expected one list per member ({len(winds)}), got {len(branch_winds)}")
        all_winds = [[w, *(self.hub_wind_history(b) for b in extra)] for w, extra in zip(member_winds, branch_winds)]
        run = run_branched(start, profile, member_winds, member_rolls, split_time_s, all_winds)
        return [Prediction(min_clearance_m=float(own.min_clearance_m), time_of_min_s=float(own.time_of_min_clearance_s),
                           strike=bool(own.strike), horizon_s=horizon,
                           droop_extension_wait_s=float(own.droop_extension_wait_s),
                           branch_clearances_m=tuple(float(b.min_clearance_m) for b in extra))
                for own, *extra in run.branches]

    def predict(self, phase: RotorPhase, inputs: ModelInputs, wind: object | None = None,
                roll: object | None = None) -> Prediction:
        """Simulate the rest of ``phase`` (see :meth:`lookahead_start`) under the held wind and
        ship motion, or under a wind history and a continuing roll sinusoid (an ensemble
        member: ``wind`` an anemometer ``WindHistory`` from now, ``roll`` a ``ShipRoll`` from
        now).
        """
        from blade_strike_ros.model.simulator import predict

        profile = self.remaining_profile(phase, inputs)
        start, rotor_inputs = self.lookahead_start(phase, inputs)
        if wind is not None:  # a drawn anemometer history, mapped to the hub
            wind = self.hub_wind_history(wind)
        result = predict(start, profile, rotor_inputs, wind=wind,  # type: ignore[arg-type]
                         roll=roll)  # type: ignore[arg-type]
        return Prediction(
            min_clearance_m=float(result.min_clearance_m),
            time_of_min_s=float(result.time_of_min_s),
            strike=bool(result.strike),
            horizon_s=float(profile.duration_s),
        )
