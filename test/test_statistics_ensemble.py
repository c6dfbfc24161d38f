"""Online statistics (advisory/statistics.py) and the ensemble look-ahead (advisory/ensemble.py).

The estimators are checked against synthetic signals of known statistics: wind drawn with
the project's turbulence model (model/turbulence.py, exact Gauss-Markov) and sinusoidal roll
with noise. The ensemble's members, tail estimate and decision are checked against closed
forms, and the loop against a stand-in model whose clearance falls with the wind.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.stats import beta

from blade_strike_ros.advisory.config import AdvisorConfig
from blade_strike_ros.advisory.core import AdvisorCore
from blade_strike_ros.advisory.decision import AdvisoryLevel, decide_advisory
from blade_strike_ros.advisory.ensemble import (
    EnsembleRequest,
    clopper_pearson_upper,
    member_rolls,
    member_winds,
    probability_below,
    run_ensemble,
)
from blade_strike_ros.advisory.inputs import RotorSample, ShipMotionSample, WindSample
from blade_strike_ros.advisory.lookahead import (
    ModelInputs,
    ModelState,
    Prediction,
    SynchronousLookahead,
)
from blade_strike_ros.advisory.loop import AdvisorLoop
from blade_strike_ros.advisory.phase import RotorPhase
from blade_strike_ros.advisory.statistics import (
    OnlineStatistics,
    StatisticsSnapshot,
    estimate_wind,
    fit_roll,
)
from blade_strike_ros.advisory.tail import tail_estimate
from blade_strike_ros.model.turbulence import (
    TurbulenceStatistics,
    generate_wind_history,
)

STATS = TurbulenceStatistics.from_intensity((0.0, 20.0, 0.0), 0.15, time_scale_s=2.0)


def _estimates(span_s: float, seeds: range):
    out = []
    for seed in seeds:
        h = generate_wind_history(STATS, span_s, seed, dt_s=0.1)
        out.append(estimate_wind(h.time_s, h.air_velocity_m_s))
    return out


def test_wind_estimator_recovers_known_statistics_and_sharpens():
    long = _estimates(120.0, range(30))
    short = _estimates(25.0, range(30))
    sigma = STATS.sigma_m_s[1]  # 3 m/s
    mean_y = np.array([e.mean_m_s[1] for e in long])
    se_y = np.array([e.mean_stderr_m_s[1] for e in long])
    # unbiased mean, and a standard error that matches the scatter of the estimates
    assert abs(mean_y.mean() - 20.0) < 3 * mean_y.std() / math.sqrt(30)
    assert 0.6 < mean_y.std() / se_y.mean() < 1.6
    z = (mean_y - 20.0) / se_y
    assert np.mean(np.abs(z) < 2.0) > 0.8
    sig = np.array([e.sigma_m_s[1] for e in long])
    assert sig.mean() == pytest.approx(sigma, rel=0.1)
    assert 0.6 < sig.std() / np.mean([e.sigma_stderr_m_s[1] for e in long]) < 1.6
    tau = np.array([e.time_scale_s for e in long])
    assert np.median(tau) == pytest.approx(2.0, rel=0.25)
    # the direction spread of isotropic turbulence: sigma_lateral / |mean| (small angles)
    spread = np.array([e.direction_spread_rad for e in long])
    assert spread.mean() == pytest.approx(sigma / 20.0, rel=0.2)
    # the estimate sharpens as history grows: errors shrink ~ S^-1/2
    se_short = np.mean([e.mean_stderr_m_s[1] for e in short])
    assert se_y.mean() < 0.7 * se_short
    assert np.std([e.mean_m_s[1] for e in short]) > mean_y.std()


def test_steady_wind_has_no_turbulence_and_the_fallback_time_scale():
    t = np.arange(0.0, 30.0, 0.1)
    v = np.tile([1.0, 15.0, 0.0], (t.size, 1))
    e = estimate_wind(t, v)
    assert e.sigma_m_s == (0.0, 0.0, 0.0) and e.mean_m_s == pytest.approx((1.0, 15.0, 0.0))
    assert e.time_scale_s == 2.0 and e.direction_spread_rad == pytest.approx(0.0, abs=1e-6)


@pytest.mark.parametrize("period_s, amp_deg", [(9.0, 3.0), (14.0, 6.0)])
def test_roll_fit_recovers_amplitude_period_phase_with_honest_errors(period_s, amp_deg):
    rng = np.random.default_rng(3)
    fits = {}
    for span in (25.0, 90.0):
        t = 500.0 + np.arange(0.0, span, 0.1)
        true_phase = 0.7
        noise = math.radians(0.3)
        clean = math.radians(amp_deg) * np.sin(2 * math.pi * (t - 500.0) / period_s + true_phase)
        y = clean + noise * rng.standard_normal(t.size)
        f = fit_roll(t, y)
        fitted = np.array([f.angle_at(float(ti)) for ti in t])
        assert np.sqrt(np.mean((fitted - clean) ** 2)) < 0.3 * noise  # the fitted curve, well inside the noise
        fits[span] = f
        assert math.degrees(f.amplitude_rad) == pytest.approx(amp_deg, abs=4 * math.degrees(
            f.amplitude_stderr_rad) + 1e-3)
        assert f.period_s == pytest.approx(period_s, abs=4 * f.period_stderr_s + 1e-3)
        phase_500 = (f.phase_at(500.0) - true_phase + math.pi) % (2 * math.pi) - math.pi
        assert abs(phase_500) < 4 * f.phase_stderr_at(500.0) + 1e-3
        assert f.residual_rms_rad == pytest.approx(noise, rel=0.15)
    assert fits[90.0].period_stderr_s < 0.5 * fits[25.0].period_stderr_s  # sharpens
    assert not fits[90.0].uncertain(fits[90.0].t_ref_s, 25.0)


def test_roll_fit_is_uncertain_with_less_than_one_and_a_half_periods():
    t = np.arange(0.0, 20.0, 0.1)
    y = math.radians(4.0) * np.sin(2 * math.pi * t / 25.0)
    f = fit_roll(t, y)
    assert f.uncertain(t[-1], 25.0)


def test_online_statistics_window_readiness_and_values():
    s = OnlineStatistics(window_s=30.0, min_history_s=20.0)
    h = generate_wind_history(STATS, 60.0, 5, dt_s=0.1)
    for t, v in zip(h.time_s, h.air_velocity_m_s):
        s.add_wind(float(t), *map(float, v))
        for k in range(10):  # 100 Hz IMU, thinned to 10 Hz inside
            tr = float(t) + 0.01 * k
            s.add_roll(tr, 0.05 * math.sin(2 * math.pi * tr / 10.0))
        if t == pytest.approx(10.0):
            assert "wind 10.0 s" in s.not_ready()
    assert s.not_ready() is None
    assert s.history_s()[0] == pytest.approx(30.0, abs=0.11)  # the window slides
    kv = s.values(60.0)
    assert kv["ready"] == "True"
    assert float(kv["roll_period_s"]) == pytest.approx(10.0, rel=0.01)
    assert float(kv["roll_amplitude_deg"]) == pytest.approx(math.degrees(0.05), rel=0.02)
    assert float(kv["wind_mean_direction_deg"]) == pytest.approx(90.0, abs=10.0)
    for key in ("wind_sigma_x_m_s", "turbulence_time_scale_s", "wind_direction_spread_deg",
                "roll_phase_deg", "roll_phase_stderr_deg"):
        assert math.isfinite(float(kv[key])), key
    s.add_wind(1.0, 0.0, 0.0, 0.0)  # time went backwards: a restarted replay
    assert s.history_s() == (0.0, 0.0)


def test_tail_estimators_closed_forms():
    assert probability_below(0, 6) == pytest.approx(0.5 / 7)
    assert probability_below(3, 9) == pytest.approx(0.35)
    # Clopper-Pearson: k = 0 has the closed form 1 - alpha^(1/n)
    assert clopper_pearson_upper(0, 16) == pytest.approx(1 - 0.1 ** (1 / 16))
    assert clopper_pearson_upper(2, 10) == pytest.approx(beta.ppf(0.9, 3, 8))
    assert clopper_pearson_upper(5, 5) == 1.0


def test_member_winds_follow_the_estimated_statistics():
    h = generate_wind_history(STATS, 120.0, 11, dt_s=0.1)
    est = estimate_wind(h.time_s, h.air_velocity_m_s)
    from blade_strike_ros.advisory.ensemble import member_draws

    point = member_draws(est, 400, 40.0, np.random.default_rng(0))
    assert np.all(point.time_scales_s == est.time_scale_s)  # the default: T held
    assert point.means[:, 1].std() == pytest.approx(est.mean_stderr_m_s[1], rel=0.15)
    assert point.sigmas[:, 1].std() == pytest.approx(est.sigma_stderr_m_s[1], rel=0.15)
    draws = member_draws(est, 400, 40.0, np.random.default_rng(0), posterior=True)
    w = draws.winds
    assert w.shape == (400, 401, 3)
    assert np.all(w[0] == np.asarray(est.mean_m_s))  # member 0: the mean, held
    assert np.array_equal(w, member_winds(est, 400, 40.0, np.random.default_rng(0), posterior=True))
    rnd = w[1:]
    # stationary: the ensemble mean and spread are those of the drawn parameters (the
    # members' sigma^2 plus the spread of their means)
    assert rnd[:, :, 1].mean() == pytest.approx(est.mean_m_s[1], abs=0.25)
    expected_var = np.mean(draws.sigmas[:, 1] ** 2) + np.var(draws.means[:, 1])
    assert rnd[:, 200, 1].var() == pytest.approx(expected_var, rel=0.25)
    # the parameters vary from member to member (the posterior), around the estimates
    assert np.median(draws.sigmas[:, 1]) == pytest.approx(est.sigma_m_s[1], rel=0.1)
    assert np.median(draws.time_scales_s[:, 1]) == pytest.approx(est.time_scale_s, rel=0.25)
    assert draws.time_scales_s.std() > 0.0
    # exponential autocorrelation with the estimated time scale, across members
    d = rnd[:, :, 1] - rnd[:, :, 1].mean(axis=1, keepdims=True)
    lag = round(est.time_scale_s / 0.1)
    rho = np.mean(d[:, :-lag] * d[:, lag:]) / np.mean(d * d)
    assert rho == pytest.approx(math.exp(-1.0), abs=0.12)


def test_member_rolls_spread_the_phase_only_when_uncertain():
    t = 100.0 + np.arange(0.0, 60.0, 0.1)
    good = fit_roll(t, 0.05 * np.sin(2 * math.pi * t / 10.0) + 1e-4 * np.sin(37 * t))
    rolls, how = member_rolls(good, 160.0, 9, 25.0, 10.0, np.random.default_rng(1))
    assert how == "fitted"
    phases = np.array([r.start_phase_rad for r in rolls])
    assert np.ptp(np.unwrap(phases)) < 0.1
    assert all(r.hub_height_m == 10.0 for r in rolls)
    short = fit_roll(t[:150], 0.05 * np.sin(2 * math.pi * t[:150] / 12.0))  # 15 s < 1.5 periods
    rolls, how = member_rolls(short, 115.0, 9, 25.0, 10.0, np.random.default_rng(1))
    assert how == "uniform"
    spread = np.sort(np.array([r.start_phase_rad for r in rolls[1:]]) % (2 * math.pi))
    assert np.allclose(np.diff(spread), 2 * math.pi / 8, atol=1e-9)  # stratified over the cycle
    assert member_rolls(None, 0.0, 4, 25.0, 10.0, np.random.default_rng(0)) == ([None] * 4, "none")


class GustyModel:
    """Stand-in model: predicted clearance 1.2 - 0.002 * max |wind|^2 over the member's
    history (0.2 m criterion at ~22 m/s); accepts the ensemble's wind and roll."""

    nominal_rotor_speed_rad_s = 27.6
    clearance_criterion_m = 0.2
    hub_height_m = 10.0

    def __init__(self) -> None:
        self.t = 0.0
        self.calls: list[tuple[object, object]] = []

    def reset(self) -> None:
        self.t = 0.0

    def advance(self, duration_s, inputs) -> None:
        self.t += duration_s

    def state(self) -> ModelState:
        return ModelState(self.t, 0.0, np.zeros(3), np.full(3, 1.5), np.zeros(3),
                          np.linspace(0, 7, 4), np.zeros((3, 4)))

    def copy(self) -> GustyModel:
        other = GustyModel()
        other.t = self.t
        return other

    def predict(self, phase, inputs, wind=None, roll=None) -> Prediction:
        if wind is None:
            w = inputs.wind
            peak = math.hypot(w.x_m_s, w.y_m_s)
        else:
            v = np.asarray(wind.air_velocity_m_s)
            peak = float(np.max(np.hypot(v[:, 0], v[:, 1])))
        return Prediction(1.2 - 0.002 * peak ** 2, 1.0, False, 25.0)


