"""The advisor's ``/diagnostics`` content (the project's own, no diagnostic_updater).

Statuses are named ``"<node>: <task>"``: ``advisory`` (same as the advisory topic),
``inputs`` (age, rate, rejected samples per input), ``model`` (lag behind real time,
look-ahead duration, input-to-output latency) and ``recorder`` (MCAP file).
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus

from blade_strike_ros.advisory.core import AdvisorCore
from blade_strike_ros.advisory.inputs import InputStatus
from blade_strike_ros.ros.conversions import status_msg


def _f(value: float | None, fmt: str = ".4g") -> str:
    if value is None or not math.isfinite(value):
        return "unknown"
    return format(value, fmt)


class LatencyStats:
    """Input-to-output latency samples (seconds) over a bounded window."""

    def __init__(self, maxlen: int = 5000) -> None:
        self.samples: deque[float] = deque(maxlen=maxlen)

    def add(self, latency_s: float) -> None:
        """Add one sample (ignored unless finite and in [0, 10] s)."""
        if math.isfinite(latency_s) and 0.0 <= latency_s <= 10.0:
            self.samples.append(latency_s)

    def percentile(self, q: float) -> float:
        """The ``q``-th percentile [s] (NaN when empty)."""
        if not self.samples:
            return float("nan")
        return float(np.percentile(np.fromiter(self.samples, float), q))


def input_status(node_name: str, core: AdvisorCore, now_s: float) -> DiagnosticStatus:
    """Health of the three inputs."""
    values: dict[str, str] = {}
    worst = 0
    problems = []
    for ch in core.channels:
        st = ch.status(now_s)
        key = ch.name.replace("/", "_")
        values[f"{key}_status"] = st.value
        values[f"{key}_age_s"] = _f(ch.age_s(now_s))
        values[f"{key}_rate_hz"] = _f(ch.rate_hz(now_s))
        values[f"{key}_received"] = str(ch.received)
        values[f"{key}_rejected"] = str(ch.rejected)
        for kind, count in ch.rejected_by_kind.items():
            values[f"{key}_rejected_{kind}"] = str(count)
        if ch.last_rejection:
            values[f"{key}_last_rejection"] = ch.last_rejection
        if st is not InputStatus.OK:
            worst = 3 if st in (InputStatus.MISSING, InputStatus.STALE) else max(worst, 2)
            problems.append(ch.problem(now_s) or ch.name)
    message = "all inputs fresh and valid" if not problems else "; ".join(problems)
    return status_msg(f"{node_name}: inputs", worst, message, values)


def model_status(node_name: str, core: AdvisorCore, latency: LatencyStats,
                 update_rate_hz: float) -> DiagnosticStatus:
    """Health of the real-time loop and the look-ahead."""
    h = core.health
    lagging = h.lag_s > core.config.max_lag_s
    hold = core.hold
    diverged = not core.state.finite or (hold is not None and hold.error)
    level = 2 if diverged else (1 if lagging or hold is not None or h.lookahead_error else 0)
    if hold is not None:
        message = hold.reason
    elif diverged:
        message = "model diverged"
    elif lagging:
        message = f"behind real time by {h.lag_s:.2f} s"
    elif h.lookahead_error:
        message = f"look-ahead failed: {h.lookahead_error}"
    else:
        message = "running in real time"
    values = {
        "lag_s": _f(h.lag_s),
        "max_lag_s": _f(h.max_lag_s),
        "max_allowed_lag_s": _f(core.config.max_lag_s),
        "model_time_s": _f(core.state.time_s),
        "update_rate_hz": _f(update_rate_hz),
        "model_steps": str(h.steps),
        "phase": core.phase.value,
        "lookahead_duration_s": _f(h.last_lookahead_wall_s),
        "lookahead_member_model": core.config.lookahead_member_model,
        "lookaheads_started": str(h.lookaheads_started),
        "lookaheads_finished": str(h.lookaheads_finished),
        "lookahead_running": str(core.runner.busy),
        "latency_median_s": _f(latency.percentile(50.0)),
        "latency_p99_s": _f(latency.percentile(99.0)),
        "latency_samples": str(len(latency.samples)),
        "resets": str(h.resets),
        "divergences": str(h.divergences),
        "last_divergence": h.last_divergence or "none",
        "reinitialisations": str(h.reinitialisations),
        "lag_skips": str(h.lag_skips),
        "skipped_s": _f(h.skipped_s),
        "lookaheads_discarded": str(h.lookaheads_discarded),
        "stale_predictions_dropped": str(h.stale_predictions_dropped),
    }
    return status_msg(f"{node_name}: model", level, message, values)


def recorder_status(node_name: str, path: str, messages: int, error: str | None) -> DiagnosticStatus:
    """State of the MCAP recorder."""
    if not path:
        return status_msg(f"{node_name}: recorder", 0, "recording off", {"record_path": ""})
    level = 2 if error else 0
    return status_msg(
        f"{node_name}: recorder", level,
        f"not recording: {error}" if error else "recording",
        {"record_path": path, "messages_written": str(messages),
         "recording": str(error is None)},
    )


def statistics_status(node_name: str, core: AdvisorCore, now_s: float) -> DiagnosticStatus:
    """The online wind and roll statistics (:mod:`blade_strike_ros.advisory.statistics`)."""
    stats = core.statistics
    values = stats.values(now_s)
    values["lookahead_mode"] = core.config.lookahead_mode
    short = stats.not_ready()
    if not core.needs_history:
        level, message = 0, "not used (lookahead_mode single-sample)"
    elif short is not None:
        level, message = 1, short
    else:
        level, message = 0, "history sufficient"
    return status_msg(f"{node_name}: statistics", level, message, values)
