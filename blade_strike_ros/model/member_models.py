"""Ensemble member models: the discretisation the members of an offline ensemble run with.

A lock-step ensemble member costs about what a single run costs (the per-station arithmetic is
the same), so a cheaper ensemble needs a cheaper member. The *reduced* member keeps the
physics of the single run (the same structure, stops, mode swapping of eq. 16, section
aerodynamics and gusts, eqs. 10-12) and changes only its discretisation:

- 8 modes per mode set instead of 12, which moves the RK4 stability limit
  (|lambda dt| < 2 sqrt 2) from 2.1 ms to 4.3 ms on the H-46 (``config/h46.yaml``),
- an RK4 step of 10/3 ms (it divides the 10-ms profile samples, which a step never crosses),
- 8 Gauss-Legendre aerodynamic stations per blade instead of 16 (the sections are the hot loop)
  for the quasi-steady nonlinear sections; 16 for Leishman-Beddoes (8 move a dynamic-stall member
  by 11 mm).

It was validated against the full model (12 modes, 2 ms, 16 stations) by the study of
``docs/validation.md``, section "Reduced member model"
(:mod:`blade_strike_ros.validation.member_model`), on the bars fixed before that comparison:
every deterministic case and every baseline-envelope case within 1 cm of minimum clearance and
of maximum tip deflection, each of the 32 bench members within 1 cm, their p05 and p50 within
1 cm and 10 % of the bootstrap standard error, at least 1.5x cheaper. It is validated for the
shipped rotor and the default model options only (modal swapping, 12 modes, automatic step,
16 stations, torsion, air loads on): :func:`member_settings` falls back to the full model
(``auto``) or refuses (``reduced``) for anything else.

The advisor's look-ahead (``lookahead_member_model``) starts its members from the live full-model
state where the rotor turns: :func:`map_state` maps that state onto the reduced system. The
reduced mode sets are the leading columns of the full ones (the same eigenproblem, fewer modes;
:func:`basis_maps` checks it), so the M-orthogonal projection of eq. 16 keeps modal coordinates
1-8 and drops the higher ones. Validated for the quasi-steady nonlinear member
(:data:`LIVE_STATE_VALIDATED`; docs/validation.md, "Reduced member in the look-ahead").
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from blade_strike_ros.errors import ConfigError
from blade_strike_ros.model.dynamics import ModalSystem, SimulationSettings, SimulatorState

if TYPE_CHECKING:  # the simulator (and numba) is imported only where a member is built
    from blade_strike_ros.model.simulator import BladeStrikeSimulator

#: ``--member-model`` choices: ``auto`` = the reduced member where it is validated, else full.
MEMBER_MODEL_CHOICES: tuple[str, ...] = ("auto", "full", "reduced")


@dataclass(frozen=True)
class MemberModel:
    """A member's discretisation (the physics is the single run's).

    Attributes
    ----------
    n_modes
        Modes per mode set, 1..40.
    dt_s
        RK4 step [s] (inside the stability limit of ``n_modes`` modes).
    aero_stations
        Gauss stations per blade, 4..64.
    """

    n_modes: int
    dt_s: float
    aero_stations: int

    def apply(self, settings: SimulationSettings) -> SimulationSettings:
        """``settings`` with this discretisation (validated by :class:`SimulationSettings`)."""
        return dataclasses.replace(settings, n_modes=self.n_modes, dt_s=self.dt_s, aero_stations=self.aero_stations)


#: The reduced member per section model it is validated for (docs/validation.md "Reduced member
#: model"); a section model missing here has no reduced member.
REDUCED_MEMBERS: dict[str, MemberModel] = {
    "quasi-steady-nonlinear": MemberModel(n_modes=8, dt_s=0.01 / 3, aero_stations=8),
    "leishman-beddoes": MemberModel(n_modes=8, dt_s=0.01 / 3, aero_stations=16),
}

#: The bar the reduced member was validated to [m] (docs/validation.md "Reduced member model":
#: every case, envelope case and bench member within 1 cm of the full model's minimum clearance;
#: measured at most 0.4 mm on the cases, 0.2 mm on the baseline envelope, 2.0 mm on the members).
#: A screen on the reduced member (``blade-strike envelope --screen``) may not trust it closer.
REDUCED_CLEARANCE_BOUND_M = 0.01

#: The model options of the validation: the reduced member applies only to these.
_VALIDATED_DEFAULTS = SimulationSettings()


def not_validated_because(settings: SimulationSettings) -> str | None:
    """Why the reduced member is not validated for ``settings`` (``None``: it is)."""
    if settings.aero_model not in REDUCED_MEMBERS:
        return (f"aero model {settings.aero_model!r} has no validated reduced member "
                f"(validated: {', '.join(REDUCED_MEMBERS)})")
    d = _VALIDATED_DEFAULTS
    for name in ("method", "n_modes", "dt_s", "aero_stations", "root_cutout_fraction",
                 "modes_reference_omega_fraction", "include_torsion", "aerodynamics", "compiled"):
        if getattr(settings, name) != getattr(d, name):
            return f"{name} {getattr(settings, name)!r} (validated with the default {getattr(d, name)!r} only)"
    return None


def member_settings(settings: SimulationSettings, choice: str) -> tuple[SimulationSettings, str]:
    """The members' settings for a ``--member-model`` choice, and the member model used.

    Parameters
    ----------
    settings
        The single run's settings.
    choice
        One of :data:`MEMBER_MODEL_CHOICES`: ``full`` keeps ``settings``; ``reduced`` applies
        :data:`REDUCED_MEMBERS` (a :class:`ConfigError` when it is not validated for
        ``settings``); ``auto`` applies it where it is validated, else keeps ``settings``.

    Returns
    -------
    (settings, used)
        ``used`` is ``"full"`` or ``"reduced"``.
    """
    if choice not in MEMBER_MODEL_CHOICES:
        raise ConfigError(f"--member-model: expected one of {', '.join(MEMBER_MODEL_CHOICES)}, got {choice!r}")
    if choice == "full":
        return settings, "full"
    why = not_validated_because(settings)
    if why is not None:
        if choice == "reduced":
            raise ConfigError(f"--member-model reduced: not validated for {why}; use full or auto")
        return settings, "full"
    return REDUCED_MEMBERS[settings.aero_model].apply(settings), "reduced"


def member_simulator(simulator: BladeStrikeSimulator, choice: str) -> tuple[BladeStrikeSimulator, str]:
    """A simulator for the members (``simulator`` itself for the full model) and the model used.

    The reduced member's step must lie inside the RK4 stability limit of its modes on this
    rotor: where it does not, ``auto`` keeps the full model and ``reduced`` raises the
    simulator's :class:`ConfigError`.
    """
    from blade_strike_ros.model.simulator import BladeStrikeSimulator

    settings, used = member_settings(simulator.settings, choice)
    if used == "full":
        return simulator, used
    try:
        return BladeStrikeSimulator(simulator.rotor, settings, simulator.roll), used
    except ConfigError:
        if choice == "reduced":
            raise
        return simulator, "full"


def describe(simulator: BladeStrikeSimulator, used: str) -> dict[str, object]:
    """JSON-ready description of the members' model (the ``member_model`` of an ``ensemble`` output)."""
    return {"name": used, "n_modes": simulator.settings.n_modes, "dt_s": simulator.dt_s,
            "aero_stations": simulator.settings.aero_stations,
            "validation": "docs/validation.md, section Reduced member model" if used == "reduced" else None}


