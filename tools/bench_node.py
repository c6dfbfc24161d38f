"""Node benchmark: input-to-output latency and real-time lag at the default rates.

Starts the advisor as its own process with ``config/advisor.yaml``, publishes the three
inputs at their nominal rates (rotor speed 50 Hz on the representative run-up, IMU 100 Hz,
wind 10 Hz) from this process, and reads the advisor's own measurements from
``/diagnostics`` (status ``advisor: model``):

- latency: from an input's ``header.stamp`` (set when it is published) to the publication
  of the first ``tip_clearance`` computed from it, median and 99th percentile;
- lag: how far the model state is behind the node clock after each update (last, max);
- look-ahead duration: of every finished look-ahead, and apart those started with at least
  ``min_history_s`` of wind and roll history (the ``advisor: statistics`` status says "history
  sufficient"), i.e. the ensemble look-aheads: the rotor stays stopped for ``rotor_start_s``
  (default past ``min_history_s`` plus a look-ahead period) and only then runs up, so the first
  of them are ensembles of a whole engagement from rest, not the mean-wind look-aheads of the
  first ``min_history_s``; later ones start during the run-up.

Timings are printed, never asserted in tests.
"""

from __future__ import annotations

import math
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from tools.advisor_process import child_environment, stop_advisor


def bench_node(duration_s: float = 44.0, rotor_start_s: float = 34.0,
               startup_timeout_s: float = 90.0, overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """Run the node benchmark and return its numbers.

    Parameters
    ----------
    duration_s
        How long inputs are published after the advisor is up [s].
    rotor_start_s
        When the published rotor speed starts its run-up [s after the first input]; before it
        the rotor is stopped, so the look-aheads are whole engagements.
    startup_timeout_s
        How long to wait for the advisor to come up [s].
    overrides
        Parameters that replace those of ``config/advisor.yaml`` (e.g. ``{"lookahead_member_model":
        "full"}`` for a paired comparison); ``None``: the shipped file as it is.

    Returns
    -------
    dict
        ``latency_median_ms``, ``latency_p99_ms``, ``latency_samples``, ``lag_last_s``,
        ``lag_max_s``, ``lookahead_duration_s`` (the last), ``lookahead_durations_s`` (every
        finished one, in order), ``ensemble_lookahead_durations_s`` (those started with enough
        history: the ensemble), ``input_rates_hz`` and the settings used.
    """
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from blade_strike_ros.advisory.config import load_params_file
    from blade_strike_ros.model.profiles import run_up_fraction
    from blade_strike_ros.model.rotor_config import load_rotor_config
    from blade_strike_ros.resources import resolve_resource
    from blade_strike_ros.ros import conversions as cv

    params_file = resolve_resource("config/advisor.yaml")
    params = load_params_file(params_file)
    tmp_dir = None
    if overrides:
        import tempfile

        import yaml

        params = {**params, **overrides}
        tmp_dir = tempfile.TemporaryDirectory(prefix="bench_node_")
        params_file = Path(tmp_dir.name) / "advisor.yaml"
        params_file.write_text(yaml.safe_dump({"advisor": {"ros__parameters": params}}))
    omega0 = load_rotor_config(params.get("rotor_file", "config/h46.yaml")).nominal_rotor_speed_rad_s
    advisor = subprocess.Popen(
        [sys.executable, "-m", "blade_strike_ros.ros.advisor_node", "--ros-args",
         "--params-file", str(params_file)],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=child_environment())
    context = Context()
    rclpy.init(context=context)
    node = Node("blade_strike_bench", context=context)
    model_status: dict[str, str] = {}
    input_values: dict[str, str] = {}
    # per look-ahead index: whether it started with enough history, and its duration when done
    started_with_history: dict[int, bool] = {}
    durations: dict[int, float] = {}

    def on_diag(msg: DiagnosticArray) -> None:
        enough = None
        for s in msg.status:
            if s.name.endswith(": statistics"):
                enough = s.message == "history sufficient"
        for s in msg.status:
            if s.name.endswith(": model"):
                model_status.clear()
                model_status.update(cv.status_values(s))
                _note_lookaheads(model_status, enough, started_with_history, durations)
            elif s.name.endswith(": inputs"):
                input_values.clear()
                input_values.update(cv.status_values(s))

    node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 10)
    pub_rotor = node.create_publisher(cv.JointState, cv.ROTOR_STATE.name, cv.ROTOR_STATE.profile())
    pub_imu = node.create_publisher(cv.Imu, cv.SHIP_IMU.name, cv.SHIP_IMU.profile())
    pub_wind = node.create_publisher(cv.Vector3Stamped, cv.WIND.name, cv.WIND.profile())
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    state = {"tick": 0, "t0": 0.0}

    def publish() -> None:
        state["tick"] += 1
        now = time.time()
        t = now - state["t0"]
        pub_imu.publish(cv.imu_msg(now, 0.03 * math.sin(0.6 * t), 0.018 * math.cos(0.6 * t)))
        if state["tick"] % 2 == 0:
            omega = float(omega0 * run_up_fraction(max(0.0, t - rotor_start_s)))
            pub_rotor.publish(cv.joint_state_msg(now, omega, None))
        if state["tick"] % 10 == 0:
            pub_wind.publish(cv.wind_msg(now, -12.0 + 0.3 * math.sin(t), 3.0, 0.0))

    try:
        deadline = time.monotonic() + startup_timeout_s
        while not model_status and time.monotonic() < deadline and advisor.poll() is None:
            executor.spin_once(timeout_sec=0.05)
        if not model_status:
            err = advisor.stderr.read() if advisor.stderr is not None and advisor.poll() is not None else ""
            raise RuntimeError(f"advisor did not come up for the benchmark: {err[-500:]}")
        state["t0"] = time.time()
        node.create_timer(0.01, publish)
        end = time.monotonic() + duration_s
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
        settle = time.monotonic() + 1.5  # one more diagnostics message
        while time.monotonic() < settle:
            executor.spin_once(timeout_sec=0.05)
        result = dict(model_status)
    finally:
        stop_advisor(advisor)
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)
        if tmp_dir is not None:
            tmp_dir.cleanup()

    def num(key: str, scale: float = 1.0) -> float | None:
        try:
            v = float(result.get(key, "nan")) * scale
        except ValueError:
            return None
        return round(v, 3) if math.isfinite(v) else None

    return {
        "latency_median_ms": num("latency_median_s", 1e3),
        "latency_p99_ms": num("latency_p99_s", 1e3),
        "latency_samples": int(result.get("latency_samples", "0")),
        "lag_last_s": num("lag_s"),
        "lag_max_s": num("max_lag_s"),
        "lookahead_duration_s": num("lookahead_duration_s"),
        "lookaheads_finished": int(result.get("lookaheads_finished", "0")),
        "lookahead_durations_s": [round(durations[k], 3) for k in sorted(durations)],
        "ensemble_lookahead_durations_s": [round(durations[k], 3) for k in sorted(durations)
                                           if started_with_history.get(k)],
        "rotor_start_s": rotor_start_s,
        "input_rates_hz": {k[:-len("_rate_hz")]: float(v) for k, v in input_values.items()
                           if k.endswith("_rate_hz")},
        "duration_s": duration_s,
        "settings": {k: params.get(k) for k in ("dt_s", "n_modes", "aero_model",
                                                 "update_rate_hz", "publish_rate_hz",
                                                 "lookahead_period_s", "ensemble_members",
                                                 "lookahead_member_model", "min_history_s")},
        "latency_definition": "input header.stamp to publication of the first tip_clearance "
                              "computed from it (includes DDS transport and timer waits)",
    }