def test_run_ensemble_counts_members_and_decides_on_the_quantile():
    h = generate_wind_history(STATS, 60.0, 2, dt_s=0.1)
    est = estimate_wind(h.time_s, h.air_velocity_m_s)
    req = EnsembleRequest(StatisticsSnapshot(60.0, est, None), 60.0, 32, 7, 0.2, 0.1, 0.1)
    inputs = ModelInputs(RotorSample(0.0, None), ShipMotionSample(0.0, 0.0),
                         WindSample(0.0, 20.0, 0.0))
    p = run_ensemble(GustyModel(), RotorPhase.STOPPED, inputs, req)
    e = p.ensemble
    assert e is not None and e.members == 32 and len(e.member_clearances_m) == 32
    c = np.array(e.member_clearances_m)
    assert e.mean_member_clearance_m == pytest.approx(1.2 - 0.002 * est.mean_speed_m_s ** 2)
    assert e.below == int(np.sum(c < 0.2))
    # shipped tail: the Student-t predictive estimate of advisory/tail.py over the random
    # members (member 0 is the mean wind, not a draw)
    tail = tail_estimate(c[1:], 0.2, 0.1, also_struck=int(c[0] <= 0.0))
    assert e.probability_below_criterion == pytest.approx(tail.probability_below)
    assert p.min_clearance_m == pytest.approx(tail.quantile_clearance_m)
    # the counting tail: Jeffreys-smoothed count and the empirical quantile
    counted = run_ensemble(GustyModel(), RotorPhase.STOPPED, inputs, replace(req, tail="count"))
    assert counted.ensemble.probability_below_criterion == pytest.approx((e.below + 0.5) / 33)
    assert counted.min_clearance_m == pytest.approx(np.quantile(c, 0.1))
    # gusts above the mean wind make most members worse than the mean member
    assert np.median(c) < e.mean_member_clearance_m
    again = run_ensemble(GustyModel(), RotorPhase.STOPPED, inputs, req)
    assert again.ensemble.member_clearances_m == e.member_clearances_m  # same seed, same draws