#: Section models whose reduced member is validated from the live full-model state
#: (:func:`map_state`; docs/validation.md, "Reduced member in the look-ahead"); any other starts
#: reduced members from rest only.
LIVE_STATE_VALIDATED: tuple[str, ...] = ("quasi-steady-nonlinear",)

#: Largest departure of the nested-basis check [-]: the reduced mode set must be (to rounding)
#: the leading columns of the full one (:func:`basis_maps`).
NESTED_TOLERANCE = 1e-9


def basis_maps(source: ModalSystem, target: ModalSystem) -> tuple[np.ndarray, np.ndarray]:
    """M-orthogonal maps of every mode set from ``source``'s modes to ``target``'s.

    ``eta_t = T[b] eta_s + c[b]`` with ``T[b] = Phi_t^T M Phi_s`` and ``c[b] = Phi_t^T M
    (q_offset_s - q_offset_t)`` (the projection of eq. 16 between two discretisations of the
    same blade; ``Phi_t`` mass-normalised): the target state whose displacement is closest to
    the source's in the kinetic-energy norm. Both systems are built by
    :class:`~blade_strike_ros.model.dynamics.ModalSystem` from the same structure and reference
    speed, so the reduced member's mode sets are the leading columns of the full ones and the
    map keeps the leading modal coordinates and drops the rest (checked here).

    Raises
    ------
    ConfigError
        When the two systems are not of the same rotor and method with the same mode sets, or
        the target's modes are not the leading modes of the source's (not nested).
    """
    if source.rotor is not target.rotor or source.settings.method != target.settings.method:
        raise ConfigError("state map: the two modal systems are of different rotors or methods")
    if len(source.bases) != len(target.bases) or not (source.modal and target.modal):
        raise ConfigError("state map: the two modal systems have different mode sets")
    m = source.structure.mass
    k_t, k_s = target.n_modes, source.n_modes
    t = np.zeros((len(source.bases), k_t, k_s))
    c = np.zeros((len(source.bases), k_t))
    for b, (src, dst) in enumerate(zip(source.bases, target.bases)):
        t[b] = np.linalg.solve(dst.mass, dst.shapes.T @ m @ src.shapes)
        c[b] = np.linalg.solve(dst.mass, dst.shapes.T @ m @ (src.offset - dst.offset))
        nested = float(np.max(np.abs(np.abs(t[b]) - np.eye(k_t, k_s)))) if k_t <= k_s else math.inf
        if not nested <= NESTED_TOLERANCE or np.max(np.abs(c[b])) > NESTED_TOLERANCE:
            raise ConfigError(f"state map: mode set {b} of the target is not the leading "
                              f"{k_t} modes of the source's {k_s} (departure {nested:.3g})")
    return t, c