def _note_lookaheads(values: dict[str, str], enough_history: bool | None,
                     started_with_history: dict[int, bool], durations: dict[int, float]) -> None:
    """Book-keep look-aheads from one ``advisor: model`` status (about 1 Hz).

    A look-ahead first seen as started (``lookaheads_started`` rose) is marked with whether
    the same diagnostics message reported enough history; a finished one (``lookaheads_finished``
    rose to its index) gets the reported ``lookahead_duration_s``. With one status a second a
    look-ahead that starts and ends between two messages is still counted (both counters rose).
    """
    try:
        started = int(values.get("lookaheads_started", "0"))
        finished = int(values.get("lookaheads_finished", "0"))
        duration = float(values.get("lookahead_duration_s", "nan"))
    except ValueError:
        return
    for k in range(1, started + 1):
        started_with_history.setdefault(k, bool(enough_history))
    if finished >= 1 and finished not in durations and math.isfinite(duration):
        durations[finished] = duration


def _rss_mib(pid: int) -> float | None:
    """Resident memory of a process and its children (the look-ahead worker) [MiB]."""
    try:
        import psutil

        proc = psutil.Process(pid)
        total = proc.memory_info().rss
        for child in proc.children(recursive=True):
            try:
                total += child.memory_info().rss
            except psutil.Error:
                pass
        return round(total / 2**20, 1)
    except Exception:  # noqa: BLE001 - psutil missing or the process gone
        return _own_rss_mib(pid)