def test_decision_needs_low_risk_and_a_high_quantile():
    common = {"current_clearance_m": 1.0, "prediction_age_s": 0.5, "prediction_timeout_s": 10.0,
                  "input_problems": [], "model_problems": [], "criterion_m": 0.2, "caution_margin_m": 0.1}
    go = decide_advisory(predicted_min_clearance_m=0.5, probability_below_criterion=0.05,
                         max_risk=0.1, **common)
    assert go.level is AdvisoryLevel.GO and "P(below criterion) 0.050" in go.reason
    risky = decide_advisory(predicted_min_clearance_m=0.5, probability_below_criterion=0.15,
                            max_risk=0.1, **common)
    assert risky.level is AdvisoryLevel.NO_GO and "max_risk" in risky.reason
    near = decide_advisory(predicted_min_clearance_m=0.25, probability_below_criterion=0.05,
                           max_risk=0.1, **common)
    assert near.level is AdvisoryLevel.CAUTION


def _drive(loop: AdvisorLoop, stats: TurbulenceStatistics, seconds: float, seed: int = 4):
    h = generate_wind_history(stats, seconds + 1.0, seed, dt_s=0.1)
    core, outs = loop.core, []
    t0 = 1000.0
    for i in range(int(seconds / 0.02)):
        rel = i * 0.02
        t = t0 + rel
        core.on_rotor(t, [0.0], [], stamp_s=t)
        roll = math.radians(2.0) * math.sin(2 * math.pi * rel / 9.0)
        core.on_imu(t, (math.sin(roll / 2), 0.0, 0.0, math.cos(roll / 2)), 0.0,
                    math.radians(2.0) * 2 * math.pi / 9.0 * math.cos(2 * math.pi * rel / 9.0),
                    stamp_s=t)
        if i % 5 == 0:
            core.on_wind(t, *map(float, h.air_velocity_m_s[min(round(rel / 0.1),
                                                               len(h.time_s) - 1)]), stamp_s=t)
        outs.append(loop.tick(t))
    return outs


