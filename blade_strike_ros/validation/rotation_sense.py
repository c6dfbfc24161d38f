"""Which rotation sense the paper's Fig. 7 asymmetry points to, under our model (issue 13, point 3).

The H-46 aft rotor's sense of rotation is not stated in the paper; Zilliac and Long (AHS Forum 1999, quoted
second-hand) say it turns clockwise. The model's mirror property (``model/rotation.py``; tested: a cw
rotor in wind from psi equals the ccw rotor in wind from -psi) makes the envelope of one sense the
other's mirrored about the ship's centre line, so one baseline sweep (of either sense) scores both
against the paper's words on Fig. 7 (Keller & Smith 1999: "limited to wind speeds of 30 kn for port WOD
conditions and ... 35 kn for most starboard WOD conditions ... up to 40 kn for WOD directions of
45-75 deg"), on the paper's psi_wod axis with 90 deg = starboard as its words put it.

Issue 13's outcome: ccw on the paper's psi_wod reproduces the paper best, so that is the *paper
configuration* (``config/h46_paper.yaml``) every comparison with the paper runs on; the paper writes
its gust in the hub frame (eqs. 11-12), i.e. its psi_wod would turn with its rotor. The real aircraft
(``config/h46.yaml``) is the same rotor in cw with the same calibration; in our direction convention
(fixed by the ROS interface) its envelope is the paper configuration's mirrored. Reading A
(``config/h46_cw.yaml``) is the alternative: cw scored on our axis with its own strike deflection.
This is evidence from the model, not a source: it says which sense makes *our* blade reproduce the
paper's asymmetry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from blade_strike_ros.analysis.envelope import Envelope, strike_deflection_interval
from blade_strike_ros.errors import ConfigError
from blade_strike_ros.units import KNOT_M_S

#: Limit assigned to a direction already unsafe at the lowest grid speed [kn].
BELOW_GRID_KN = 5.0


def fig7_target_kn(direction_deg: float) -> float:
    """The paper's Fig. 7 limit in words: 40 kn at 45-75 deg, 35 starboard (0-180), 30 port [kn]."""
    d = direction_deg % 360.0
    if 45.0 <= d <= 75.0:
        return 40.0
    return 35.0 if d < 180.0 else 30.0


def mirrored_limits_kn(directions_deg: np.ndarray, limits_kn: np.ndarray) -> np.ndarray:
    """Per-direction limits of the mirrored rotor: the limit at psi is the original's at -psi.

    Raises
    ------
    ValueError
        When the grid does not hold -psi for every psi (it must be symmetric about the bow).
    """
    index = {round(float(d) % 360.0, 6): i for i, d in enumerate(directions_deg)}
    out = np.empty_like(np.asarray(limits_kn, float))
    for i, d in enumerate(directions_deg):
        j = index.get(round(float(-d) % 360.0, 6))
        if j is None:
            raise ValueError(f"directions: {-d % 360.0:g} deg missing; the grid must be symmetric about the bow")
        out[i] = limits_kn[j]
    return out


def grid_directions_deg(envelope: Envelope) -> np.ndarray:
    """The envelope's WOD directions in degrees, rounded to 1e-6 deg (the CSV stores radians)."""
    return np.round(np.degrees(np.asarray(envelope.grid.directions_rad, float)), 6)


@dataclass(frozen=True)
class SenseScore:
    """How one rotation sense's baseline envelope compares with the paper's Fig. 7 words."""

    sense: str
    strike_m: float  # strike tip deflection the limits were judged with [m]
    rms_kn: float  # RMS over directions of (limit - fig7_target_kn)
    limits_kn: tuple[float, ...]
    strike_interval_m: tuple[float, float]  # strike deflections giving 45-75 deg safe to 40, not 45 kn


