"""Screened envelope: every case on a coarser screening level, the ones near the criterion again on the full model.

``blade-strike envelope --screen`` (not the default). A case's verdict is
``min_clearance > criterion`` (Keller & Smith 1999, "Engage Envelope Study", Figs. 7-9), so
only cases whose clearance lies near the criterion can change verdict with a small model error.

Pass 1
    Every grid case runs on a screening level: the full model's physics (eqs. 10-16) on a
    coarser discretisation, :func:`screen_level`. For the quasi-steady nonlinear sections it is
    :data:`SCREEN_LEVELS` (4 modes per mode set at an RK4 step of 10 ms, 94 % of their
    stability limit on the H-46, 6 aerodynamic stations: pass-1 CPU 1.55x less than the 6 modes
    @ 5 ms, 8 stations of round 1 and 2.2x less than the reduced ensemble member's), picked by
    the bars of docs/validation.md, "Screening levels: the clearance trajectory" (273 cases:
    whole-run minimum clearance and maximum tip deflection within 4.7 mm, running minimum within
    8.5 mm at every stop check; bars 10 mm);
    for another section model with a reduced ensemble member
    (:data:`~blade_strike_ros.model.member_models.REDUCED_MEMBERS`, Leishman-Beddoes: 8 modes
    @ 10/3 ms, 16 stations, docs/validation.md "Reduced member model") that member, run to the
    end. Either is trusted to
    :data:`~blade_strike_ros.model.member_models.REDUCED_CLEARANCE_BOUND_M` = 1 cm, for the
    shipped rotor and the default model options only; elsewhere the screen is refused
    (:func:`screening_setup` raises, naming ``screen``): it never falls back silently.

    With ``stop`` (the default) and a level whose trajectory is validated
    (:data:`SCREEN_LEVELS`), a case stops once its running minimum clearance is at or below
    ``criterion - band_m``, at the stop checks of a ``stop_when_unsafe`` sweep
    (:data:`~blade_strike_ros.analysis.execution.STOP_CHECK_INTERVAL_S`): it is unsafe on the
    full model too, because the full model's running minimum at that time is within the bound of
    the level's (the study above measures that error at every stop check, not only the whole
    run's minimum). Such a row is
    :attr:`~blade_strike_ros.analysis.cases.CaseResult.truncated` (its minimum clearance and
    maximum deflection those up to the stop) and of model ``reduced``; ``stop=False`` runs every
    pass-1 case to the end.
Pass 2
    Every case whose reduced minimum clearance lies within ``band_m`` of the criterion
    (``|c - criterion| <= band_m``, or not finite) runs again on the full model and its result
    replaces the reduced one. ``band_m`` must be at least the validated bound (a smaller band
    would trust the reduced model closer than it was validated); the default
    :data:`DEFAULT_BAND_M` (2 cm, the study band of docs/validation.md) is twice it. On a local
    process pool both passes share one pool: a pass-1 batch's pass-2 cases go to the pool as
    soon as it finishes, ahead of the pass-1 batches not yet started
    (:func:`~blade_strike_ros.analysis.execution.run_cases_then`), and the pass-1 cases are dealt
    out over the batches so they cost about the same
    (:func:`~blade_strike_ros.analysis.execution.interleaved`).

So every verdict equals the full envelope's as long as the level is within ``band_m``
of the full one, which its validation bounds by 1 cm; the cases of pass 2 are the full model's
bit for bit, the others within the validated bound. Each result says which model produced it
(:attr:`~blade_strike_ros.analysis.cases.CaseResult.model`, the CSV/JSON column ``model``), and
the reduced cases carry the reduced setup's
:meth:`~blade_strike_ros.analysis.cases.EnvelopeSetup.setup_id` (its settings differ), so a
resume or a cache never serves a reduced result as a full-model one. Plain Python (no rclpy).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass

from blade_strike_ros.analysis.cases import CaseResult, EnvelopeCase, EnvelopeSetup
from blade_strike_ros.analysis.envelope import Envelope, EnvelopeGrid
from blade_strike_ros.analysis.execution import default_workers, interleaved, run_cases, run_cases_then
from blade_strike_ros.errors import ConfigError
from blade_strike_ros.model.member_models import (
    REDUCED_CLEARANCE_BOUND_M,
    REDUCED_MEMBERS,
    MemberModel,
    not_validated_because,
)
from blade_strike_ros.model.simulator import BladeStrikeSimulator

#: Default re-run band around the criterion [m] (the +-2 cm study band; twice the validated bound).
DEFAULT_BAND_M = 0.02

#: Largest band accepted [m] (a band this wide re-runs practically every case).
MAX_BAND_M = 10.0

#: Pass-1 levels whose clearance trajectory (running minimum at every stop check) is validated
#: against the full model (docs/validation.md, "Screening levels: the clearance trajectory";
#: :mod:`blade_strike_ros.validation.screen_trajectory`), per section model: pass 1 may stop there.
SCREEN_LEVELS: dict[str, MemberModel] = {"quasi-steady-nonlinear": MemberModel(n_modes=4, dt_s=1e-2, aero_stations=6)}


def screen_level(aero_model: str) -> tuple[MemberModel, bool]:
    """Pass 1's discretisation for a section model, and whether its cases may stop early.

    :data:`SCREEN_LEVELS` where the trajectory is validated (stops allowed), else the reduced
    ensemble member of :data:`~blade_strike_ros.model.member_models.REDUCED_MEMBERS` (whole
    runs: only its whole-run minimum is validated). ``KeyError`` for a model with neither.
    """
    if aero_model in SCREEN_LEVELS:
        return SCREEN_LEVELS[aero_model], True
    return REDUCED_MEMBERS[aero_model], False


def check_band(band_m: float) -> float:
    """The re-run band [m], checked: finite, in ``REDUCED_CLEARANCE_BOUND_M .. MAX_BAND_M``.

    Raises
    ------
    ConfigError
        Outside that range (field ``screen_band``): below the validated bound the screen would
        trust the reduced model closer to the criterion than it was validated.
    """
    if not (isinstance(band_m, (int, float)) and math.isfinite(band_m)
            and REDUCED_CLEARANCE_BOUND_M - 1e-12 <= band_m <= MAX_BAND_M):
        raise ConfigError(
            f"screen_band: expected {REDUCED_CLEARANCE_BOUND_M * 1000:g}..{MAX_BAND_M * 1000:g} mm, got "
            f"{f'{band_m * 1000:g}' if isinstance(band_m, (int, float)) else repr(band_m)} mm (the reduced model is validated "
            f"to {REDUCED_CLEARANCE_BOUND_M * 1000:g} mm of the full model's clearance, docs/validation.md "
            "'Reduced member model'; a narrower band would trust it closer than that)", field="screen_band")
    return float(band_m)


def screening_setup(setup: EnvelopeSetup, stop_band_m: float | None = None) -> EnvelopeSetup:
    """The setup of pass 1: ``setup`` with the screening level's discretisation (:func:`screen_level`).

    With ``stop_band_m``, and where the level may stop, its cases stop once their clearance is
    at or below the criterion minus that band (``stop_when_unsafe`` with ``stop_margin_m``; the
    band checked by :func:`check_band`); ``None``: whole runs. The setup id differs between
    the two.

    Raises
    ------
    ConfigError
        (field ``screen``) when the reduced model is not validated for ``setup``: turbulent
        cells (``--ensemble``), ``stop_when_unsafe`` (a truncated clearance cannot be screened),
        non-default model options, or a rotor on which the reduced step is outside the RK4
        stability limit of its modes; (field ``screen_band``) a bad ``stop_band_m``.
    """
    if setup.turbulence is not None:
        raise ConfigError("screen: steady cases only (an --ensemble cell is not screened; its members run on "
                          "the reduced member by --member-model)",
                          field="screen")
    if setup.stop_when_unsafe:
        raise ConfigError("screen: not with stop_when_unsafe (a truncated clearance cannot be screened)",
                          field="screen")
    why = not_validated_because(setup.settings)
    if why is not None:
        raise ConfigError(f"screen: the reduced model is not validated for {why}; run without --screen",
                          field="screen")
    level, may_stop = screen_level(setup.settings.aero_model)
    reduced = level.apply(setup.settings)
    try:
        BladeStrikeSimulator(setup.rotor_config(), reduced, setup.roll)
    except ConfigError as exc:
        raise ConfigError(f"screen: the reduced model cannot run on this rotor ({exc}); run without --screen",
                          field="screen") from None
    if stop_band_m is None or not may_stop:
        return dataclasses.replace(setup, settings=reduced)
    return dataclasses.replace(setup, settings=reduced, stop_when_unsafe=True, stop_margin_m=check_band(stop_band_m))


def needs_full(case: CaseResult, criterion_m: float, band_m: float) -> bool:
    """True when a reduced case lies within ``band_m`` of the criterion (or is not finite).

    (A case stopped in pass 1 lies at least ``band_m`` below it: never, unless not finite.)
    """
    c = case.min_clearance_m
    return not math.isfinite(c) or abs(c - criterion_m) <= band_m


@dataclass(frozen=True)
class ScreenedEnvelope:
    """A screened envelope and how it was made.

    Attributes
    ----------
    envelope
        The envelope: one case per grid point present, full where re-run, else reduced.
    band_m
        The re-run band [m].
    rerun
        Number of cases run on the full model in pass 2 by this call.
    reduced_run
        Number of cases run on the reduced model in pass 1 by this call.
    stop
        Pass 1 stopped its cases below the criterion minus the band (:func:`screen_level`).
    """

    envelope: Envelope
    band_m: float
    rerun: int
    reduced_run: int
    stop: bool = True

    @property
    def cases_stopped(self) -> int:
        """Cases of the envelope stopped in pass 1 (:attr:`CaseResult.truncated`, model reduced)."""
        return sum(1 for c in self.envelope.cases if c.truncated)

    @property
    def cases_full(self) -> int:
        """Cases of the envelope that are the full model's."""
        return sum(1 for c in self.envelope.cases if c.model == "full")

    @property
    def cases_reduced(self) -> int:
        """Cases of the envelope that are the reduced model's."""
        return sum(1 for c in self.envelope.cases if c.model == "reduced")