CFG = AdvisorConfig(lookahead_in_process=False, lookahead_period_s=2.0, ensemble_members=16,
                    recovery_s=0.2)


def test_ensemble_advisor_gives_a_verdict_within_25_s_and_never_go_before_the_history():
    loop = AdvisorLoop(AdvisorCore(CFG, GustyModel(), SynchronousLookahead()))
    breeze = TurbulenceStatistics.from_intensity((0.0, 8.0, 0.0), 0.15, time_scale_s=2.0)
    outs = _drive(loop, breeze, 25.0)
    before = [o for o in outs if o.t_s - 1000.0 < CFG.min_history_s]
    assert all(o.advisory.level is not AdvisoryLevel.GO for o in before)
    assert "min_history_s" in before[-1].advisory.reason
    assert outs[-1].advisory.level is AdvisoryLevel.GO, outs[-1].advisory.reason
    kv = outs[-1].values
    assert kv["ensemble_members"] == "16" and float(kv["probability_below_criterion"]) <= 0.1
    assert float(kv["predicted_min_clearance_m"]) == pytest.approx(
        float(kv["quantile_min_clearance_m"]))
    assert float(kv["wind_mean_speed_m_s"]) == pytest.approx(8.0, abs=1.5)
    assert 0.05 < float(kv["turbulence_intensity"]) < 0.3
    assert loop.core.statistics.values(outs[-1].t_s)["roll_fit_uncertain"] == "False"


def test_strong_wind_is_no_go_within_a_few_seconds_before_the_full_history():
    loop = AdvisorLoop(AdvisorCore(CFG, GustyModel(), SynchronousLookahead()))
    gale = TurbulenceStatistics((0.0, 28.0, 0.0), (0.1, 0.1, 0.1))  # ~55 kn, steady
    outs = _drive(loop, gale, 6.0)
    first = next(o for o in outs if o.advisory.level is AdvisoryLevel.NO_GO)
    assert first.t_s - 1000.0 < 5.0
    assert "mean-wind look-ahead" in first.advisory.reason
    assert outs[-1].advisory.level is AdvisoryLevel.NO_GO


class SlowModel(GustyModel):
    """Each member takes 50 ms of wall time."""

    def copy(self) -> SlowModel:
        other = SlowModel()
        other.t = self.t
        return other

    def predict(self, phase, inputs, wind=None, roll=None) -> Prediction:
        import time

        time.sleep(0.05)
        return super().predict(phase, inputs, wind, roll)


