"""The strike deflection chosen inside the Fig.-7 interval by the error against all of Fig. 7 (validation/strike_fit.py)."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from blade_strike_ros.analysis.cases import CaseResult
from blade_strike_ros.analysis.envelope import Envelope, EnvelopeGrid, strike_deflection_interval
from blade_strike_ros.errors import ConfigError
from blade_strike_ros.model.rotor_config import load_rotor_config
from blade_strike_ros.plots.envelope_image import load_envelope_file
from blade_strike_ros.units import KNOT_M_S
from blade_strike_ros.validation.strike_fit import RESOLUTION_M, fig7_rms_kn, fit_strike_deflection, main

CRIT = 0.2032


def _words_kn(d: float) -> float:
    """The paper's words on Fig. 7, written out again here: 40 kn at 45-75, 35 starboard, 30 port."""
    d %= 360.0
    return 40.0 if 45.0 <= d <= 75.0 else (35.0 if d < 180.0 else 30.0)


def _envelope(deflection, speeds_kn, dirs_deg) -> Envelope:
    grid = EnvelopeGrid(tuple(v * KNOT_M_S for v in speeds_kn), tuple(math.radians(d) for d in dirs_deg))
    cases = tuple(CaseResult(v * KNOT_M_S, math.radians(d), 0.0, float(deflection(v, d)), False, False, 0.0, 0.0)
                  for v in speeds_kn for d in dirs_deg)
    return Envelope(grid, cases, CRIT)


def _rms_by_judging(env: Envelope, strike: float, mirror: bool = False) -> float:
    """The metric the long way: judge every case, take the envelope's own boundary (NaN -> 5 kn)."""
    judged = Envelope(env.grid, tuple(dataclasses.replace(c, safe=strike - c.max_downward_tip_deflection_m > CRIT)
                                      for c in env.cases), CRIT)
    limits = np.nan_to_num(judged.max_safe_speeds_m_s() / KNOT_M_S, nan=5.0)
    deg = np.degrees(np.asarray(env.grid.directions_rad))
    if mirror:
        at = {round(d % 360.0, 6): x for d, x in zip(deg, limits)}
        limits = np.array([at[round(-d % 360.0, 6)] for d in deg])
    return float(np.sqrt(np.mean((limits - np.array([_words_kn(d) for d in deg])) ** 2)))


def _smooth_sweep() -> Envelope:
    """24 directions x 30-50 kn; port deflects more, the limits cross the targets at several strikes."""
    def deflection(v: float, d: float) -> float:
        psi = math.radians(d)
        return 1.0 + 0.03 * (v - 30.0) - 0.08 * math.cos(psi - math.radians(60.0)) + 0.05 * math.sin(3 * psi)

    return _envelope(deflection, (30, 35, 40, 45, 50), range(0, 360, 15))


def test_chosen_value_lies_in_the_interval_and_minimises_the_metric():
    env = _smooth_sweep()
    fit = fit_strike_deflection(env)
    low, high = strike_deflection_interval(env.cases, np.radians([45, 60, 75]), 40 * KNOT_M_S, 45 * KNOT_M_S, CRIT)
    assert fit.interval_m == pytest.approx((low, high)) and low < high
    assert low < fit.strike_m <= high
    assert fit.chosen.low_m < fit.strike_m <= fit.chosen.high_m
    assert abs(fit.strike_m / RESOLUTION_M - round(fit.strike_m / RESOLUTION_M)) < 1e-6  # rounded to 1 mm
    # the runs tile the interval and differ from their neighbours
    assert len(fit.runs) >= 3
    assert fit.runs[0].low_m == pytest.approx(low) and fit.runs[-1].high_m == pytest.approx(high)
    for a, b in zip(fit.runs[:-1], fit.runs[1:]):
        assert a.high_m == b.low_m and a.limits_kn != b.limits_kn
    # the metric at the chosen value, computed by judging the cases
    assert fit.rms_kn == pytest.approx(_rms_by_judging(env, fit.strike_m), abs=1e-12)
    assert fig7_rms_kn(env, fit.strike_m) == pytest.approx(fit.rms_kn, abs=1e-12)
    # no candidate on a fine grid over the interval does better, and the best candidate equals it
    candidates = np.linspace(low, high, 2001)[1:]
    scores = np.array([_rms_by_judging(env, s) for s in candidates])
    assert fit.rms_kn <= scores.min() + 1e-12
    assert scores.min() == pytest.approx(fit.rms_kn, abs=1e-12)
    # each run's metric is the metric anywhere inside it
    for r in fit.runs:
        assert r.rms_kn == pytest.approx(_rms_by_judging(env, 0.5 * (r.low_m + r.high_m)), abs=1e-12)
    payload = fit.as_json()
    assert json.loads(json.dumps(payload))["strike_tip_deflection_m"] == fit.strike_m


