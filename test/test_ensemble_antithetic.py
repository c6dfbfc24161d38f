"""Antithetic, stratified ensemble members (``ensemble_member_sampling: antithetic``) and the
tail estimate that accounts for the pairing (advisory/ensemble.py, advisory/tail.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import kstest, norm
from scipy.stats import t as student_t

from blade_strike_ros.advisory.ensemble import (
    EnsembleRequest,
    antithetic_pairs,
    member_draws,
    member_rolls,
    paired_normals,
    run_ensemble,
    symmetric_stratified_normals,
)
from blade_strike_ros.advisory.statistics import StatisticsSnapshot, estimate_wind, fit_roll
from blade_strike_ros.advisory.tail import ensemble_tail, predictive_moments, tail_estimate
from blade_strike_ros.model.turbulence import TurbulenceStatistics, generate_wind_history

STATS = TurbulenceStatistics.from_intensity((0.0, 18.0, 0.0), 0.15, 2.0, vertical_ratio=0.5)


def _estimate():
    h = generate_wind_history(STATS, 120.0, 11, dt_s=0.1)
    return estimate_wind(h.time_s, h.air_velocity_m_s)


def test_pairs_mirror_each_other_and_an_odd_member_is_independent():
    z = paired_normals(np.random.default_rng(0), 5, (3, 50), True)
    assert np.array_equal(z[1], -z[0]) and np.array_equal(z[3], -z[2])
    assert not np.allclose(np.abs(z[4]), np.abs(z[0]))
    assert antithetic_pairs(5, "antithetic") == 2 and antithetic_pairs(5, "independent") == 0
    with pytest.raises(ValueError, match="member sampling"):
        antithetic_pairs(5, "sobol")
    # independent: exactly the generator's normals (the old draws, bit for bit)
    assert np.array_equal(paired_normals(np.random.default_rng(4), 3, (2,), False),
                          np.random.default_rng(4).standard_normal((3, 2)))


def test_symmetric_latin_hypercube_is_standard_normal_and_covers_every_stratum():
    rng = np.random.default_rng(1)
    draws = np.concatenate([symmetric_stratified_normals(rng, 7, 6) for _ in range(3000)])
    # every member is marginally N(0, 1) (the odd 7th included)
    for col in range(6):
        assert kstest(draws[:, col], "norm").pvalue > 1e-3
    one = symmetric_stratified_normals(np.random.default_rng(2), 6, 6)
    assert np.allclose(one[0::2], -one[1::2])
    # the 3 pairs' magnitudes fall one in each third of the half-normal
    strata = np.floor(3 * (2 * norm.cdf(np.abs(one[0::2])) - 1)).astype(int)
    for col in range(6):
        assert sorted(strata[:, col]) == [0, 1, 2]


def test_antithetic_members_keep_the_gauss_markov_statistics():
    """Each member is still a stationary Gauss-Markov history with the estimated mean, sigma
    and time scale (mean, variance, lag autocorrelation), and a pair's unit histories are
    exactly opposite."""
    est = _estimate()
    d = member_draws(est, 401, 40.0, np.random.default_rng(0), sampling="antithetic")
    assert np.array_equal(d.unit[1::2], -d.unit[0::2])
    assert np.all(d.time_scales_s == est.time_scale_s)
    # the members' drawn means and sigmas: normal about the estimates with their errors
    assert d.means[:, 1].mean() == pytest.approx(est.mean_m_s[1], abs=1e-9 + 1e-12)
    assert d.means[:, 1].std() == pytest.approx(est.mean_stderr_m_s[1], rel=0.1)
    assert d.sigmas[:, 1].std() == pytest.approx(est.sigma_stderr_m_s[1], rel=0.15)
    u = d.unit[0::2, :, 1]  # the first of each pair: 200 independent unit histories
    assert u.mean() == pytest.approx(0.0, abs=0.1)
    assert u[:, 200].var() == pytest.approx(1.0, rel=0.2)
    assert np.mean(u * u) == pytest.approx(1.0, rel=0.1)
    a = math.exp(-0.1 / est.time_scale_s)
    for lag in (1, round(est.time_scale_s / 0.1)):
        rho = np.mean(u[:, :-lag] * u[:, lag:]) / np.mean(u * u)
        assert rho == pytest.approx(a ** lag, abs=0.06)
    w = d.winds[1:, :, 1]
    assert w.mean() == pytest.approx(est.mean_m_s[1], abs=0.05)
    expected_var = np.mean(d.sigmas[:, 1] ** 2) + np.var(d.means[:, 1])
    assert w[:, 200].var() == pytest.approx(expected_var, rel=0.2)
    # repeatable: the same seed gives the same members
    again = member_draws(est, 401, 40.0, np.random.default_rng(0), sampling="antithetic")
    assert np.array_equal(again.winds, d.winds)


def test_antithetic_roll_errors_mirror_in_pairs():
    t = 100.0 + np.arange(0.0, 60.0, 0.1)
    good = fit_roll(t, 0.05 * np.sin(2 * math.pi * t / 10.0) + 1e-4 * np.sin(37 * t))
    rolls, how = member_rolls(good, 160.0, 7, 25.0, 10.0, np.random.default_rng(1), antithetic=True)
    assert how == "fitted"
    amp = np.array([r.amplitude_rad for r in rolls[1:]])
    assert amp[0] + amp[1] == pytest.approx(2 * good.amplitude_rad, rel=1e-9)


def test_predictive_moments_reduce_to_iid_and_are_unbiased_for_pairs():
    x = np.array([0.3, 0.5, 0.4, 0.9, 0.1])
    m, s, se, dof = predictive_moments(x, 0)
    assert (m, s, se, dof) == pytest.approx((x.mean(), x.std(ddof=1), x.std(ddof=1) / math.sqrt(5), 4))
    # pair-exchangeable population x = a z + b e (pair: z mirrored, e independent), rho =
    # (b^2 - a^2) / (a^2 + b^2); 6 members = 3 pairs, and 5 = 2 pairs + 1
    rng = np.random.default_rng(5)
    for a, b in ((1.0, 0.3), (0.6, 0.8), (0.0, 1.0)):
        for n in (6, 5):
            p = n // 2
            reps = 20000
            z = paired_normals(rng, n, (reps,), True).T  # (reps, n)
            x = 2.0 + a * z + b * rng.standard_normal((reps, n))
            est = [predictive_moments(row, p) for row in x]
            var = np.array([e[1] ** 2 for e in est])
            assert var.mean() == pytest.approx(a * a + b * b, rel=0.03)
            # var(xbar): unbiased before it is limited at 0, so at worst conservative
            var_mean = np.array([e[2] ** 2 for e in est]).mean()
            true_var_mean = x.mean(axis=1).var()
            assert 0.95 * true_var_mean - 2e-3 <= var_mean <= 1.5 * true_var_mean + 0.01
            assert var_mean < (a * a + b * b) / n or a == 0.0  # below the iid sigma^2 / n


@pytest.mark.parametrize(("a", "b"), [(1.0, 0.3), (0.6, 0.8), (0.0, 1.0)])
def test_paired_student_t_predictive_covers_a_new_draw(a, b):
    """The decision quantile of the Student-t predictive holds a new independent draw about
    10 % of the time, for antithetic pairs of any correlation (the pairing accounted for)."""
    rng = np.random.default_rng(int(10 * a + 100 * b))
    reps, n = 8000, 6
    z = paired_normals(rng, n, (reps,), True).T
    x = a * z + b * rng.standard_normal((reps, n))
    new = math.hypot(a, b) * rng.standard_normal(reps)
    below = 0
    for row, y in zip(x, new):
        c, s, se, dof = predictive_moments(row, n // 2)
        q = c + math.sqrt(s * s + se * se) * student_t.ppf(0.1, dof)
        below += int(y < q)
    assert below / reps == pytest.approx(0.1, abs=0.015)


def test_the_tail_uses_the_pairs_of_the_random_members():
    clear = [0.9, 0.5, 0.8, 0.55, 0.75, 0.6]  # member 0, then pairs (0.5, 0.8), (0.55, 0.75), 0.6
    iid = ensemble_tail(clear, 0.2, 0.1)
    paired = ensemble_tail(clear, 0.2, 0.1, pairs=2)
    assert iid == tail_estimate(clear[1:], 0.2, 0.1)
    c, s, se, dof = predictive_moments(np.array(clear[1:]), 2)
    assert paired.location_m == pytest.approx(np.mean(clear[1:]))
    assert paired.scale_m == pytest.approx(math.sqrt(s * s + se * se))
    assert paired.probability_below == pytest.approx(student_t.cdf((0.2 - c) / paired.scale_m, dof))


class _LinearModel:
    """A model whose minimum clearance is linear in the member's mean wind (so a pair's
    mean is exact)."""

    hub_height_m = 0.0

    def predict(self, phase, inputs, wind=None, roll=None):
        from blade_strike_ros.advisory.lookahead import Prediction

        v = 0.0 if wind is None else float(np.mean(wind.air_velocity_m_s[:, 1]))
        return Prediction(2.0 - 0.05 * v, 1.0, False, 20.0)


def test_run_ensemble_pairs_the_members_and_publishes_the_sampling():
    from blade_strike_ros.advisory.inputs import RotorSample, ShipMotionSample, WindSample
    from blade_strike_ros.advisory.lookahead import ModelInputs
    from blade_strike_ros.advisory.phase import RotorPhase

    est = _estimate()
    inputs = ModelInputs(RotorSample(0.0, None), ShipMotionSample(0.0, 0.0), WindSample(*est.mean_m_s))
    req = EnsembleRequest(StatisticsSnapshot(60.0, est, None), 60.0, 7, 3, 0.2, 0.1, 0.1,
                          member_sampling="antithetic")
    pred = run_ensemble(_LinearModel(), RotorPhase.STOPPED, inputs, req)
    ens = pred.ensemble
    assert ens is not None and ens.member_sampling == "antithetic"
    c = np.array(ens.member_clearances_m)
    # linear in the wind: each pair's mean is member 0's (the mean wind) to rounding
    assert (c[1::2] + c[2::2]) / 2 == pytest.approx(np.full(3, c[0]), abs=1e-9)
    indep = run_ensemble(_LinearModel(), RotorPhase.STOPPED, inputs,
                         EnsembleRequest(StatisticsSnapshot(60.0, est, None), 60.0, 7, 3, 0.2, 0.1, 0.1))
    assert indep.ensemble is not None and indep.ensemble.member_sampling == "independent"
    assert not np.allclose(indep.ensemble.member_clearances_m, ens.member_clearances_m)


def test_shipped_timeout_outlives_a_period_and_the_next_lookahead():
    """A look-ahead may take up to ``lookahead_period_s`` (the time budget cuts it there), and
    the next starts a period after the last: the current prediction must not time out while
    its successor is still within its budget (else the advisor flickers to STALE)."""
    from blade_strike_ros.advisory.config import AdvisorConfig, load_params_file
    from blade_strike_ros.resources import resolve_resource

    cfg = AdvisorConfig()
    assert cfg.prediction_timeout_s >= 2.0 * cfg.lookahead_period_s
    shipped = load_params_file(resolve_resource("config/advisor.yaml"))
    assert shipped["lookahead_period_s"] == cfg.lookahead_period_s
    assert shipped["prediction_timeout_s"] == cfg.prediction_timeout_s
    assert shipped["ensemble_member_sampling"] == cfg.ensemble_member_sampling == "antithetic"