BUDGET_INPUTS = ModelInputs(RotorSample(0.0, None), ShipMotionSample(0.0, 0.0),
                            WindSample(0.0, 5.0, 0.0))


def _budget_request(members: int, time_budget_s: float | None):
    """60 s of drawn wind history and an ensemble request on its estimate (budget tests)."""
    h = generate_wind_history(STATS, 60.0, 2, dt_s=0.1)
    est = estimate_wind(h.time_s, h.air_velocity_m_s)
    req = EnsembleRequest(StatisticsSnapshot(60.0, est, None), 60.0, members, 7, 0.2, 0.1, 0.1,
                          time_budget_s=time_budget_s)
    return h, req


def test_an_ensemble_over_its_time_budget_stops_early_and_never_gives_go():
    h, req = _budget_request(16, 0.18)
    p = run_ensemble(SlowModel(), RotorPhase.STOPPED, BUDGET_INPUTS, req)
    assert p.ensemble.requested == 16 and 1 <= p.ensemble.members <= 4
    # in the core: a truncated ensemble is no GO (STALE with the reason)
    core = AdvisorCore(CFG, SlowModel(), SynchronousLookahead())
    for t, v in zip(h.time_s, h.air_velocity_m_s):  # 60 s of history: ready
        core.statistics.add_wind(float(t), *map(float, v))
        core.statistics.add_roll(float(t), 0.01 * math.sin(float(t)))
    assert core.statistics.not_ready() is None
    from blade_strike_ros.advisory.decision import Advisory

    adv = core._history_rule(Advisory(AdvisoryLevel.GO, "ok"), p)
    assert adv.level is AdvisoryLevel.STALE and "only" in adv.reason and "of 16" in adv.reason


class SlowBatchModel(SlowModel):
    """A batched stepper (``predict_members``) whose members take 50 ms each."""

    def predict_members(self, phase, inputs, winds, rolls) -> list[Prediction]:
        return [self.predict(phase, inputs, wind=w, roll=r) for w, r in zip(winds, rolls)]


def test_the_time_budget_also_stops_a_batched_ensemble():
    _, req = _budget_request(16, 0.18)
    p = run_ensemble(SlowBatchModel(), RotorPhase.STOPPED, BUDGET_INPUTS, req)
    assert p.ensemble.requested == 16 and 1 <= p.ensemble.members < 16
    # without a budget (replay, studies) every member runs
    _, req = _budget_request(4, None)
    full = run_ensemble(SlowBatchModel(), RotorPhase.STOPPED, BUDGET_INPUTS, req)
    assert full.ensemble.members == 4


def test_sigma_of_a_short_window_is_corrected_for_the_finite_record():
    """20 s of T = 2 s turbulence: the raw sample deviation about the window mean is ~10 %
    low (Bartlett); the estimator's corrected sigma is unbiased within a few per cent
    (Monte Carlo over 120 draws; the ensemble draws sigma, so sigma is what must be right).
    """
    from blade_strike_ros.advisory.statistics import variance_bias

    est = _estimates(20.0, range(120))
    sig = np.array([e.sigma_m_s[1] for e in est])
    true_sigma = STATS.sigma_m_s[1]
    # standard error of the mean of 120 estimates ~ 0.3 sigma / sqrt(120) ~ 3 %
    assert sig.mean() == pytest.approx(true_sigma, rel=0.06)
    # the raw deviation (undo each draw's correction) really is biased low
    raw = np.array([e.sigma_m_s[1] * math.sqrt(variance_bias(e.samples, e.span_s / (e.samples - 1),
                                                               e.time_scale_s)) for e in est])
    assert raw.mean() < 0.93 * true_sigma
    # closed form: 20 s at 10 Hz, T = 2 s gives E[s^2] = sigma^2 (1 - 0.2 (1 - 0.1) - ...)
    assert variance_bias(201, 0.1, 2.0) == pytest.approx(0.825, abs=0.01)
    # limits: independent samples need no correction; the ratio never collapses
    assert variance_bias(500, 0.1, 1e-6) == pytest.approx(1.0)
    assert variance_bias(50, 0.1, 1e3) == pytest.approx(0.25)
    with pytest.raises(ValueError, match="n >= 2"):
        variance_bias(1, 0.1, 2.0)