def limits_at_strike_kn(envelope: Envelope, strike_m: float) -> np.ndarray:
    """Per-direction highest grid speed up to which every case is safe, for a strike deflection.

    A case is safe when ``strike_m - max_downward_tip_deflection > criterion`` (the strike
    deflection does not change the transients: docs/design.md, "Rotor model data").
    Directions unsafe at the lowest speed get :data:`BELOW_GRID_KN`.
    """
    speeds = np.asarray(envelope.grid.speeds_m_s, float)
    deg = grid_directions_deg(envelope)
    defl = np.full((speeds.size, deg.size), np.inf)
    for c in envelope.cases:
        ij = envelope.grid.index(c.speed_m_s, c.direction_rad)
        if ij is not None:
            defl[ij] = c.max_downward_tip_deflection_m
    safe = strike_m - defl > envelope.criterion_m
    out = np.full(deg.size, BELOW_GRID_KN)
    for j in range(deg.size):
        run = 0
        while run < speeds.size and safe[run, j]:
            run += 1
        if run:
            out[j] = round(speeds[run - 1] / KNOT_M_S, 6)
    return out


def other_sense(sense: str) -> str:
    """The mirrored rotation sense (``ccw`` <-> ``cw``)."""
    if sense not in ("ccw", "cw"):
        raise ConfigError(f"rotor.rotation: expected ccw or cw, got {sense!r}")
    return "cw" if sense == "ccw" else "ccw"


def score_senses(baseline: Envelope, strike_m: float, sense: str = "cw",
                 other_strike_m: float | None = None) -> tuple[SenseScore, SenseScore, SenseScore]:
    """Score the swept sense and its mirror against Fig. 7.

    Parameters
    ----------
    baseline
        The baseline sweep, run in rotation ``sense``.
    strike_m
        The rotor file's strike deflection (calibrated on this sweep) [m].
    sense
        Rotation sense the sweep was run in (``ccw`` or ``cw``).
    other_strike_m
        The mirrored sense's own strike deflection [m] (e.g. its rotor file's); ``None``: the
        rule of :mod:`~blade_strike_ros.validation.strike_fit` (inside its Fig. 7 interval, the
        value that fits all of Fig. 7 best).

    Returns
    -------
    The swept sense with ``strike_m``, the mirrored sense with ``strike_m``, and the mirrored sense
    with its own strike deflection.
    """
    other = other_sense(sense)
    deg = grid_directions_deg(baseline)
    targets = np.array([fig7_target_kn(d) for d in deg])
    # the mirrored rotor at 45-75 deg is this sweep at 285-315 deg
    intervals = {s: strike_deflection_interval(baseline.cases, np.radians(sector), 40 * KNOT_M_S,
                                               45 * KNOT_M_S, baseline.criterion_m)
                 for s, sector in ((sense, (45.0, 60.0, 75.0)), (other, (315.0, 300.0, 285.0)))}
    if other_strike_m is None:
        from blade_strike_ros.validation.strike_fit import fit_strike_deflection

        lo, hi = intervals[other]
        other_strike_m = fit_strike_deflection(baseline, mirror=True).strike_m if lo < hi else strike_m

    def score(s: str, strike: float) -> SenseScore:
        limits = limits_at_strike_kn(baseline, strike)
        if s != sense:
            limits = mirrored_limits_kn(deg, limits)
        return SenseScore(s, strike, float(np.sqrt(np.mean((limits - targets) ** 2))),
                          tuple(float(x) for x in limits),
                          (float(intervals[s][0]), float(intervals[s][1])))

    return score(sense, strike_m), score(other, strike_m), score(other, other_strike_m)