def test_ties_go_to_the_widest_run_then_the_lower():
    # four directions, statement at 60 deg only; allowed deflection x = strike - criterion
    # 60 deg: safe to 40 kn for x in (1.00, 1.50]; 120 deg (target 35) reaches 40 kn for x > 1.10;
    # 240 deg (target 30) is 25 kn until x > a, then 30 kn; 300 deg stays at its 30 kn
    def sweep(a: float) -> Envelope:
        table = {60: {40: 1.00, 45: 1.50}, 120: {35: 0.05, 40: 1.10}, 240: {25: 0.05, 30: a}, 300: {30: 0.05}}

        def deflection(v: float, d: float) -> float:
            row = table[d]
            if v in row:
                return row[v]
            return 0.0 if v < min(row) else 9.0

        return _envelope(deflection, (25, 30, 35, 40, 45), (60, 120, 240, 300))

    # runs (1.00, 1.10] rms 2.5, (1.10, 1.15] rms 3.5, (1.15, 1.50] rms 2.5: the wider tied run wins
    fit = fit_strike_deflection(sweep(1.15), sector_deg=(60.0,))
    assert [round(r.rms_kn, 3) for r in fit.runs] == [2.5, round(math.sqrt(12.5), 3), 2.5]
    assert fit.chosen.low_m == pytest.approx(1.15 + CRIT) and fit.chosen.high_m == pytest.approx(1.50 + CRIT)
    assert fit.strike_m == pytest.approx(CRIT + 0.5 * (1.15 + 1.50), abs=0.5 * RESOLUTION_M + 1e-12)
    # runs (1.00, 1.10] and (1.40, 1.50] tie in metric and width: the lower wins
    fit = fit_strike_deflection(sweep(1.40), sector_deg=(60.0,))
    assert fit.chosen.low_m == pytest.approx(1.00 + CRIT) and fit.chosen.high_m == pytest.approx(1.10 + CRIT)
    assert fit.strike_m == pytest.approx(CRIT + 1.05, abs=0.5 * RESOLUTION_M + 1e-12)


def test_mirror_scores_the_mirrored_sweep():
    env = _smooth_sweep()
    mirrored = Envelope(env.grid, tuple(dataclasses.replace(c, direction_rad=(-c.direction_rad) % (2 * math.pi))
                                        for c in env.cases), CRIT)
    a, b = fit_strike_deflection(env, mirror=True), fit_strike_deflection(mirrored)
    assert a.strike_m == b.strike_m and a.interval_m == pytest.approx(b.interval_m)
    assert a.rms_kn == pytest.approx(_rms_by_judging(env, a.strike_m, mirror=True), abs=1e-12)


def test_impossible_or_incomplete_sweeps_are_refused():
    env = _smooth_sweep()
    flat = Envelope(env.grid, tuple(dataclasses.replace(c, max_downward_tip_deflection_m=1.0) for c in env.cases),
                    CRIT)
    with pytest.raises(ConfigError, match="no strike deflection"):
        fit_strike_deflection(flat)
    with pytest.raises(ConfigError, match="misses cases"):
        fit_strike_deflection(Envelope(env.grid, env.cases[1:], CRIT))


def test_rotor_files_carry_the_rules_values(capsys):
    """The shipped strike deflections are the rule's on the stored paper-configuration sweep."""
    sweep = load_envelope_file("docs/data/baseline_envelope.csv", criterion_m=CRIT)
    paper, shipped, reading_a = (load_rotor_config(f).strike.strike_tip_deflection_m
                                 for f in ("config/h46_paper.yaml", "config/h46.yaml", "config/h46_cw.yaml"))
    assert paper == shipped == pytest.approx(fit_strike_deflection(sweep).strike_m, abs=1e-9)
    assert reading_a == pytest.approx(fit_strike_deflection(sweep, mirror=True).strike_m, abs=1e-9)
    assert main(["--config", "config/h46_paper.yaml", "--brief"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["strike_tip_deflection_m"] == pytest.approx(paper) and "runs" not in out
    assert out["compared_rms_kn"] == pytest.approx(out["rms_kn"])