def run_screened_envelope(
    grid: EnvelopeGrid,
    setup: EnvelopeSetup,
    band_m: float = DEFAULT_BAND_M,
    *,
    stop: bool = True,
    workers: int | None = None,
    scheduler_address: str | None = None,
    done: Iterable[CaseResult] = (),
    on_case: Callable[[CaseResult], None] | None = None,
    on_pass2: Callable[[int], None] | None = None,
) -> ScreenedEnvelope:
    """Run the screened envelope (pass 1 reduced, pass 2 full within ``band_m``; module docstring).

    Parameters
    ----------
    grid
        WOD speeds and directions.
    setup
        The full model's setup (its settings the defaults the reduced model is validated for).
    band_m
        Re-run band around the criterion [m], at least the validated bound
        (:func:`check_band`).
    stop
        Stop a pass-1 case once its clearance is at or below ``criterion - band_m`` (truncated
        row; module docstring) where the level's trajectory is validated; ``False``: every
        pass-1 case runs to the end.
    workers, scheduler_address
        As :func:`~blade_strike_ros.analysis.envelope.run_envelope`. On a local pool of two or
        more workers both passes share one pool; on Dask, pass 2 follows pass 1; with one worker
        both run in this process.
    done
        Cases already finished (resume), of either model: a grid point with a full case is
        final; one with only a reduced case is re-run on the full model when within the band.
    on_case
        Called with each new result (its ``model`` set) as it completes.
    on_pass2
        Called with the number of further pass-2 cases each time some are found, before they
        start (progress bar).

    Raises
    ------
    ConfigError
        A bad band or a setup the reduced model is not validated for (:func:`screening_setup`).
    """
    band = check_band(band_m)
    reduced_setup = screening_setup(setup, band if stop else None)
    criterion = setup.criterion()
    final: dict[tuple[int, int], CaseResult] = {}
    for c in done:
        ij = grid.index(c.speed_m_s, c.direction_rad)
        if ij is not None and (ij not in final or c.model == "full"):
            final[ij] = c.judged(criterion)
    counts = {"reduced": 0, "full": 0}

    def collect(result: CaseResult, model: str) -> None:
        counts[model] += 1
        result = dataclasses.replace(result, model=model)
        ij = grid.index(result.speed_m_s, result.direction_rad)
        if ij is not None:  # (always: the passes run grid points only)
            final[ij] = result
        if on_case is not None:
            on_case(result)

    def within_band(results: Iterable[CaseResult]) -> list[EnvelopeCase]:
        """Full-model cases of the grid points of reduced ``results`` within the band (announced)."""
        found = {grid.index(r.speed_m_s, r.direction_rad) for r in results if needs_full(r, criterion, band)}
        points = sorted(ij for ij in found if ij is not None)
        if points and on_pass2 is not None:
            on_pass2(len(points))
        return [EnvelopeCase(setup, grid.speeds_m_s[i], grid.directions_rad[j]) for i, j in points]

    pass1 = [EnvelopeCase(reduced_setup, grid.speeds_m_s[i], grid.directions_rad[j])
             for i in range(grid.shape[0]) for j in range(grid.shape[1]) if (i, j) not in final]
    n_workers = workers if workers is not None else default_workers()
    if scheduler_address is None and n_workers >= 2 and pass1:
        # one pool: each pass-1 batch's pass-2 cases are fed to it as the batch finishes
        resumed = within_band(c for c in final.values() if c.model == "reduced")  # (an interrupted screen's)
        pass1 = resumed + [pass1[i] for i in interleaved(len(pass1), n_workers)]

        def model_of(case: EnvelopeCase) -> str:
            return "reduced" if case.setup is reduced_setup else "full"

        run_cases_then(pass1, lambda batch, results: within_band(
                           r for c, r in zip(batch, results) if model_of(c) == "reduced"),
                       n_workers, lambda index, result: collect(result, model_of(pass1[index])),
                       lambda _case, result: collect(result, "full"))
    else:
        run_cases(pass1, workers=workers, scheduler_address=scheduler_address,
                  on_result=lambda _index, result: collect(result, "reduced"))
        run_cases(within_band(c for c in final.values() if c.model == "reduced"), workers=workers,
                  scheduler_address=scheduler_address, on_result=lambda _index, result: collect(result, "full"))
    cases = tuple(final[ij] for ij in sorted(final))
    return ScreenedEnvelope(Envelope(grid, cases, float(criterion)), band, counts["full"], counts["reduced"],
                            reduced_setup.stop_when_unsafe)