def rotation_sense_lines(baseline: Envelope, strike_m: float, sense: str = "cw",
                         other_strike_m: float | None = None) -> list[str]:
    """Markdown lines for docs/studies.md: both senses against Fig. 7, and what it suggests.

    ``baseline`` is the shipped rotor's sweep in rotation ``sense`` judged with ``strike_m``;
    ``other_strike_m`` is the mirrored sense's own strike deflection (see :func:`score_senses`).
    A grid that is not symmetric about the bow or misses 40/45 kn in the 45-75 or 285-315 deg
    sectors (a reduced study grid) gets one line saying so instead.
    """
    try:
        here, other_same, other = score_senses(baseline, strike_m, sense, other_strike_m)
    except (ValueError, ConfigError) as exc:
        return ["### Rotation sense against Fig. 7's asymmetry (issue 13, point 3)", "",
                f"Not scored on this grid: {exc}.", ""]
    deg = grid_directions_deg(baseline)

    def sector(score: SenseScore, lo: float, hi: float) -> str:
        return ", ".join(f"{x:.0f}" if x > BELOW_GRID_KN else "<10"
                         for d, x in zip(deg, score.limits_kn) if lo <= d <= hi)

    better = here if here.rms_kn <= other.rms_kn else other
    lines = [
        "### Rotation sense against Fig. 7's asymmetry (issue 13, point 3)",
        "",
        "The paper does not say which way the H-46 aft rotor turns. A source does: G. Zilliac and K. Long,",
        "\"Modeling of H-46 Tip Strikes\", AHS 55th Annual Forum, 1999 (NASA NTRS 20020073383,",
        "https://ntrs.nasa.gov/citations/20020073383): \"The H-46 rear rotor rotates clockwise (opposite to that of",
        "most single rotor helicopters in the U.S.)\". The quotation was found in a public source file",
        "(`us_ch46_seaknight.js`, code index) that cites the paper; the paper itself was not opened here. Web",
        "pages and documentation on the CH-46 / Vertol 107 / CH-47, NATOPS and FM 3-04.203 say only that",
        "tandem rotors counter-rotate; the stored copies of Keller's 2001 thesis and of Geyer & Smith (1995)",
        "could be searched only by their opening pages, and no source found says ccw. The paper's blade is the",
        "aft rotor's, so the real aircraft turns cw. A cw rotor in wind from psi is the ccw rotor in wind from",
        "-psi (`model/rotation.py`, tested), so the other sense's envelope is the baseline above mirrored about",
        "the centre line (`validation/rotation_sense.py`). Both against the paper's words (40 kn at 45-75 deg,",
        "35 kn starboard, 30 kn port) on the paper's psi_wod axis, with its 90 deg as starboard; the other",
        "sense also with its own strike deflection:",
        "",
        "| sense | strike deflection [m] | RMS of the per-direction limits vs Fig. 7 [kn] | 45-75 deg [kn] "
        "| starboard 90-150 deg [kn] | port 210-330 deg [kn] | strike interval for Fig. 7's 45-75 deg [m] |",
        "|---|---|---|---|---|---|---|",
    ]
    for s in (here, other_same, other):
        lo, hi = s.strike_interval_m
        interval = f"({lo:.3f}, {hi:.3f}]" if lo < hi else "none"
        lines.append(f"| {s.sense} | {s.strike_m:.3f} | {s.rms_kn:.1f} | {sector(s, 45, 75)} | "
                     f"{sector(s, 90, 150)} | {sector(s, 210, 330)} | {interval} |")
    lines += [
        "",
        f"Under our model the paper's asymmetry is reproduced better by **{better.sense}** (RMS "
        f"{here.rms_kn:.1f} kn {here.sense} at {here.strike_m:.3f} m; {other.sense} {other.rms_kn:.1f} kn at "
        f"{other.strike_m:.3f} m, {other_same.rms_kn:.1f} kn at {here.strike_m:.3f} m). The source says cw and",
        "the fit prefers ccw; both hold if the paper's psi_wod turns with its rotor: the paper writes its gust",
        "in the hub frame (eqs. 11-12: the upflow of the linear gust peaks at blade azimuth psi = pi - psi_wod,",
        "so psi_wod is tied to the blade azimuth), and a rotor analysis with psi = integral of Omega dt",
        "(eq. 1a) runs psi in the rotor's own sense. Then the paper's analysis is our ccw model on the paper's",
        "psi_wod axis, and the real (cw) aircraft in our convention (90 deg = starboard, fixed by the ROS",
        "interface) is that model mirrored. The paper's Fig. 2 (the frames) is not in the text we have, and its",
        "port/starboard words do not settle it (the Fig. 9 paragraph speaks of 'port winds' and then lists",
        "120-150 and 225-330 deg, one of which is starboard in either convention).",
        "",
        "So (issue 13): the unknowns are calibrated in the configuration that reproduces the paper's analysis,",
        f"the **paper configuration** (`config/h46_paper.yaml`, {here.sense}, strike {here.strike_m:.3f} m; every",
        "study in this report runs on it), and applied to the real aircraft: the shipped `config/h46.yaml` is",
        f"the same rotor in cw with the same strike deflection (the {other_same.sense} row at {here.strike_m:.3f} m: "
        "its limits on our",
        "direction axis, i.e. this envelope mirrored; `config/envelopes/baseline.csv`). **Reading A**, the",
        "alternative, scores the cw rotor on our axis with its own strike deflection (the last row;",
        "`config/h46_cw.yaml`); its joint calibration and advisor skill are below and in `docs/data/cw/`.",
        "",
    ]
    if not math.isfinite(here.rms_kn + other.rms_kn + other_same.rms_kn):
        raise ValueError("rotation sense: non-finite score")
    return lines