def test_branch_winds_continue_each_member_from_the_split():
    """A branch is the member's wind up to the split, then a fresh draw of its future:
    the member's own mean and sigma, correlation exp(-lag/T) with the value at the split."""
    from blade_strike_ros.advisory.ensemble import branch_winds, member_draws

    h = generate_wind_history(STATS, 120.0, 11, dt_s=0.1)
    est = estimate_wind(h.time_s, h.air_velocity_m_s)
    draws = member_draws(est, 4, 30.0, np.random.default_rng(0))
    assert np.array_equal(draws.winds, member_winds(est, 4, 30.0, np.random.default_rng(0)))
    cont = branch_winds(draws, 10.0, 4000, np.random.default_rng(1))
    assert cont.shape == (3, 4000, 301, 3)
    k0 = 100  # the wind sample at the split (10 s)
    assert np.array_equal(cont[:, :, :k0 + 1], np.broadcast_to(draws.winds[1:, None, :k0 + 1], cont[:, :, :k0 + 1].shape))
    m, s = draws.means[0, 1], draws.sigmas[0, 1]
    u0 = (draws.winds[1, k0, 1] - m) / s
    lag = round(draws.time_scales_s[0, 1] / 0.1)
    a = math.exp(-lag * 0.1 / draws.time_scales_s[0, 1])
    after = cont[0, :, k0 + lag, 1]
    # conditional mean and spread of a Gauss-Markov process one time scale after the split
    assert after.mean() == pytest.approx(m + s * a * u0, abs=4 * s / math.sqrt(4000))
    assert after.std() == pytest.approx(s * math.sqrt(1 - a * a), rel=0.05)
    far = cont[0, :, -1, 1]  # 20 s = many time scales later: the member's stationary law
    assert far.mean() == pytest.approx(m, abs=4 * s / math.sqrt(4000))
    assert far.std() == pytest.approx(s, rel=0.05)
    assert not np.array_equal(cont[0, 0, k0 + 1:], cont[0, 1, k0 + 1:])  # fresh per branch


class BranchModel(GustyModel):
    """A batched stand-in that splits: a branch whose wind after the split exceeds 26 m/s in y
    strikes (-1 m); the members' own winds all clear 1 m (+ a little spread)."""

    def branch_split_time_s(self, phase, inputs, lead_s):
        return None if phase is RotorPhase.STOPPED else 8.0 - lead_s

    def predict_members(self, phase, inputs, winds, rolls, branch_winds=None, split_time_s=None):
        out = []
        for i in range(len(winds)):
            extra = ()
            if branch_winds is not None:
                assert split_time_s is not None
                after = [b.air_velocity_m_s[b.time_s > split_time_s, 1].max() for b in branch_winds[i]]
                extra = tuple(-1.0 if a > 26.0 else 1.0 for a in after)
            out.append(Prediction(1.0 + 0.01 * i, 1.0, False, 20.0, branch_clearances_m=extra))
        return out


def test_disengagement_members_split_into_branches_that_enter_the_contact_guard():
    from blade_strike_ros.advisory.tail import branch_strike_shares, ensemble_tail

    h = generate_wind_history(STATS, 60.0, 2, dt_s=0.1)
    est = estimate_wind(h.time_s, h.air_velocity_m_s)
    req = EnsembleRequest(StatisticsSnapshot(60.0, est, None), 60.0, 6, 7, 0.2, 0.1, 0.1,
                          extension_branches=4, branch_lead_s=2.0)
    inputs = ModelInputs(RotorSample(27.6, None), ShipMotionSample(0.0, 0.0), WindSample(0.0, 20.0, 0.0))
    p = run_ensemble(BranchModel(), RotorPhase.AT_SPEED, inputs, req)
    e = p.ensemble
    assert e.split_time_s == pytest.approx(6.0)
    assert [len(b) for b in e.branch_clearances_m] == [0, 3, 3, 3, 3, 3]  # member 0: no gusts
    sets = e.branch_clearances_m
    shares = branch_strike_shares(np.array(e.member_clearances_m[1:]), sets[1:])
    assert 0.0 < sum(shares) < 5.0  # some branches gust past 26 m/s, not all
    assert e.branch_strike_fraction == pytest.approx(np.mean(shares))
    tail = ensemble_tail(e.member_clearances_m, 0.2, 0.1, branches=sets)
    assert e.probability_below_criterion == pytest.approx(tail.probability_below)
    # every member's own wind clears: without the branches the estimate is tiny
    plain = ensemble_tail(e.member_clearances_m, 0.2, 0.1)
    struck_runs = round(4 * sum(shares))  # 4 runs a member
    assert plain.probability_below < 1e-3 < (struck_runs + 0.5) / 21 == pytest.approx(tail.probability_below)
    # the members' own winds are those of the unsplit ensemble (branches have their own generator)
    unsplit = run_ensemble(BranchModel(), RotorPhase.AT_SPEED, inputs, replace(req, extension_branches=1))
    assert unsplit.ensemble.member_clearances_m == e.member_clearances_m
    assert unsplit.ensemble.split_time_s is None and unsplit.ensemble.branch_clearances_m == ()
    # an engagement never falls below Omega_DS: no split
    up = run_ensemble(BranchModel(), RotorPhase.STOPPED, inputs, req)
    assert up.ensemble.split_time_s is None


