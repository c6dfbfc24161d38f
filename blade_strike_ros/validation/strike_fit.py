"""The strike tip deflection chosen by the error against all of Fig. 7, inside the Fig.-7 interval.

The fuselage (tunnel) geometry is not published; the rotor file's
``strike.strike_tip_deflection_m`` turns the maximum downward tip deflection into the clearance
(docs/design.md, "Rotor model data"). One statement of Keller & Smith (1999), Fig. 7, pins it to
an interval: the baseline run-up envelope (standard controls, uniform gust alpha_w = 15 deg) is
safe up to 40 kn and unsafe at 45 kn for WOD 45-75 deg for any value in ``(low, high]``
(:func:`~blade_strike_ros.analysis.envelope.strike_deflection_interval`). Session 10 took the
middle of that interval. This module chooses **inside** it the value that reproduces the rest of
Fig. 7 best.

Metric
------
The paper's words on Fig. 7, digitised per grid direction by
:func:`~blade_strike_ros.validation.rotation_sense.fig7_target_kn` (40 kn at 45-75 deg, 35 kn
for the other starboard directions 0-180 deg, 30 kn for port 180-345 deg), against the
envelope's highest safe speed per direction (every lower speed safe too;
:func:`~blade_strike_ros.validation.rotation_sense.limits_at_strike_kn`, directions unsafe at
the lowest speed count 5 kn): the RMS over the grid's directions [kn]. It is the "RMS of the
per-direction limits vs Fig. 7" of docs/studies.md's rotation-sense table.

Method (exact, no candidate grid)
---------------------------------
A case is safe when ``strike - max_downward_tip_deflection > criterion``, so the strike
deflection does not change the transients and the envelope changes only where the strike
deflection crosses a case's ``deflection + criterion`` (a breakpoint). The breakpoints inside
the interval cut it into pieces ``(b_k, b_k+1]`` on each of which every limit, hence the
metric, is constant; each piece is evaluated once, at its middle. Neighbouring pieces with the
same limits in every direction form a *run* (one envelope boundary). The candidates are the
runs.

Choice and tie-breaking (deterministic)
---------------------------------------
1. the smallest RMS (equal within 1e-9 kn);
2. among those, the widest run (the largest margin against small changes of the deflections:
   the lead's rule of session 10, "the middle of the interval", applied to the run);
3. then the lower run (a smaller strike deflection judges more cases unsafe: the cautious
   side).

The value is the middle of the chosen run, rounded to :data:`RESOLUTION_M` (1 mm) when the
rounded value stays inside the run (it always does for runs wider than 1 mm).

Command (prints the JSON; runs nothing, reads the paper configuration's cached baseline
sweep ``docs/data/baseline_envelope.csv``; ``--run`` computes missing cases, one process)::

    python -m blade_strike_ros.validation.strike_fit --config config/h46_paper.yaml
    python -m blade_strike_ros.validation.strike_fit --config config/h46_paper.yaml --mirror \
        --compare config/h46_cw.yaml  # reading A

``--mirror`` scores the mirrored rotation sense (the ccw sweep's envelope mirrored about the
centre line, psi_wod -> -psi_wod; its 45-75 deg are the sweep's 285-315 deg), i.e. reading A
(``config/h46_cw.yaml``, docs/studies.md).
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from blade_strike_ros.analysis.envelope import Envelope, strike_deflection_interval
from blade_strike_ros.errors import ConfigError
from blade_strike_ros.units import KNOT_M_S
from blade_strike_ros.validation.rotation_sense import (
    fig7_target_kn,
    grid_directions_deg,
    limits_at_strike_kn,
    mirrored_limits_kn,
)

#: Rounding of the chosen strike deflection [m].
RESOLUTION_M = 0.001
#: Breakpoints closer than this are one [m].
_MERGE_M = 1e-9
#: Metrics equal within this are a tie [kn].
_TIE_KN = 1e-9
#: The Fig.-7 statement that bounds the interval: these directions safe to 40 kn, unsafe at 45 [deg].
FIG7_SECTOR_DEG: tuple[float, ...] = (45.0, 60.0, 75.0)


@dataclass(frozen=True)
class StrikeRun:
    """Strike deflections ``(low_m, high_m]`` giving one envelope boundary.

    Attributes
    ----------
    low_m, high_m
        Ends of the run [m] (low exclusive, high inclusive).
    rms_kn
        RMS over the directions of (limit - Fig. 7 target) [kn].
    limits_kn
        Highest safe speed per direction [kn] (on the scored axis: mirrored with ``mirror``).
    """

    low_m: float
    high_m: float
    rms_kn: float
    limits_kn: tuple[float, ...]

    @property
    def width_m(self) -> float:
        """``high_m - low_m`` [m]."""
        return self.high_m - self.low_m


@dataclass(frozen=True)
class StrikeFit:
    """The chosen strike deflection and everything it was chosen from.

    Attributes
    ----------
    strike_m
        The chosen strike tip deflection [m].
    rms_kn
        Its metric [kn].
    chosen
        The run it lies in.
    interval_m
        ``(low, high]`` [m] of the Fig.-7 statement (45-75 deg safe to 40 kn, unsafe at 45).
    runs
        Every candidate run, in increasing strike deflection, covering the interval.
    directions_deg, targets_kn
        The grid directions [deg] and Fig. 7's target per direction [kn].
    mirror
        True when the mirrored rotation sense was scored (reading A).
    """

    strike_m: float
    rms_kn: float
    chosen: StrikeRun
    interval_m: tuple[float, float]
    runs: tuple[StrikeRun, ...]
    directions_deg: tuple[float, ...]
    targets_kn: tuple[float, ...]
    mirror: bool

    def as_json(self) -> dict[str, Any]:
        """JSON payload of the command."""
        def run(r: StrikeRun) -> dict[str, Any]:
            return {"low_m": r.low_m, "high_m": r.high_m, "rms_kn": r.rms_kn, "limits_kn": list(r.limits_kn)}

        return {"strike_tip_deflection_m": self.strike_m, "rms_kn": self.rms_kn, "chosen_run": run(self.chosen),
                "interval_m": list(self.interval_m), "mirror": self.mirror,
                "directions_deg": list(self.directions_deg), "targets_kn": list(self.targets_kn),
                "rule": RULE, "runs": [run(r) for r in self.runs]}


#: The rule in one sentence (the JSON and the rotor files' notes).
RULE = ("inside the interval that makes WOD 45-75 deg safe to 40 kn and unsafe at 45 kn, the strike deflection "
        "minimising the RMS over the grid directions of (highest safe speed - Fig. 7's 40 kn at 45-75 deg, 35 kn "
        "other starboard, 30 kn port); exact over the runs between the cases' breakpoints (deflection + "
        "criterion); ties: the widest run, then the lower; the run's middle rounded to 1 mm")


def fig7_rms_kn(envelope: Envelope, strike_m: float, *, mirror: bool = False) -> float:
    """RMS over the envelope's directions of (highest safe speed - Fig. 7 target) [kn].

    Parameters
    ----------
    envelope
        A baseline sweep (its deflections; the strike deflection it was judged with is ignored).
    strike_m
        Strike tip deflection to judge it with [m].
    mirror
        Score the mirrored rotation sense (limit at psi = the sweep's at -psi).
    """
    deg = grid_directions_deg(envelope)
    limits = limits_at_strike_kn(envelope, strike_m)
    if mirror:
        limits = mirrored_limits_kn(deg, limits)
    targets = np.array([fig7_target_kn(float(d)) for d in deg])
    return float(np.sqrt(np.mean((limits - targets) ** 2)))


def fit_strike_deflection(envelope: Envelope, *, mirror: bool = False,
                          sector_deg: Sequence[float] = FIG7_SECTOR_DEG) -> StrikeFit:
    """The strike deflection inside the Fig.-7 interval that fits all of Fig. 7 best (module docstring).

    Parameters
    ----------
    envelope
        Complete baseline sweep (Fig. 7 setup) with whole-run deflections.
    mirror
        Score the mirrored rotation sense: the interval from the sweep's ``-sector_deg``
        directions and the limits mirrored (reading A).
    sector_deg
        Directions that must be safe to 40 kn and unsafe at 45 kn (on the scored axis) [deg].

    Raises
    ------
    ConfigError
        When the sweep is incomplete, truncated, misses 40/45 kn in the sector, is not
        symmetric about the bow (``mirror``), or no strike deflection gives the statement.
    """
    if not envelope.complete:
        raise ConfigError("strike fit: the envelope misses cases; the fit needs the whole baseline grid",
                          field="envelope")
    sweep_sector = [(-d) % 360.0 for d in sector_deg] if mirror else [float(d) for d in sector_deg]
    low, high = strike_deflection_interval(envelope.cases, np.radians(sweep_sector), 40 * KNOT_M_S,
                                           45 * KNOT_M_S, envelope.criterion_m)
    if not low < high:
        raise ConfigError(f"strike fit: no strike deflection makes {', '.join(f'{d:g}' for d in sector_deg)} deg "
                          f"safe to 40 kn and unsafe at 45 kn (interval ({low:.3f}, {high:.3f}] m is empty)",
                          field="strike_tip_deflection_m")
    deg = grid_directions_deg(envelope)
    targets = np.array([fig7_target_kn(float(d)) for d in deg])
    breaks = np.unique(np.array([c.max_downward_tip_deflection_m for c in envelope.cases]) + envelope.criterion_m)
    inside = breaks[(breaks > low + _MERGE_M) & (breaks < high - _MERGE_M)]
    edges = [low]
    for b in inside:
        if b - edges[-1] > _MERGE_M:
            edges.append(float(b))
    edges.append(high)

    def limits_at(strike: float) -> np.ndarray:
        lim = limits_at_strike_kn(envelope, strike)
        return mirrored_limits_kn(deg, lim) if mirror else lim

    runs: list[StrikeRun] = []
    for a, b in zip(edges[:-1], edges[1:]):
        lim = limits_at(0.5 * (a + b))
        limits = tuple(float(x) for x in lim)
        if runs and runs[-1].limits_kn == limits:
            runs[-1] = StrikeRun(runs[-1].low_m, float(b), runs[-1].rms_kn, limits)
        else:
            runs.append(StrikeRun(float(a), float(b), float(np.sqrt(np.mean((lim - targets) ** 2))), limits))
    best_rms = min(r.rms_kn for r in runs)
    tied = [r for r in runs if r.rms_kn <= best_rms + _TIE_KN]
    widest = max(r.width_m for r in tied)
    chosen = next(r for r in tied if r.width_m >= widest - _MERGE_M)  # runs are in increasing order
    middle = 0.5 * (chosen.low_m + chosen.high_m)
    rounded = round(round(middle / RESOLUTION_M) * RESOLUTION_M, 6)
    strike = rounded if chosen.low_m < rounded <= chosen.high_m else middle
    return StrikeFit(strike, chosen.rms_kn, chosen, (float(low), float(high)), tuple(runs),
                     tuple(float(d) for d in deg), tuple(float(t) for t in targets), mirror)


def fit_markdown(fit: StrikeFit, file_strike_m: float, label: str) -> list[str]:
    """docs/studies.md lines: the rule's value, its run, and the rotor file's value against it."""
    file_rms = next((r.rms_kn for r in fit.runs if r.low_m < file_strike_m <= r.high_m), math.nan)
    same = abs(file_strike_m - fit.strike_m) < 0.5 * RESOLUTION_M
    lines = [
        f"- Inside the interval, the value fitting **all** of Fig. 7 best ({label}; `validation/strike_fit.py`: RMS "
        "over the 24 directions of the highest safe speed against 40 kn at 45-75 deg, 35 kn other starboard, "
        "30 kn port; exact over the runs of values between the cases' breakpoints; ties: the widest run, then "
        f"the lower): **{fit.strike_m:.3f} m**, the middle of ({fit.chosen.low_m:.3f}, {fit.chosen.high_m:.3f}] m, "
        f"RMS {fit.rms_kn:.2f} kn. Rotor file: {file_strike_m:.3f} m, RMS "
        + (f"{file_rms:.2f} kn" if math.isfinite(file_rms) else "- (outside the interval)")
        + (" (the rule's value)." if same else " (**not** the rule's value: update the rotor files)."),
        "",
        "| strike deflection [m] | RMS vs Fig. 7 [kn] | max safe 45-75 deg [kn] | 90-150 deg | 210-330 deg |",
        "|---|---|---|---|---|",
    ]
    deg = np.asarray(fit.directions_deg)

    def sector(r: StrikeRun, lo: float, hi: float) -> str:
        return ", ".join(f"{x:.0f}" for d, x in zip(deg, r.limits_kn) if lo <= d <= hi)

    for r in fit.runs:
        mark = "**" if r is fit.chosen else ""
        lines.append(f"| {mark}({r.low_m:.3f}, {r.high_m:.3f}]{mark} | {mark}{r.rms_kn:.2f}{mark} | "
                     f"{sector(r, 45, 75)} | {sector(r, 90, 150)} | {sector(r, 210, 330)} |")
    return lines + [""]


def main(argv: list[str] | None = None) -> int:
    """``python -m blade_strike_ros.validation.strike_fit``: print the chosen strike deflection as JSON."""
    from blade_strike_ros.analysis.studies import StudyOptions, baseline_envelope_setup, run_cached_envelope
    from blade_strike_ros.model.rotor_config import load_rotor_config

    parser = argparse.ArgumentParser(description="The strike deflection inside the Fig.-7 interval that fits all "
                                                 "of Fig. 7 best (JSON on stdout).")
    parser.add_argument("--config", default="config/h46_paper.yaml",
                        help="rotor file of the baseline sweep (default: the paper configuration, ccw)")
    parser.add_argument("--cache-dir", default="docs/data", help="directory of baseline_envelope.csv")
    parser.add_argument("--mirror", action="store_true",
                        help="score the mirrored rotation sense (reading A: config/h46_cw.yaml)")
    parser.add_argument("--run", action="store_true", help="run missing cases (one process) instead of failing")
    parser.add_argument("--compare", default=None,
                        help="rotor file whose strike deflection is scored beside the rule's (default: --config; "
                             "reading A: config/h46_cw.yaml)")
    parser.add_argument("--brief", action="store_true", help="leave the list of runs out of the JSON")
    args = parser.parse_args(argv)
    rotor = load_rotor_config(args.config)
    compared = load_rotor_config(args.compare) if args.compare else rotor
    options = StudyOptions(rotor=rotor, workers=1, cache_dir=Path(args.cache_dir), cached_only=not args.run)
    envelope = run_cached_envelope(options.grid, baseline_envelope_setup(options), options, "baseline_envelope.csv")
    fit = fit_strike_deflection(envelope, mirror=args.mirror)
    payload = fit.as_json()
    if args.brief:
        payload.pop("runs")
    payload["config"] = args.config
    payload["compared_file"] = args.compare or args.config
    payload["compared_strike_tip_deflection_m"] = compared.strike.strike_tip_deflection_m
    payload["compared_rms_kn"] = fig7_rms_kn(envelope, compared.strike.strike_tip_deflection_m, mirror=args.mirror)
    print(json.dumps(payload, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