def write_product_envelope(config: str | Path, out: str | Path, workers: int | None = 1) -> Envelope:
    """Sweep the baseline envelope of a rotor file (the shipped cw aircraft) into ``out``.

    The same setup as the studies' baseline (:func:`blade_strike_ros.analysis.studies.
    baseline_envelope_setup`: standard controls, uniform gust alpha_w 15 deg, run-up, 11 x 24
    grid). Rows of ``out`` with this setup are reused; ``out`` is rewritten with this setup's
    rows only. For the shipped ``config/h46.yaml`` (cw) the result is the paper configuration's
    ``docs/data/baseline_envelope.csv`` mirrored (``test/test_envelope_image.py`` checks it).
    """
    import csv
    import shutil
    import tempfile

    from blade_strike_ros.analysis.studies import StudyOptions, baseline_envelope_setup, run_cached_envelope
    from blade_strike_ros.model.rotor_config import load_rotor_config

    out = Path(out)
    with tempfile.TemporaryDirectory() as tmp:
        cache = Path(tmp) / "baseline_envelope.csv"
        if out.exists():
            shutil.copyfile(out, cache)
        options = StudyOptions(rotor=load_rotor_config(config), workers=workers, cache_dir=Path(tmp))
        setup = baseline_envelope_setup(options)
        envelope = run_cached_envelope(options.grid, setup, options, cache.name)
        setup_id = setup.transient_id()  # the id the case store keys its rows by
        with cache.open(newline="") as handle:
            rows = list(csv.reader(handle))
        column = rows[0].index("setup_id")
        kept = [rows[0]] + [r for r in rows[1:] if len(r) > column and r[column] == setup_id]
        out.parent.mkdir(parents=True, exist_ok=True)
        with out.open("w", newline="") as handle:
            csv.writer(handle).writerows(kept)
    return envelope


def main(argv: list[str] | None = None) -> int:
    """``python -m blade_strike_ros.validation.rotation_sense``: write the shipped baseline envelope."""
    import argparse

    parser = argparse.ArgumentParser(description=write_product_envelope.__doc__.split("\n")[0] if
                                     write_product_envelope.__doc__ else None)
    parser.add_argument("--config", default="config/h46.yaml", help="rotor file (default: the shipped cw H-46)")
    parser.add_argument("--out", default="config/envelopes/baseline.csv")
    parser.add_argument("--workers", type=int, default=1)
    args = parser.parse_args(argv)
    if args.workers < 1:
        parser.error("--workers: expected >= 1")
    envelope = write_product_envelope(args.config, args.out, args.workers)
    print(f"wrote {args.out}: {len(envelope.cases)} cases, safe-area fraction {envelope.safe_area_fraction():.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