def test_the_branch_contact_share_is_published():
    from blade_strike_ros.advisory.values import ensemble_values

    h = generate_wind_history(STATS, 60.0, 2, dt_s=0.1)
    est = estimate_wind(h.time_s, h.air_velocity_m_s)
    req = EnsembleRequest(StatisticsSnapshot(60.0, est, None), 60.0, 6, 7, 0.2, 0.1, 0.1,
                          extension_branches=4)
    inputs = ModelInputs(RotorSample(27.6, None), ShipMotionSample(0.0, 0.0), WindSample(0.0, 20.0, 0.0))
    split = run_ensemble(BranchModel(), RotorPhase.AT_SPEED, inputs, req).ensemble
    assert float(ensemble_values(split, True)["droop_branch_contact_share"]) == pytest.approx(
        split.branch_strike_fraction, abs=1e-3)
    up = run_ensemble(BranchModel(), RotorPhase.STOPPED, inputs, req).ensemble
    assert ensemble_values(up, True)["droop_branch_contact_share"] == "none"


class FakeClock:
    """A clock the stand-in model advances (deterministic budget tests)."""

    def __init__(self) -> None:
        self.now = 0.0

    def perf_counter(self) -> float:
        return self.now


class SlowBranchModel(BranchModel):
    """Branched stand-in whose every run (member or branch) takes 20 ms of a fake clock."""

    def __init__(self, clock: FakeClock) -> None:
        super().__init__()
        self.clock = clock

    def predict_members(self, phase, inputs, winds, rolls, branch_winds=None, split_time_s=None):
        runs = len(winds) + (sum(len(b) for b in branch_winds) if branch_winds is not None else 0)
        self.clock.now += 0.02 * runs
        return super().predict_members(phase, inputs, winds, rolls, branch_winds, split_time_s)


def test_the_time_budget_counts_the_branch_runs(monkeypatch):
    """Member 0 has no branches: judged per member from the chunks so far, the budget would
    start a chunk of 4-run members that cannot finish (0.42 s of a 0.40-s budget); judged per
    run it stops after 4 members (0.26 s)."""
    import blade_strike_ros.advisory.ensemble as ensemble_module

    clock = FakeClock()
    monkeypatch.setattr(ensemble_module.time, "perf_counter", clock.perf_counter)
    monkeypatch.setattr(ensemble_module.os, "cpu_count", lambda: 2)
    h = generate_wind_history(STATS, 60.0, 2, dt_s=0.1)
    est = estimate_wind(h.time_s, h.air_velocity_m_s)
    req = EnsembleRequest(StatisticsSnapshot(60.0, est, None), 60.0, 8, 7, 0.2, 0.1, 0.1,
                          extension_branches=4, time_budget_s=0.40)
    inputs = ModelInputs(RotorSample(27.6, None), ShipMotionSample(0.0, 0.0), WindSample(0.0, 20.0, 0.0))
    p = run_ensemble(SlowBranchModel(clock), RotorPhase.AT_SPEED, inputs, req)
    assert p.ensemble.members == 4 and p.ensemble.requested == 8
    assert clock.now == pytest.approx(0.26)  # 1 + 3 x 4 runs of 20 ms, within the budget


def _ou(rng, n, dt, time_scale, sigma, mean):
    """Exact discrete Gauss-Markov samples (stationary start)."""
    from scipy.signal import lfilter

    a = math.exp(-dt / time_scale)
    xi = rng.standard_normal(n)
    xi[1:] *= math.sqrt(1.0 - a * a)
    return mean + sigma * lfilter([1.0], [1.0, -a], xi)


def test_lag1_bias_correction_and_time_scale_against_known_statistics():
    """Kendall (1954) / Marriott and Pope (1954): with the mean unknown the least-squares lag-1
    coefficient of n pairs is low by (1 + 3 phi) / n; corrected, it is unbiased (Monte Carlo,
    600 records of 20 s at 10 Hz, T = 2 s: phi = 0.9512), and the time scale estimate has its
    median near 2 s (the former 1/e-lag estimate: ~1.7 s)."""
    from blade_strike_ros.advisory.statistics import _lag1, _time_scale, kendall_corrected

    rng = np.random.default_rng(4)
    phi = math.exp(-0.1 / 2.0)
    raw, corr, tau = [], [], []
    for _ in range(600):
        x = [_ou(rng, 201, 0.1, 2.0, 3.0, 20.0) for _ in range(2)]
        p, n = _lag1(x)
        raw.append(p)
        corr.append(kendall_corrected(p, n))
        tau.append(_time_scale(x, 0.1))
    se = np.std(raw) / math.sqrt(600)
    assert np.mean(raw) == pytest.approx(phi - (1 + 3 * phi) / 200, abs=4 * se)
    assert np.mean(raw) < phi - 5 * se  # really biased
    assert np.mean(corr) == pytest.approx(phi, abs=4 * se)
    assert 1.8 < np.median(tau) < 2.6
    assert np.quantile(tau, 0.1) > 1.2


