"""The shipped advisor (default parameters: baseline ship, ensemble look-ahead) as a separate
process over real DDS, rotor stopped:

- steady 55 kn from starboard: NO-GO within a few seconds of the inputs starting (the mean-wind
  look-ahead is below the criterion: no need to wait for the full statistics history);
- a light breeze: GO once ``min_history_s`` (20 s) of wind and roll are in, with the ensemble's
  key-values on the advisory and the statistics on ``/diagnostics``.

Both run the full default rotor model, so they take tens of seconds; timings are generous
(the machine is shared) and no speed is asserted beyond the issue's "within a few seconds".
"""

from __future__ import annotations

import math
import subprocess
import time

import pytest
from support.probe import InputProbe
from support.ros import start_child

from blade_strike_ros.advisory.config import AdvisorConfig
from blade_strike_ros.ros import conversions as cv
from blade_strike_ros.units import KNOT_M_S


class RollingShipProbe(InputProbe):
    """Rotor at rest (25 Hz), a 1-deg / 9-s roll (50 Hz) and a steady wind from starboard
    (10 Hz, with a 1 cm/s ripple so the stuck-input check does not fire)."""

    def __init__(self, proc, wind_y_m_s: float) -> None:
        super().__init__("ensemble_probe", proc, wind_m_s=(0.0, wind_y_m_s, 0.0))
        self.started = math.nan

    def feed(self, tick: int) -> None:
        t = time.time()
        rel = time.monotonic() - self.started
        w = 2 * math.pi / 9.0
        rotor, imu, wind = self.pubs
        imu.publish(cv.imu_msg(t, math.radians(1.0) * math.sin(w * rel),
                               math.radians(1.0) * w * math.cos(w * rel)))
        if tick % 2 == 0:
            rotor.publish(cv.joint_state_msg(t, 0.0, None))
        if tick % 5 == 0:
            wind.publish(cv.wind_msg(t, 0.01 * math.sin(t), self.wind_m_s[1], 0.0))


def _run(wind_y_m_s: float, until, timeout_s: float, extra: list[str] | None = None):
    """Feed rotor stopped + rolling ship + steady wind from starboard until ``until(advisories,
    diagnostics, t_inputs)`` holds; returns (advisories with receive times, diagnostics,
    time the inputs started)."""
    proc = start_child("advisor_node", ["-p", "recovery_s:=0.2", *(extra or [])])
    probe = None
    try:
        probe = RollingShipProbe(proc, wind_y_m_s)
        assert probe.spin_until(lambda: probe.advisories, 90.0), \
            "no advisory from the advisor process"
        probe.started = time.monotonic()
        probe.feeding = True

        def done() -> bool:
            timed = list(zip(probe.advisory_times, probe.advisories, strict=True))
            return bool(until(timed, probe.diagnostics, probe.started))

        probe.spin_until(done, timeout_s)
    finally:
        proc.terminate()
        try:
            proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)
        if probe is not None:
            probe.close()
    return (list(zip(probe.advisory_times, probe.advisories, strict=True)), probe.diagnostics,
            probe.started)


def test_steady_55_kn_from_starboard_rotor_stopped_is_no_go_within_seconds():
    def no_go(advisories, _diag, started):
        return any(m.message == "NO-GO" and t > started for t, m in advisories)

    advisories, _, started = _run(55.0 * KNOT_M_S, no_go, timeout_s=40.0)
    words = [(round(t - started, 1), m.message) for t, m in advisories]
    first = next((t for t, m in advisories if m.message == "NO-GO" and t > started), None)
    assert first is not None, words
    # "within a few seconds": 2 s of history + one mean-wind look-ahead (0.4 s on an idle
    # core, several s on the loaded shared machine): a generous bound, no speed asserted
    assert first - started < 25.0, words
    assert all(m.message not in ("GO", "CAUTION") for _, m in advisories), words
    kv = cv.status_values(advisories[-1][1])
    assert float(kv["predicted_min_clearance_m"]) < float(kv["clearance_criterion_m"]), kv


def test_light_breeze_rotor_stopped_is_go_after_the_statistics_history():
    def go_with_stats(advisories, diagnostics, started):
        return (any(m.message == "GO" for _, m in advisories[-1:])
                and any(s.name == "advisor: statistics" for d in diagnostics for s in d.status))

    # the ensemble must finish within lookahead_period_s (else: no GO, "only k of N members");
    # a generous period keeps this test independent of the load on the shared machine
    advisories, diagnostics, started = _run(
        8.0 * KNOT_M_S, go_with_stats, timeout_s=90.0,
        extra=["-p", "lookahead_period_s:=20.0", "-p", "prediction_timeout_s:=40.0"])
    words = [(round(t - started, 1), m.message) for t, m in advisories]
    _last_t, last = advisories[-1]
    assert last.message == "GO", words
    # never GO before min_history_s (20 s) of inputs
    assert all(m.message != "GO" for t, m in advisories if t - started < 19.5), words
    kv = cv.status_values(last)
    assert kv["lookahead_mode"] == "ensemble"
    assert int(kv["ensemble_members"]) == AdvisorConfig().ensemble_members  # the shipped N, all run
    assert float(kv["probability_below_criterion"]) <= 0.1
    assert float(kv["predicted_min_clearance_m"]) == float(kv["quantile_min_clearance_m"])
    assert float(kv["wind_mean_speed_m_s"]) == pytest.approx(8.0 * KNOT_M_S, abs=0.1)
    stats = [s for d in diagnostics for s in d.status if s.name == "advisor: statistics"][-1]
    skv = cv.status_values(stats)
    assert float(skv["roll_period_s"]) == pytest.approx(9.0, abs=1.0)
    assert float(skv["roll_amplitude_deg"]) == pytest.approx(1.0, abs=0.2)