def _own_rss_mib(pid: int) -> float | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return round(int(line.split()[1]) / 1024, 1)
    except OSError:
        return None
    return None


def bench_load(duration_s: float = 60.0, imu_rate_hz: float = 1000.0,
               rotor_rate_hz: float = 1000.0, wind_rate_hz: float = 100.0,
               startup_timeout_s: float = 90.0, extra_args: list[str] | None = None) -> dict[str, Any]:
    """Drive the advisor process with high-rate inputs and report what it kept up with.

    The advisor runs as its own process with ``config/advisor.yaml``; this process publishes
    the IMU and rotor state at 1 kHz and the wind at 100 Hz (rotor on the representative
    run-up, then at speed) for ``duration_s`` and reads the advisor's ``/diagnostics``.

    Returns
    -------
    dict
        ``samples_sent`` / ``samples_received`` / ``samples_dropped`` per input,
        ``lag_last_s``, ``lag_max_s``, ``lag_skips``, ``publish_period_s``,
        ``latency_median_ms``, ``latency_p99_ms`` (the advisor's recent window), the
        advisory words seen, and ``memory_start_mib`` / ``memory_warm_mib`` (20 % in, at most
        10 s) / ``memory_end_mib`` (advisor plus look-ahead worker; ``advisor_only_*``
        without the worker).
    """
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    from blade_strike_ros.advisory.config import load_params_file
    from blade_strike_ros.model.profiles import run_up_fraction
    from blade_strike_ros.model.rotor_config import load_rotor_config
    from blade_strike_ros.resources import resolve_resource
    from blade_strike_ros.ros import conversions as cv

    params_file = resolve_resource("config/advisor.yaml")
    params = load_params_file(params_file)
    omega0 = load_rotor_config(params.get("rotor_file", "config/h46.yaml")).nominal_rotor_speed_rad_s
    advisor = subprocess.Popen(
        [sys.executable, "-m", "blade_strike_ros.ros.advisor_node", "--ros-args",
         "--params-file", str(params_file), *(extra_args or [])],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=child_environment())
    context = Context()
    rclpy.init(context=context)
    node = Node("blade_strike_load", context=context)
    status: dict[str, dict[str, str]] = {}
    words: dict[str, int] = {}

    def on_diag(msg: DiagnosticArray) -> None:
        for st in msg.status:
            status[st.name.split(": ")[-1]] = cv.status_values(st)

    def on_advisory(msg: DiagnosticStatus) -> None:
        if state["running"]:
            words[msg.message] = words.get(msg.message, 0) + 1

    state = {"running": False}
    node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 10)
    node.create_subscription(DiagnosticStatus, cv.ADVISORY.name, on_advisory, QoSProfile(
        depth=10, reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL))
    pub_rotor = node.create_publisher(cv.JointState, cv.ROTOR_STATE.name, cv.ROTOR_STATE.profile())
    pub_imu = node.create_publisher(cv.Imu, cv.SHIP_IMU.name, cv.SHIP_IMU.profile())
    pub_wind = node.create_publisher(cv.Vector3Stamped, cv.WIND.name, cv.WIND.profile())
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    sent = {"rotor/state": 0, "ship/imu": 0, "wind": 0}
    try:
        deadline = time.monotonic() + startup_timeout_s
        while "model" not in status and time.monotonic() < deadline and advisor.poll() is None:
            executor.spin_once(timeout_sec=0.05)
        if "model" not in status:
            err = advisor.stderr.read() if advisor.stderr is not None and advisor.poll() is not None else ""
            raise RuntimeError(f"advisor did not come up for the load benchmark: {err[-500:]}")
        memory_start = _rss_mib(advisor.pid)
        own_start = _own_rss_mib(advisor.pid)
        state["running"] = True
        memory_warm = own_warm = None
        t0 = time.monotonic()
        wall0 = time.time()
        while True:
            el = time.monotonic() - t0
            if el >= duration_s:
                break
            now = time.time()
            t = now - wall0
            omega = float(omega0 * run_up_fraction(max(0.0, t - 2.0)))
            while sent["ship/imu"] < int(el * imu_rate_hz) + 1:
                pub_imu.publish(cv.imu_msg(now, 0.03 * math.sin(0.6 * t), 0.018 * math.cos(0.6 * t)))
                sent["ship/imu"] += 1
                now += 1e-6  # distinct stamps when several are due at once
            while sent["rotor/state"] < int(el * rotor_rate_hz) + 1:
                pub_rotor.publish(cv.joint_state_msg(now, omega, None))
                sent["rotor/state"] += 1
                now += 1e-6
            while sent["wind"] < int(el * wind_rate_hz) + 1:
                pub_wind.publish(cv.wind_msg(now, -12.0 + 0.3 * math.sin(t), 3.0, 0.0))
                sent["wind"] += 1
                now += 1e-6
            executor.spin_once(timeout_sec=0.0)
            if memory_warm is None and el >= min(10.0, 0.2 * duration_s):
                memory_warm = _rss_mib(advisor.pid)  # look-ahead worker up by now
                own_warm = _own_rss_mib(advisor.pid)
            time.sleep(0.0005)
        state["running"] = False
        settle = time.monotonic() + 2.5  # the diagnostics after the last input
        while time.monotonic() < settle:
            executor.spin_once(timeout_sec=0.05)
        memory_end = _rss_mib(advisor.pid)
        own_end = _own_rss_mib(advisor.pid)
    finally:
        stop_advisor(advisor)
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)

    inputs = status.get("inputs", {})
    model = status.get("model", {})

    def num(values: dict[str, str], key: str, scale: float = 1.0) -> float | None:
        try:
            v = float(values.get(key, "nan")) * scale
        except ValueError:
            return None
        return round(v, 4) if math.isfinite(v) else None

    received = {k: int(inputs.get(f"{k.replace('/', '_')}_received", "0")) for k in sent}
    rejected = {k: int(inputs.get(f"{k.replace('/', '_')}_rejected", "0")) for k in sent}
    return {
        "duration_s": duration_s,
        "rates_hz": {"ship/imu": imu_rate_hz, "rotor/state": rotor_rate_hz, "wind": wind_rate_hz},
        "samples_sent": sent,
        "samples_received": received,
        "samples_dropped": {k: sent[k] - received[k] for k in sent},
        "samples_rejected": rejected,
        "lag_last_s": num(model, "lag_s"),
        "lag_max_s": num(model, "max_lag_s"),
        "lag_skips": int(model.get("lag_skips", "0")),
        "publish_period_s": round(1.0 / float(params.get("publish_rate_hz", 10.0)), 4),
        "latency_median_ms": num(model, "latency_median_s", 1e3),
        "latency_p99_ms": num(model, "latency_p99_s", 1e3),
        "latency_window": "the advisor's last 5000 input samples",
        "lookaheads_finished": int(model.get("lookaheads_finished", "0")),
        "advisories_seen": words,
        "memory_start_mib": memory_start,
        "memory_warm_mib": memory_warm,
        "memory_end_mib": memory_end,
        "advisor_only_memory_start_mib": own_start,
        "advisor_only_memory_warm_mib": own_warm,
        "advisor_only_memory_end_mib": own_end,
        "memory_note": "memory_* include the look-ahead worker process, spawned at the first "
                       "look-ahead (after start, before warm)",
    }


if __name__ == "__main__":
    import json

    if "--load" in sys.argv:
        print(json.dumps(bench_load(), indent=2))
    else:
        print(json.dumps(bench_node(), indent=2))