@pytest.mark.parametrize("span_s", [20.0, 120.0])
def test_gauss_markov_posterior_covers_the_true_parameters(span_s):
    """The posterior the members draw from, against synthetic Gauss-Markov records of known
    mean 15 m/s, sigma 2 m/s, T = 2 s: its 90 % intervals hold the true values in about 90 %
    of the records (binomial sd of 300 records: 1.7 %), at 20 s and 120 s of history, and its
    spread of the mean shrinks with the window."""
    from blade_strike_ros.advisory.statistics import fit_gauss_markov

    rng = np.random.default_rng(int(span_s))
    n = round(span_s / 0.1) + 1
    hits = {"mean": 0, "sigma": 0, "T": 0}
    spread = []
    for _ in range(300):
        post = fit_gauss_markov(_ou(rng, n, 0.1, 2.0, 2.0, 15.0), 0.1)
        assert post is not None
        m, s, t = post.draw(rng, 400)
        for key, draws, true in (("mean", m, 15.0), ("sigma", s, 2.0), ("T", t, 2.0)):
            lo, hi = np.quantile(draws, [0.05, 0.95])
            hits[key] += int(lo < true < hi)
        spread.append(np.std(m))
    assert 0.85 <= hits["mean"] / 300 <= 0.96
    assert 0.82 <= hits["sigma"] / 300 <= 0.96
    assert 0.82 <= hits["T"] / 300 <= 0.96
    # the exact sd of a window mean: sigma sqrt(2 T / S (1 - T / S (1 - e^-S/T))) (Bartlett)
    exact = 2.0 * math.sqrt(4.0 / span_s * (1 - 2.0 / span_s * (1 - math.exp(-span_s / 2.0))))
    assert np.median(spread) > 0.9 * exact
    if span_s > 100:
        assert np.median(spread) == pytest.approx(exact, rel=0.2)


def test_the_same_seed_gives_the_same_members_and_member_0_is_the_mean():
    from blade_strike_ros.advisory.ensemble import member_parameters

    h = generate_wind_history(STATS, 20.0, 5, dt_s=0.1)
    est = estimate_wind(h.time_s, h.air_velocity_m_s)
    assert est.posterior is not None and all(p is not None for p in est.posterior)
    for posterior in (False, True):
        a = member_winds(est, 6, 30.0, np.random.default_rng(3), posterior)
        b = member_winds(est, 6, 30.0, np.random.default_rng(3), posterior)
        assert np.array_equal(a, b)
        assert np.all(a[0] == np.asarray(est.mean_m_s))
        assert not np.array_equal(a, member_winds(est, 6, 30.0, np.random.default_rng(4), posterior))
        m1, s1, t1 = member_parameters(est, 5, np.random.default_rng(9), posterior)
        m2, s2, t2 = member_parameters(est, 5, np.random.default_rng(9), posterior)
        assert np.array_equal(m1, m2) and np.array_equal(s1, s2) and np.array_equal(t1, t2)
    # posterior asked for, none there (an estimate made elsewhere): the point draws
    plain = replace(est, posterior=None)
    m, s, t = member_parameters(plain, 2000, np.random.default_rng(0), posterior=True)
    assert np.all(t == est.time_scale_s)
    assert m[:, 1].std() == pytest.approx(est.mean_stderr_m_s[1], rel=0.1)
    # the posterior's mean spread at 20 s is wider than the point estimate's (T uncertain)
    mp = member_parameters(est, 2000, np.random.default_rng(0), posterior=True)[0]
    assert mp[:, 1].std() > m[:, 1].std()


def test_steady_wind_members_are_the_mean():
    t = np.arange(0.0, 30.0, 0.1)
    e = estimate_wind(t, np.tile([1.0, 15.0, 0.0], (t.size, 1)))
    assert e.posterior == (None, None, None)
    for posterior in (False, True):
        w = member_winds(e, 4, 10.0, np.random.default_rng(0), posterior)
        assert np.allclose(w, np.array([1.0, 15.0, 0.0]))


def test_situation_seed_is_repeatable_and_differs_between_situations():
    from blade_strike_ros.advisory.ensemble import situation_seed

    def snap(seed):
        h = generate_wind_history(STATS, 20.0, seed, dt_s=0.1)
        return StatisticsSnapshot(20.0, estimate_wind(h.time_s, h.air_velocity_m_s), None)

    a, b = snap(1), snap(2)
    assert situation_seed(0, 1, a) == situation_seed(0, 1, snap(1))  # a replayed log
    seeds = {situation_seed(0, 1, a), situation_seed(0, 1, b), situation_seed(0, 2, a),
             situation_seed(1, 1, a)}
    assert len(seeds) == 4
    assert all(0 <= s < 2**31 for s in seeds)
    assert situation_seed(0, 0, StatisticsSnapshot(0.0, None, None)) >= 0