def map_state(state: SimulatorState, source: ModalSystem, target: ModalSystem) -> SimulatorState:
    """The live state of ``source`` (the full model) as a state of ``target`` (the reduced member).

    Modal coordinates and rates by :func:`basis_maps` (the leading modes kept, the higher ones
    dropped: their part of the displacement and velocity is lost, see
    :func:`dropped_tip_deflection_m`); every other field (time, rotor speed, azimuth, mode set
    of each blade, stops, counters, run statistics) copied. The aerodynamic state is copied
    where the station sets agree; a quasi-steady section model has none (a fresh one for the
    target's stations); a model with a state on other stations is refused.

    Raises
    ------
    ConfigError
        Not nested (:func:`basis_maps`), or an aerodynamic state on other stations.
    """
    t, c = basis_maps(source, target)
    out = copy.deepcopy(state)
    basis = np.asarray(state.basis, dtype=int)
    out.eta = np.einsum("bij,bj->bi", t[basis], state.eta) + c[basis]
    out.eta_dot = np.einsum("bij,bj->bi", t[basis], state.eta_dot)
    same_stations = np.array_equal(source.station_r, target.station_r)
    if not same_stations:
        if source.settings.aero_model == "leishman-beddoes":
            raise ConfigError("state map: a Leishman-Beddoes state cannot move to other aerodynamic "
                              f"stations ({source.station_r.size} -> {target.station_r.size})")
        out.aero_state = target.aero.initial_state((target.n_blades, target.station_r.size))  # type: ignore[attr-defined]
    return out


def dropped_tip_deflection_m(state: SimulatorState, source: ModalSystem, target: ModalSystem) -> np.ndarray:
    """Per blade, the tip flap displacement [m] that :func:`map_state` drops (source minus mapped)."""
    mapped = map_state(state, source, target)
    return (source.tip_deflection_up(state.eta, state.basis)
            - target.tip_deflection_up(mapped.eta, mapped.basis))
