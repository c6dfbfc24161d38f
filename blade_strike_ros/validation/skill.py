"""Skill score of the advisor (issue 11, point 6): ``make skill`` writes ``docs/skill.md``.

Cases: synthetic engagements (rotor stopped, then the standard run-up) and disengagements
(rotor at speed, then the run-down) in turbulent wind around the steady-wind envelope
boundary of the baseline deck: several directions, speeds relative to the steady limit of
their direction, turbulence intensities and roll cases.

For each case:

- the **wind** on the ``wind`` topic is one history drawn from
  :func:`blade_strike_ros.model.turbulence.generate_wind_history` (Gauss-Markov per axis,
  time scale 2 s, sigma_z = 0.5 sigma_h, 3 deg direction wander of time scale 20 s); the
  **ship** rolls as a sinusoid (or not);
- the **advice** is the shipped advisor (default parameters, the loop of
  :mod:`blade_strike_ros.advisory.loop` over :class:`~blade_strike_ros.advisory.core.AdvisorCore`,
  synchronous look-ahead as in offline replay) fed 20 s of those inputs (``min_history_s``)
  and read at the tick the rotor starts (the first full ensemble starts then, so the advice is
  on the freshest prediction; the node would be up to ``lookahead_period_s`` older). Beside
  it, at the same instant from the same model state: the **single-sample** look-ahead (the
  held last wind and roll samples: the advisor before issue 11) and the **mean-wind**
  look-ahead (the ensemble's member 0: estimated mean wind, fitted roll);
- the **truth** is the same model run from that state through the very wind that follows
  (and the true roll).

Missed alarm: GO or CAUTION, and the truth goes below the criterion. False alarm: NO-GO
while the truth stays above criterion + margin. Availability: share of the truly safe cases
(truth >= criterion + margin) advised GO. Results are cached per case in
``docs/data/skill_cases.jsonl`` (keyed by the case and the settings), so a rerun resumes.

Run: ``python -m blade_strike_ros.validation.skill --out docs/skill.md [--workers 2]``.
The ensemble-size study (``--members 12 --cache docs/data/skill_cases_n12.jsonl --out
/tmp/n12.md``, ~25 min) is added to ``docs/skill.md`` when its cache is complete.
"""

from __future__ import annotations

import argparse
import csv
import functools
import hashlib
import json
import math
import os
import sys
import time
from collections.abc import Iterable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import binom

from blade_strike_ros.advisory.tail import TAIL_VERSION
from blade_strike_ros.model import revision

KNOT_M_S = 0.514444
#: Directions of the wind over the deck [deg] (0 = from ahead, 90 = from starboard).
DIRECTIONS_DEG = (60.0, 90.0, 270.0)
#: Speeds relative to the steady limit of the direction [kn].
OFFSETS_KN = (-20.0, -15.0, -10.0, -5.0, 0.0, 5.0)
#: Turbulence intensities sigma_h / |mean|.
INTENSITIES = (0.05, 0.15, 0.25)
#: Roll cases: (amplitude [deg], period [s]).
ROLLS = ((0.0, 9.0), (3.0, 9.0))
KINDS = ("engage", "disengage")
TIME_SCALE_S = 2.0
VERTICAL_RATIO = 0.5
WANDER_DEG = 3.0
HISTORY_S = 20.0
TICK_S = 0.05
WIND_DT_S = 0.1
ENVELOPE_FILE = "config/envelopes/baseline.csv"


@dataclass(frozen=True)
class SkillCase:
    """One synthetic engagement or disengagement."""

    kind: str
    direction_deg: float
    offset_kn: float
    speed_kn: float
    intensity: float
    roll_deg: float
    roll_period_s: float
    seed: int

    @property
    def name(self) -> str:
        """Unique case name (the cache key, with the settings' fingerprint)."""
        return (f"{self.kind}-d{self.direction_deg:g}-o{self.offset_kn:+g}-ti{self.intensity:g}"
                f"-r{self.roll_deg:g}-s{self.seed}")


def steady_limits_kn(path: str | Path) -> dict[float, float]:
    """Steady-wind limit per direction [kn]: where the envelope's clearance crosses the
    criterion (linear between grid speeds; the rotor file's criterion 0.2032 m).
    """
    from blade_strike_ros.resources import resolve_resource

    rows = list(csv.DictReader(Path(resolve_resource(str(path))).open()))
    by_dir: dict[float, list[tuple[float, float]]] = {}
    for r in rows:
        by_dir.setdefault(float(r["wod_dir_deg"]), []).append(
            (float(r["wod_speed_kn"]), float(r["min_clearance_m"])))
    criterion = 0.2032
    out = {}
    for d, pts in by_dir.items():
        pts.sort()
        for (s0, c0), (s1, c1) in zip(pts, pts[1:]):
            if c0 >= criterion > c1:
                out[d] = s0 + (s1 - s0) * (c0 - criterion) / (c0 - c1)
                break
    return out


#: Speeds scanned for the first crossing of the run-down limit [kn], and its tolerance [kn].
RUNDOWN_SCAN_KN = (5.0, 60.0, 2.5)
RUNDOWN_TOLERANCE_KN = 0.1


def rundown_clearance_m(model: Any, speed_kn: float, direction_deg: float) -> float:
    """Minimum clearance of a whole disengagement (the run-down profile from Omega_0) in
    steady wind, no roll, from the steady state at speed: the advisor's model as in
    :func:`run_case` (the mean-wind member of a calm-sea disengagement).
    """
    from blade_strike_ros.advisory.phase import RotorPhase
    from blade_strike_ros.model.environment import WindOverDeck, ship_vector_from_wod

    vec = ship_vector_from_wod(WindOverDeck(speed_kn * KNOT_M_S, math.radians(direction_deg)))
    omega0 = model.nominal_rotor_speed_rad_s
    m = model.copy()
    inputs = _inputs((float(vec[0]), float(vec[1]), float(vec[2])), omega0, 0.0, 0.0)
    m.sim.reset_steady(omega0, m.hub_wind(inputs), settle_s=1.0)
    return float(m.predict(RotorPhase.AT_SPEED, inputs).min_clearance_m)


def rundown_limits_kn(directions: Iterable[float] = DIRECTIONS_DEG) -> dict[float, float]:
    """Steady-wind disengagement limit per direction [kn]: the lowest speed where the
    run-down's minimum clearance falls below the criterion (scan ``RUNDOWN_SCAN_KN``, then
    bisection to ``RUNDOWN_TOLERANCE_KN``; about 15 runs of 0.4 s per direction).

    The run-down limit is not the engagement envelope's: in the run-down the droop stops
    extend as the rotor slows, and a blade flapping below the stop angle then keeps it from
    extending (paper, stop rule 2), so the blade flaps down unchecked (conclusion 5).
    Directions with no crossing in the scan get ``inf``.
    """
    from blade_strike_ros.advisory.model_adapter import SimulatorModel

    model = SimulatorModel(_config())
    crit = model.clearance_criterion_m
    lo_kn, hi_kn, step = RUNDOWN_SCAN_KN
    out: dict[float, float] = {}
    for d in directions:
        prev = None
        out[float(d)] = math.inf
        for speed in np.arange(lo_kn, hi_kn + 1e-9, step):
            if rundown_clearance_m(model, float(speed), d) < crit:
                if prev is None:
                    out[float(d)] = float(speed)
                    break
                a, b = prev, float(speed)  # above the criterion at a, below at b
                while b - a > RUNDOWN_TOLERANCE_KN:
                    mid = 0.5 * (a + b)
                    if rundown_clearance_m(model, mid, d) < crit:
                        b = mid
                    else:
                        a = mid
                out[float(d)] = 0.5 * (a + b)
                break
            prev = float(speed)
    return out


def make_cases(limits: dict[float, float],
               rundown_limits: dict[float, float] | None = None) -> list[SkillCase]:
    """The case grid (216 cases): engagements around the engagement envelope's limits,
    disengagements around ``rundown_limits`` (their own steady limit; the engagement
    limits when ``None``).
    """
    cases = []
    seed = 1000
    for kind in KINDS:
        ref = limits if kind == "engage" or rundown_limits is None else rundown_limits
        for d in DIRECTIONS_DEG:
            for off in OFFSETS_KN:
                for ti in INTENSITIES:
                    for amp, period in ROLLS:
                        seed += 1
                        speed = max(1.0, round(ref[d] + off, 2))
                        cases.append(SkillCase(kind, d, off, speed, ti, amp, period, seed))
    return cases


def _config(members: int | None = None, seed: int | None = None) -> Any:
    from blade_strike_ros.advisory.config import AdvisorConfig

    # shipped defaults; synchronous look-ahead and one full ensemble at the decision tick
    cfg = AdvisorConfig(lookahead_in_process=False, lookahead_period_s=120.0,
                        prediction_timeout_s=120.0, update_rate_hz=20.0,
                        publish_rate_hz=10.0, marker_rate_hz=1.0, recovery_s=0.5)
    # a study of N: the shipped advisor with another ensemble size (branches included); a
    # study of the draws: another ensemble_seed (other members, the same cases and truths)
    if members is not None:
        cfg = cfg.with_values({"ensemble_members": members})
    return cfg if seed is None else cfg.with_values({"ensemble_seed": seed})


#: The ensemble-size study (``--members 12 --cache STUDY_CACHE``), shown when complete.
STUDY_MEMBERS = 6
STUDY_CACHE = "docs/data/skill_cases_n6.jsonl"
#: Bump when the study itself changes in a way that changes the results.
SKILL_VERSION = 3
#: Advisor settings that only decide on the members (the report re-decides every case from
#: the stored member clearances with the current values, so they are not in the fingerprint).
DECISION_FIELDS = ("max_risk", "decision_quantile", "ensemble_tail", "ensemble_spread_inflation",
                   "ensemble_location_shift", "ensemble_location_shift_disengagement",
                   "droop_extension_guard_rev")
#: Advisor settings that change disengagement members only (the droop-stop branches): an
#: engagement's cached result does not depend on them.
RUN_DOWN_FIELDS = ("droop_extension_branches", "droop_extension_branch_lead_s")
#: Advisor settings added after cases were cached, at the value that reproduces the earlier
#: advisor bit for bit: left out of the fingerprint at that value, so the stored studies stay
#: valid (``ensemble_member_start: stationary``, session 9: the shipped 216 cases rerun with
#: it equal session 8's members, branches and truths exactly).
LEGACY_DEFAULTS: dict[str, Any] = {"ensemble_member_start": "stationary", "lookahead_member_model": "full"}
#: The members' models whose stored studies the report shows (a study computed on full members
#: before session 11's reduced look-ahead member keeps its meaning: members within 1 cm,
#: docs/validation.md "Reduced member in the look-ahead").
STUDY_MEMBER_MODELS = ("auto", "full")


def fingerprint(members: int | None = None, kind: str = "disengage", seed: int | None = None,
                history_s: float = HISTORY_S, member_model: str | None = None) -> str:
    """Settings the cached results depend on (advisor config, case constants, study version).

    The rotor and ship files are not in it: their hash is stored with every case
    (:func:`files_sha`) and the report names any case computed with other files than the
    current ones (rerun with ``--fresh`` after a physics change). The settings of the
    droop-stop branches (:data:`RUN_DOWN_FIELDS`) count only for a disengagement with
    branches (``droop_extension_branches`` > 1). ``member_model``: another
    ``lookahead_member_model`` than the shipped one (a stored study's).
    """
    config = _config(members, seed)
    if member_model is not None:
        config = config.with_values({"lookahead_member_model": member_model})
    split = kind != "engage" and config.droop_extension_branches > 1
    skip = DECISION_FIELDS + (() if split else RUN_DOWN_FIELDS)
    cfg = {k: v for k, v in asdict(config).items()
           if k not in skip and not (k in LEGACY_DEFAULTS and LEGACY_DEFAULTS[k] == v)}
    h = hashlib.sha256(json.dumps(cfg, sort_keys=True, default=str).encode())
    h.update(repr((SKILL_VERSION, TIME_SCALE_S, VERTICAL_RATIO, WANDER_DEG, history_s, TICK_S,
                   WIND_DT_S)).encode())
    return h.hexdigest()[:12]


#: Provenance keys of the rotor and ship files (text, no physics): left out of :func:`files_sha`.
PROVENANCE_KEYS = frozenset({"note", "source"})


def _physics(data: Any) -> Any:
    """Parsed YAML without its provenance strings (:data:`PROVENANCE_KEYS`)."""
    if isinstance(data, dict):
        return {k: _physics(v) for k, v in data.items() if k not in PROVENANCE_KEYS}
    if isinstance(data, list):
        return [_physics(v) for v in data]
    return data


def files_sha(paths: tuple[str | Path, ...] | None = None) -> str:
    """Hash of the content of the rotor and ship files the advisor loads (parsed YAML without
    the provenance notes and sources, so a comment or a reworded note does not count; stored
    with each case), and from revision 1 on the model's physics revision
    (:mod:`blade_strike_ros.model.revision`), so a change of the equations flags the stored cases
    as stale as a changed file does. ``paths``: other files (default: the shipped advisor's).
    """
    import yaml

    from blade_strike_ros.resources import resolve_resource

    cfg = _config()
    h = hashlib.sha256()
    for f in paths or (cfg.rotor_file, cfg.ship_file):
        data = yaml.safe_load(Path(resolve_resource(str(f))).read_text())
        h.update(json.dumps(_physics(data), sort_keys=True, default=str).encode())
    tag = revision.revision_key()  # the physics' revision from 1 on: a model change counts as a file change
    if tag:
        h.update(json.dumps(tag, sort_keys=True).encode())
    return h.hexdigest()[:12]


@dataclass(frozen=True)
class _Replay:
    """One case replayed to its decision tick (:func:`_replay`)."""

    model: Any
    core: Any
    out: Any
    stats: Any
    wind: Any
    mean: tuple[float, float, float]
    t_start_s: float
    history_s: float
    amp_rad: float
    w_roll_rad_s: float
    phase0_rad: float


def _replay(case: SkillCase, cfg: Any, history_s: float = HISTORY_S) -> _Replay:
    """The case's wind and roll fed to the advisor for ``history_s`` (the module doc: 20 s), up
    to the tick the rotor starts.
    """
    from blade_strike_ros.advisory.core import AdvisorCore
    from blade_strike_ros.advisory.lookahead import SynchronousLookahead
    from blade_strike_ros.advisory.loop import AdvisorLoop
    from blade_strike_ros.advisory.model_adapter import SimulatorModel
    from blade_strike_ros.model.environment import WindOverDeck, ship_vector_from_wod
    from blade_strike_ros.model.turbulence import TurbulenceStatistics, generate_wind_history

    model = SimulatorModel(cfg)
    omega0 = model.nominal_rotor_speed_rad_s
    wod = WindOverDeck(case.speed_kn * KNOT_M_S, math.radians(case.direction_deg))
    vec = ship_vector_from_wod(wod)
    mean = (float(vec[0]), float(vec[1]), float(vec[2]))
    stats = TurbulenceStatistics.from_intensity(
        mean, case.intensity, TIME_SCALE_S, math.radians(WANDER_DEG), vertical_ratio=VERTICAL_RATIO)
    wind = generate_wind_history(stats, history_s + 40.0, case.seed, dt_s=WIND_DT_S)
    engage = case.kind == "engage"
    omega = 0.0 if engage else omega0
    if not engage:
        model.sim.reset_steady(omega0, model.hub_wind(_inputs(mean, omega0, 0.0, 0.0)), settle_s=1.0)
    core = AdvisorCore(cfg, model, SynchronousLookahead())
    loop = AdvisorLoop(core)
    amp = math.radians(case.roll_deg)
    w_roll = 2.0 * math.pi / case.roll_period_s
    phase0 = (case.seed * 0.7) % (2.0 * math.pi)
    t0 = 1000.0
    n = round(history_s / TICK_S)
    out = None
    for i in range(n + 1):
        rel = i * TICK_S
        t = t0 + rel
        # + a 1e-4 rad ripple (an IMU is never exactly constant; the stuck check would fire)
        roll = amp * math.sin(w_roll * rel + phase0) + 1e-4 * math.sin(1.3 * rel)
        rate = amp * w_roll * math.cos(w_roll * rel + phase0) + 1.3e-4 * math.cos(1.3 * rel)
        core.on_rotor(t, [omega], [], stamp_s=t)
        core.on_imu(t, (math.sin(roll / 2), 0.0, 0.0, math.cos(roll / 2)), 0.0, rate, stamp_s=t)
        if i % 2 == 0:
            v = wind.air_velocity_m_s[round(rel / WIND_DT_S)]
            core.on_wind(t, float(v[0]), float(v[1]), float(v[2]), stamp_s=t)
        out = loop.tick(t)
    assert out is not None
    return _Replay(model, core, out, stats, wind, mean, t0 + n * TICK_S, history_s, amp, w_roll, phase0)


def run_case(case: SkillCase, members: int | None = None, seed: int | None = None,
             history_s: float = HISTORY_S) -> dict[str, Any]:
    """Advice and truth of one case (see the module doc); ``members`` overrides the shipped
    ensemble size (a study of N; the report is then not the shipped advisor's), ``history_s``
    the inputs before the rotor start (a study of the history length; other wind draws).
    """
    from blade_strike_ros.advisory.decision import decide_advisory
    from blade_strike_ros.advisory.phase import RotorPhase
    from blade_strike_ros.model.environment import ShipRoll
    from blade_strike_ros.model.wind_history import WindHistory

    wall0 = time.perf_counter()
    cfg = _config(members, seed)
    rep = _replay(case, cfg, history_s)
    model, core, out, wind = rep.model, rep.core, rep.out, rep.wind
    engage = case.kind == "engage"
    amp, w_roll, phase0, t_start = rep.amp_rad, rep.w_roll_rad_s, rep.phase0_rad, rep.t_start_s
    result = core.result
    pred = result.prediction if result is not None else None
    ens = pred.ensemble if pred is not None else None
    phase = core.phase
    expected = RotorPhase.STOPPED if engage else RotorPhase.AT_SPEED
    crit = core.criterion_m
    margin = cfg.caution_margin_m
    current = core.state.min_clearance_m
    # single-sample look-ahead at the same instant, from the same state
    held = core.held_inputs(t_start)
    single = model.copy().predict(phase, held)
    single_adv = decide_advisory(
        current_clearance_m=current, predicted_min_clearance_m=single.min_clearance_m,
        prediction_age_s=0.0, prediction_timeout_s=cfg.prediction_timeout_s, input_problems=[],
        model_problems=[], criterion_m=crit, caution_margin_m=margin)
    mean_c = ens.mean_member_clearance_m if ens is not None else float("nan")
    mean_adv = decide_advisory(
        current_clearance_m=current, predicted_min_clearance_m=mean_c, prediction_age_s=0.0,
        prediction_timeout_s=cfg.prediction_timeout_s, input_problems=[], model_problems=[],
        criterion_m=crit, caution_margin_m=margin)
    # truth: the same state through the very wind and roll that follow
    k0 = round(history_s / WIND_DT_S)
    future = WindHistory(wind.time_s[k0:] - wind.time_s[k0], wind.air_velocity_m_s[k0:])
    true_roll = ShipRoll(amp, case.roll_period_s, (w_roll * history_s + phase0) % (2 * math.pi),
                         model.hub_height_m)
    truth = model.copy().predict(phase, held, wind=future, roll=true_roll)
    return {
        "case": case.name, **asdict(case),
        "phase": phase.value, "phase_ok": phase is expected,
        "criterion_m": crit, "margin_m": margin, "current_clearance_m": current,
        "truth_min_clearance_m": truth.min_clearance_m,
        "advice": out.advisory.level.word, "advice_reason": out.advisory.reason,
        "ensemble_quantile_m": pred.min_clearance_m if pred is not None else None,
        "probability_below": ens.probability_below_criterion if ens is not None else None,
        "members": ens.members if ens is not None else 0,
        "members_below": ens.below if ens is not None else None,
        "member_clearances_m": list(ens.member_clearances_m) if ens is not None else [],
        "member_extension_waits_s": list(ens.member_extension_waits_s) if ens is not None else [],
        "member_branch_clearances_m": ([list(b) for b in ens.branch_clearances_m]
                                       if ens is not None else []),
        "branch_split_time_s": ens.split_time_s if ens is not None else None,
        "member_sampling": ens.member_sampling if ens is not None else cfg.ensemble_member_sampling,
        "member_model": ens.member_model if ens is not None else None,
        "droop_stop_speed_rad_s": model.droop_stop_speed_rad_s,
        "mean_wind_clearance_m": mean_c, "mean_wind_advice": mean_adv.level.word,
        "single_clearance_m": single.min_clearance_m, "single_advice": single_adv.level.word,
        "estimated_mean_speed_kn": (math.hypot(*ens.wind_mean_m_s[:2]) / KNOT_M_S
                                    if ens is not None else None),
        "estimated_intensity": (math.sqrt(0.5 * (ens.wind_sigma_m_s[0] ** 2
                                                 + ens.wind_sigma_m_s[1] ** 2))
                                / max(math.hypot(*ens.wind_mean_m_s[:2]), 1e-9)
                                if ens is not None else None),
        "decision": {**{k: getattr(cfg, k) for k in DECISION_FIELDS},
                     "tail_version": TAIL_VERSION},
        "wall_s": round(time.perf_counter() - wall0, 2),
        "files_sha": files_sha(),
    }


#: Member laws of the diagnosis (:func:`member_laws`): E = the shipped advisor's members
#: (estimated statistics, its member start), ES = the same with a stationary start, T = the
#: true statistics without the wander, TW = the truth generator (true statistics and wander,
#: stationary start), O = the truth's own conditional law (its gust and wander processes
#: continued from their values at the rotor start).
MEMBER_LAWS = ("E", "ES", "T", "TW", "O")
#: The diagnosis' case set: 15 % turbulence, >= 10 kn below the steady limit (the goal band).
MEMBER_LAW_CACHE = "docs/data/skill_member_laws.jsonl"


def member_laws(case: SkillCase, members: int = 32) -> dict[str, Any]:
    """Minimum clearances of ``members`` runs of one case under each member law of
    :data:`MEMBER_LAWS` (the diagnosis of docs/skill.md): the same model state, the same roll
    draws (the advisor's, from its roll fit) and the same independent-member sampling, only
    the wind law differs. Which law puts the lower tail where: E against T/TW/O separates what
    the window's estimates do from what the truth generator does.
    """
    from blade_strike_ros.advisory.ensemble import WIND_DT_S as MEMBER_DT_S
    from blade_strike_ros.advisory.ensemble import member_draws, member_rolls
    from blade_strike_ros.advisory.statistics import WindEstimate
    from blade_strike_ros.model.environment import ShipRoll
    from blade_strike_ros.model.turbulence import _gauss_markov, generate_ensemble
    from blade_strike_ros.model.wind_history import WindHistory

    wall0 = time.perf_counter()
    cfg = _config()
    rep = _replay(case, cfg)
    model, core, stats, wind = rep.model, rep.core, rep.stats, rep.wind
    phase = core.phase
    held = core.held_inputs(rep.t_start_s)
    start = core.model_time_s
    snap = core.statistics.snapshot(start)
    est = snap.wind
    assert est is not None and MEMBER_DT_S == WIND_DT_S
    m = members
    horizon = 40.0
    nh = math.ceil(horizon / WIND_DT_S - 1e-9) + 1
    times = WIND_DT_S * np.arange(nh)
    rolls = member_rolls(snap.roll, start, m + 1, horizon, model.hub_height_m, np.random.default_rng(7))[0][1:]
    true_est = WindEstimate(est.samples, est.span_s, rep.mean, (0.0, 0.0, 0.0), stats.sigma_m_s,
                            (0.0, 0.0, 0.0), stats.time_scale_s, 0.0, None)
    laws: dict[str, np.ndarray] = {
        "E": member_draws(est, m + 1, horizon, np.random.default_rng(11), start=cfg.ensemble_member_start,
                          start_time_s=start).winds[1:],
        "ES": member_draws(est, m + 1, horizon, np.random.default_rng(11)).winds[1:],
        "T": member_draws(true_est, m + 1, horizon, np.random.default_rng(11)).winds[1:],
        "TW": np.asarray(generate_ensemble(stats, horizon, m, 13, dt_s=WIND_DT_S,
                                           include_mean=False).velocity_m_s)[:, :nh],
    }
    # the truth generator's own processes (the draws of generate_ensemble for the case seed)
    n = wind.time_s.size
    rng0 = np.random.default_rng(case.seed)
    u_true = _gauss_markov(rng0, np.asarray(stats.sigma_m_s)[None, :], stats.time_scale_s, WIND_DT_S, (1, 3), n)[0]
    th_true = _gauss_markov(rng0, np.full(1, stats.wander_sigma_rad), stats.wander_time_scale_s, WIND_DT_S,
                            (1,), n)[0]
    k0 = round(HISTORY_S / WIND_DT_S)
    rng = np.random.default_rng(17)
    a = math.exp(-WIND_DT_S / stats.time_scale_s)
    aw = math.exp(-WIND_DT_S / stats.wander_time_scale_s)
    sig = np.asarray(stats.sigma_m_s)
    u = np.empty((m, nh, 3))
    th = np.empty((m, nh))
    u[:, 0], th[:, 0] = u_true[:, k0], th_true[k0]
    for j in range(1, nh):
        u[:, j] = a * u[:, j - 1] + sig * math.sqrt(1 - a * a) * rng.standard_normal((m, 3))
        th[:, j] = aw * th[:, j - 1] + stats.wander_sigma_rad * math.sqrt(1 - aw * aw) * rng.standard_normal(m)
    mx, my, mz = rep.mean
    o = np.empty((m, nh, 3))
    o[..., 0] = mx * np.cos(th) + my * np.sin(th) + u[..., 0]
    o[..., 1] = my * np.cos(th) - mx * np.sin(th) + u[..., 1]
    o[..., 2] = mz + u[..., 2]
    laws["O"] = o
    future = WindHistory(wind.time_s[k0:] - wind.time_s[k0], wind.air_velocity_m_s[k0:])
    true_roll = ShipRoll(rep.amp_rad, case.roll_period_s,
                         (rep.w_roll_rad_s * HISTORY_S + rep.phase0_rad) % (2 * math.pi), model.hub_height_m)
    row: dict[str, Any] = {
        "case": case.name, "kind": case.kind, "offset_kn": case.offset_kn, "seed": case.seed,
        "truth": model.copy().predict(phase, held, wind=future, roll=true_roll).min_clearance_m,
        "oracle_start_err": float(np.max(np.abs(o[:, 0] - wind.air_velocity_m_s[k0]))),
        "est_sigma": list(est.sigma_m_s), "true_sigma": list(stats.sigma_m_s), "est_T": est.time_scale_s,
        "est_mean": list(est.mean_m_s), "true_mean": list(rep.mean), "est_mean_se": list(est.mean_stderr_m_s),
        "est_sigma_se": list(est.sigma_stderr_m_s)}
    for key, arr in laws.items():
        preds = model.copy().predict_members(phase, held, [WindHistory(times, arr[i]) for i in range(m)], rolls)
        row[key] = [p.min_clearance_m for p in preds]
    row["wall_s"] = round(time.perf_counter() - wall0, 2)
    return row


def member_law_summary(rows: list[dict[str, Any]], law: str, kind: str,
                       criterion_m: float = 0.2032) -> dict[str, float]:
    """Means over the cases of one kind of the members' (limited at contact) mean, standard
    deviation, empirical 10 % quantile, share at contact and share below the criterion, and
    the median estimated time scale (:func:`member_laws`).
    """
    sub = [r for r in rows if r["kind"] == kind and law in r]
    if not sub:
        return {}
    x = [np.maximum(np.asarray(r[law], dtype=float), 0.0) for r in sub]
    return {"cases": float(len(sub)), "mean": float(np.mean([v.mean() for v in x])),
            "sd": float(np.mean([v.std(ddof=1) for v in x])),
            "q10": float(np.mean([np.quantile(v, 0.1) for v in x])),
            "contact": float(np.mean([np.mean(v <= 0.0) for v in x])),
            "below": float(np.mean([np.mean(v < criterion_m) for v in x])),
            "truth_below": float(np.mean([r["truth"] < criterion_m for r in sub]))}


def _inputs(mean: tuple[float, float, float], omega: float, roll: float, rate: float) -> Any:
    from blade_strike_ros.advisory.inputs import RotorSample, ShipMotionSample, WindSample
    from blade_strike_ros.advisory.lookahead import ModelInputs

    return ModelInputs(RotorSample(omega, None), ShipMotionSample(roll, rate), WindSample(*mean))


# -- scoring ------------------------------------------------------------------------------
def _score(rows: list[dict[str, Any]], advice_key: str) -> dict[str, Any]:
    below = [r for r in rows if r["truth_min_clearance_m"] < r["criterion_m"]]
    safe = [r for r in rows if r["truth_min_clearance_m"] >= r["criterion_m"] + r["margin_m"]]
    go_like = ("GO", "CAUTION")
    missed = [r for r in below if r[advice_key] in go_like]
    false = [r for r in safe if r[advice_key] == "NO-GO"]
    avail = [r for r in safe if r[advice_key] == "GO"]
    return {"cases": len(rows), "truly_below": len(below), "truly_safe": len(safe),
            "missed": len(missed), "false": len(false), "go_of_safe": len(avail),
            "availability": len(avail) / len(safe) if safe else float("nan"),
            "missed_cases": [r["case"] for r in missed]}


def _probability(r: dict[str, Any], key: str) -> float:
    if key == "ensemble":
        p = r["probability_below"]
        return 1.0 if p is None else float(p)
    c = r["mean_wind_clearance_m" if key == "mean" else "single_clearance_m"]
    return 1.0 if not (c == c) or c < r["criterion_m"] else 0.0


def _brier(rows: list[dict[str, Any]], key: str) -> float:
    if not rows:
        return math.nan
    return float(np.mean([(_probability(r, key) - float(r["truth_min_clearance_m"] < r["criterion_m"])) ** 2
                          for r in rows]))


BINS = ((0.0, 0.1), (0.1, 0.3), (0.3, 0.6), (0.6, 1.0001))


def _reliability(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    out = []
    for lo, hi in BINS:
        sel = [r for r in rows if lo <= _probability(r, "ensemble") < hi]
        if not sel:
            out.append({"bin": (lo, min(hi, 1.0)), "n": 0})
            continue
        n = len(sel)
        p = float(np.mean([_probability(r, "ensemble") for r in sel]))
        k = sum(r["truth_min_clearance_m"] < r["criterion_m"] for r in sel)
        lo_k, hi_k = binom.ppf(0.05, n, p), binom.ppf(0.95, n, p)
        out.append({"bin": (lo, min(hi, 1.0)), "n": n, "mean_p": p, "observed": k / n, "k": k,
                    "interval": (lo_k / n, hi_k / n), "inside": bool(lo_k <= k <= hi_k)})
    return out


# -- the shipped decision on the stored members, and the tail estimators compared --------
def redecide(row: dict[str, Any], cfg: Any, tail: str | None = None,
             inflation: float | None = None, shift: float | None = None,
             guard_rev: float | None = None, branches: bool = True, pairs: bool = True,
             contact_guard: bool = True) -> dict[str, Any]:
    """The ensemble advice of one stored case under the decision settings of ``cfg`` (or
    the given tail estimator, spread factor and location shift; ``tail="student-t-all"``:
    the Student-t tail with member 0 counted as a draw, for the comparison): the same
    :func:`~blade_strike_ros.advisory.tail.ensemble_tail` and :func:`decide_advisory` the
    advisor runs on the same member clearances, so it equals the replayed advisor's advice
    with those settings. ``branches`` False: the stored droop-stop branches are ignored (the
    advice of the same members without the split; their own winds are the unsplit members'
    bit for bit, ``model.ensemble.run_branched``). ``pairs`` False: antithetic members
    (``member_sampling`` of the row) are treated as independent draws; ``contact_guard``
    False: no contact guard (both for the comparison only). Rows without members (or without
    the current clearance) and a recorded STRIKE keep their recorded advice.

    Returns
    -------
    dict
        ``advice``, ``probability_below`` and ``ensemble_quantile_m``.
    """
    from blade_strike_ros.advisory.decision import decide_advisory
    from blade_strike_ros.advisory.ensemble import antithetic_pairs
    from blade_strike_ros.advisory.tail import ensemble_tail, marginal_extension, tail_estimate

    members = row.get("member_clearances_m") or []
    n_pairs = (antithetic_pairs(len(members) - 1, row.get("member_sampling", "independent"))
               if pairs else 0)
    waits = row.get("member_extension_waits_s") or [0.0] * len(members)  # not stored: no guard
    marginal = marginal_extension(waits, float(row.get("droop_stop_speed_rad_s") or 0.0),
                                  cfg.droop_extension_guard_rev if guard_rev is None else guard_rev)
    # a recorded STRIKE (the clearance over the fuselage gone) does not depend on the members
    if not members or row.get("current_clearance_m") is None or row["advice"] == "STRIKE":
        return {"advice": row["advice"], "probability_below": row.get("probability_below"),
                "ensemble_quantile_m": row.get("ensemble_quantile_m")}
    lam = cfg.ensemble_spread_inflation if inflation is None else inflation
    dlt = cfg.location_shift(row["kind"] == "disengage") if shift is None else shift
    if tail == "student-t-all":  # the first Student-t variant: member 0 counted as a draw
        est = tail_estimate(members, row["criterion_m"], cfg.decision_quantile, "student-t",
                            lam, location_shift=dlt)
    else:
        stored = row.get("member_branch_clearances_m") or []
        sets = (tuple(tuple(b) for b in stored)
                if branches and len(stored) == len(members) and any(stored) else None)
        est = ensemble_tail(members, row["criterion_m"], cfg.decision_quantile,
                            tail or cfg.ensemble_tail, lam, location_shift=dlt, marginal=marginal,
                            branches=sets, pairs=n_pairs, contact_guard=contact_guard)
    adv = decide_advisory(
        strike_clearance_m=math.inf, current_clearance_m=float(row["current_clearance_m"]),
        predicted_min_clearance_m=est.quantile_clearance_m, prediction_age_s=0.0,
        prediction_timeout_s=cfg.prediction_timeout_s, input_problems=[], model_problems=[],
        criterion_m=row["criterion_m"], caution_margin_m=row["margin_m"],
        probability_below_criterion=est.probability_below, max_risk=cfg.max_risk)
    return {"advice": adv.level.word, "probability_below": est.probability_below,
            "ensemble_quantile_m": est.quantile_clearance_m}


def _with_rule(rows: list[dict[str, Any]], cfg: Any, tail: str | None = None,
               inflation: float | None = None, shift: float | None = None,
               guard_rev: float | None = None, branches: bool = True, pairs: bool = True,
               contact_guard: bool = True) -> list[dict[str, Any]]:
    return [{**r, **redecide(r, cfg, tail, inflation, shift, guard_rev, branches, pairs,
                             contact_guard)} for r in rows]


def fit_recalibration(rows: list[dict[str, Any]], floor_m: float = 0.0,
                      shift: bool = True) -> tuple[float, float]:
    """EMOS-style recalibration of the Student-t tail (advisory/tail.py): the location shift
    delta >= 0 (in member standard deviations) and the spread factor lambda >= 1 that
    maximise the predictive log-likelihood of the truths (limited at ``floor_m``, as the
    members) over ``rows`` (a proper score, so not tuned to the alarm counts). Only the
    random members 1..N-1 count (member 0 is the mean wind). ``shift=False`` fits lambda
    alone (delta 0). Rows whose members have no spread are skipped.

    Returns
    -------
    tuple
        ``(delta, lambda)``; ``(0, 1)`` without usable rows.
    """
    from scipy.optimize import minimize
    from scipy.stats import t as student_t

    from blade_strike_ros.advisory.ensemble import antithetic_pairs
    from blade_strike_ros.advisory.tail import predictive_moments

    data = []
    for r in rows:
        m = np.maximum(np.asarray(r.get("member_clearances_m") or [], dtype=float)[1:], floor_m)
        if m.size < 2 or float(m.std(ddof=1)) <= 1e-9:
            continue
        pairs = antithetic_pairs(m.size, r.get("member_sampling", "independent"))
        if pairs == 0:
            sd = float(m.std(ddof=1))
            data.append((max(float(r["truth_min_clearance_m"]), floor_m), float(m.mean()), sd,
                         sd * math.sqrt(1.0 + 1.0 / m.size), m.size - 1))
            continue
        centre, sd, se_mean, dof_pairs = predictive_moments(m, pairs)
        data.append((max(float(r["truth_min_clearance_m"]), floor_m), centre, sd,
                     math.sqrt(sd * sd + se_mean * se_mean), dof_pairs))
    if not data:
        return 0.0, 1.0
    truth, mean, s, scale, dof = (np.array(c, dtype=float) for c in zip(*data))

    def nll(theta: np.ndarray) -> float:
        delta, lam = (float(theta[0]), float(theta[1])) if shift else (0.0, float(theta[0]))
        z = (truth - (mean - delta * s)) / (lam * scale)
        return -float(np.sum(student_t.logpdf(z, dof) - np.log(lam * scale)))

    if shift:
        res = minimize(nll, np.array([0.2, 1.2]), bounds=[(0.0, 3.0), (1.0, 5.0)],
                       method="L-BFGS-B")
        return float(res.x[0]), float(res.x[1])
    res = minimize(nll, np.array([1.2]), bounds=[(1.0, 5.0)], method="L-BFGS-B")
    return 0.0, float(res.x[0])


def _band(offset_kn: float) -> str:
    if offset_kn <= -10.0 + 1e-9:
        return ">= 10 kn below"
    if offset_kn < -2.5:
        return "5 kn below"
    if offset_kn <= 2.5:
        return "at the limit"
    return "5 kn above"


BANDS = (">= 10 kn below", "5 kn below", "at the limit", "5 kn above")
ADVISORS = (("ensemble", "advice", "ensemble"), ("mean-wind", "mean_wind_advice", "mean"),
            ("single-sample", "single_advice", "single"))


def _is_below(r: dict[str, Any]) -> bool:
    return bool(r["truth_min_clearance_m"] < r["criterion_m"])


def _score_lines(label: str, subset: list[dict[str, Any]]) -> list[str]:
    out = []
    for name, key, pkey in ADVISORS:
        sc = _score(subset, key)
        avail = (f"{sc['go_of_safe']}/{sc['truly_safe']} = {100 * sc['availability']:.0f} %"
                 if sc["truly_safe"] else "-")
        out.append(f"| {label} | {name} | {sc['cases']} | {sc['truly_below']} | "
                   f"**{sc['missed']}** | {sc['truly_safe']} | {sc['false']} | {avail} | "
                   f"{_brier(subset, pkey):.3f} |")
    return out


def _reliability_lines(rel: list[dict[str, Any]], label: str) -> list[str]:
    out = []
    for b in rel:
        lo, hi = b["bin"]
        if b["n"] == 0:
            out.append(f"| {label} | [{lo:.1f}, {hi:.1f}) | 0 | - | - | - | - |")
            continue
        ilo, ihi = b["interval"]
        out.append(f"| {label} | [{lo:.1f}, {hi:.1f}) | {b['n']} | {b['mean_p']:.3f} | "
                   f"{b['observed']:.3f} ({b['k']}/{b['n']}) | [{ilo:.3f}, {ihi:.3f}] | "
                   f"{'yes' if b['inside'] else '**no**'} |")
    return out


def _kind_bins(rows: list[dict[str, Any]], kind: str) -> int:
    """Probability bins of ``kind`` whose observed frequency is inside its 90 % interval."""
    return sum(b.get("inside", True) for b in _reliability([r for r in rows if r["kind"] == kind]))


def _goal_text(rows: list[dict[str, Any]]) -> str:
    """GO/CAUTION share at 15 % turbulence, >= 10 kn below the steady limit (the issue's goal)."""
    sel = [r for r in rows if r["intensity"] == 0.15 and _band(r["offset_kn"]) == BANDS[0]]
    if not sel:
        return "-"
    k = sum(r["advice"] in ("GO", "CAUTION") for r in sel)
    return f"{k}/{len(sel)} = {100 * k / len(sel):.0f} %"


def _rule_summary(rows: list[dict[str, Any]]) -> str:
    sc = _score(rows, "advice")
    rel = _reliability(rows)
    inside = sum(b.get("inside", True) for b in rel)
    avail = f"{100 * sc['availability']:.0f} %" if sc["truly_safe"] else "-"
    qs = [r for r in rows if r.get("ensemble_quantile_m") is not None]
    # truths limited at contact as the members (advisory/tail.py FLOOR_M)
    cover = (f"{100 * np.mean([max(r['truth_min_clearance_m'], 0.0) < r['ensemble_quantile_m'] for r in qs]):.0f} %"
             if qs else "-")
    return (f"{sc['missed']} | {sc['false']} | {avail} | {_brier(rows, 'ensemble'):.3f} | "
            f"{inside}/{len(rel)} | {cover}")


def _size_study_lines(shipped: list[dict[str, Any]], study: list[dict[str, Any]],
                      cfg: Any) -> list[str]:
    """The ensemble-size study: the same cases with more members (``--members``)."""
    if not study:
        return []
    n_study = max(r["members"] for r in study)
    d_fit, l_fit = fit_recalibration([r for r in study if r["seed"] % 2 == 1])

    def goal(rows: list[dict[str, Any]]) -> str:
        sel = [r for r in rows if r["intensity"] == 0.15 and _band(r["offset_kn"]) == BANDS[0]]
        if not sel:
            return "-"
        return f"{100 * sum(r['advice'] in ('GO', 'CAUTION') for r in sel) / len(sel):.0f} %"

    def contact_share(rows: list[dict[str, Any]]) -> str:
        sel = [r for r in rows if r["intensity"] == 0.15 and _band(r["offset_kn"]) == BANDS[0]]
        hit = [min(r["member_clearances_m"][1:] or [math.inf]) <= 0.0 for r in sel]
        return f"{100 * float(np.mean(hit)):.0f} %" if hit else "-"

    from blade_strike_ros.advisory.config import AdvisorConfig

    n_shipped = max(r["members"] for r in shipped)
    with_guard, no_guard = _with_rule(shipped, cfg), _with_rule(shipped, cfg, contact_guard=False)
    guarded, unguarded = _score(with_guard, "advice"), _score(no_guard, "advice")
    study_guard = _with_rule(study, cfg)
    study_free = _with_rule(study, cfg, contact_guard=False)
    shipped_period = AdvisorConfig().lookahead_period_s  # the node's (the skill runs with 120 s)
    out = ["## Ensemble size (a study; not the shipped advisor)", "",
           f"The same {len(study)} cases with {n_study} members (`--members {n_study}`, cache "
           f"`{STUDY_CACHE}`; the shipped advisor otherwise: {cfg.ensemble_member_sampling} "
           "members, droop-stop branches included): the same truths, only the members differ. "
           f"Fitted on its odd seeds, the recalibration is delta {d_fit:.2f}, lambda "
           f"{l_fit:.2f}. At 15 % turbulence >= 10 kn below the limit a member reaches contact "
           f"in {contact_share(study)} of the cases with {n_study} members and "
           f"{contact_share(shipped)} with {n_shipped}; one member at contact puts the contact "
           f"guard's floor (k + 1/2) / (N + 1) at {1.5 / (n_study + 1):.3f} ({n_study}) and "
           f"{1.5 / (n_shipped + 1):.3f} ({n_shipped}), above max_risk {cfg.max_risk:g} either "
           "way (a disengagement's branches count as runs: 1 of 1 + 4 (N - 1) runs gives "
           f"{1.5 / (2 + 4 * (n_shipped - 1)):.3f} with {n_shipped} members). The guard is kept: "
           f"without it the shipped members give {unguarded['missed']} missed alarm(s) against "
           f"{guarded['missed']} and GO/CAUTION in the goal band {_goal_text(no_guard)} against "
           f"{_goal_text(with_guard)} (the {n_study} members: {_score(study_free, 'advice')['missed']} "
           f"against {_score(study_guard, 'advice')['missed']}, {_goal_text(study_free)} against "
           f"{_goal_text(study_guard)}), since a member at contact pulls the Student-t down anyway. "
           "Look-ahead wall time (measured 13:29-13:31 UTC with throw-away runs of "
           "`run_ensemble` in one process, 2 threads, at load average 3.5-4.3 on this 2-core "
           "machine; numbers not regenerated here): 6 members 1.9-3.1 s for a run-up and "
           "4.0-4.2 s for a run-down with its branches, 8 members 2.6-3.1 s and 5.2 s (at load "
           "2.2-3.6: 6 members 0.9-1.6 s and 2.5-3.5 s, 8 members 2.1-2.7 s and 5.8-6.2 s). "
           "Members run two at a time (one per core), so 7 members cost what 8 do. The skill "
           "cases run synchronously (every member, no time budget); in the node a look-ahead "
           "that would not finish within `lookahead_period_s` is cut short and gives no GO, so "
           f"the shipped period ({shipped_period:g} s) is chosen to hold the shipped "
           "run-down under that load.",
           "",
           "| members | rule | missed alarms | false alarms | availability | Brier | "
           "calibrated bins | truths below the decision quantile | GO/CAUTION at 15 % TI, "
           ">= 10 kn below |", "|---|---|---|---|---|---|---|---|---|"]
    shipped_rows = _with_rule(shipped, cfg)
    out.append(f"| {max(r['members'] for r in shipped)} (shipped) | shipped | "
               f"{_rule_summary(shipped_rows)} | {goal(shipped_rows)} |")
    for label, lam, dlt in (("shipped (delta " f"{cfg.ensemble_location_shift:g})",
                             cfg.ensemble_spread_inflation, cfg.ensemble_location_shift),
                            (f"refitted (delta {d_fit:.2f}, lambda {l_fit:.2f})", l_fit, d_fit)):
        rows = _with_rule(study, cfg, "student-t", lam, dlt)
        out.append(f"| {n_study} | {label} | {_rule_summary(rows)} | {goal(rows)} |")
    return out + [""]


#: Earlier runs of the same cases, kept for the diagnosis of the members' optimism
#: (docs/skill.md, "What made the members optimistic"): (label, cache, location shift delta
#: it is scored with). Their rows are re-decided with the current tail, as the shipped ones.
HISTORY_RUNS = (
    ("session 6: one member draw shared by all cases (seed 1 in every case)",
     "docs/data/skill_s6_shared_seed.jsonl", 0.27),
    ("independent draws per case (`situation_seed`), members about the point estimates",
     "docs/data/skill_seed_only.jsonl", 0.27),
    ("same, delta 0", "docs/data/skill_seed_only.jsonl", 0.0),
    ("independent draws, members from the Gauss-Markov posterior "
     "(`ensemble_parameter_draws: posterior`, not shipped)",
     "docs/data/skill_posterior_members.jsonl", 0.0),
    ("session 7 shipped: independent draws, members about the point estimates with the "
     "bias-corrected T (6 members)", "docs/data/skill_s7_independent.jsonl", 0.21),
    ("session 7 size study: the same with 12 members (`--members 12`)",
     "docs/data/skill_cases_n12.jsonl", 0.21),
    ("session 8: 6 antithetic members (the size study, its own odd-seed delta)",
     "docs/data/skill_cases_n6.jsonl", 0.18),
    ("session 8: the shipped 8 antithetic members, another draw (`--ensemble-seed 1`: other "
     "members, same cases and truths)", "docs/data/skill_antithetic_seed1.jsonl", 0.11),
    ("session 9 (not shipped): members continuing from the present sample "
     "(`ensemble_member_start: present`) with Bartlett's exact standard error of the mean",
     "docs/data/skill_s9_present_seed0.jsonl", 0.11),
    ("session 9 (not shipped): the same, another draw (`--ensemble-seed 1`)",
     "docs/data/skill_s9_present_seed1.jsonl", 0.11),
)
#: The session-7 runs (6 independent members; 12 independent members) of the same cases.
S7_INDEPENDENT = "docs/data/skill_s7_independent.jsonl"
S7_N12 = "docs/data/skill_cases_n12.jsonl"
#: The session-6 ensemble-size study (12 members, the same shared seed).
SHARED_SEED_N12 = "docs/data/skill_s6_shared_seed_n12.jsonl"


def _load_rows(path: str | Path) -> list[dict[str, Any]]:
    """Every row of a stored cache, whatever its fingerprint (for the history table)."""
    p = Path(path)
    if not p.exists():
        return []
    rows = [json.loads(line) for line in p.read_text().splitlines() if line.strip()]
    return sorted(rows, key=lambda r: r["case"])


def member_mean_offset(rows_a: list[dict[str, Any]], rows_b: list[dict[str, Any]],
                       kind: str = "engage", floor_m: float = 0.0) -> tuple[float, float, int]:
    """Mean over the cases of ``(mean_a - mean_b) / sd_b`` of the random members' minimum
    clearances (limited at ``floor_m``) of two ensembles of the same cases, its standard
    error and the number of cases.

    Two ensembles drawn independently for every case from the same statistics give 0 within
    the standard error; an offset of many standard errors means the members of one of them
    share their sampling error across the cases (one draw, not one a case).
    """
    b_by = {r["case"]: r for r in rows_b}
    d = []
    for r in rows_a:
        o = b_by.get(r["case"])
        if o is None or r["kind"] != kind:
            continue
        a = np.maximum(np.asarray(r["member_clearances_m"][1:], dtype=float), floor_m)
        b = np.maximum(np.asarray(o["member_clearances_m"][1:], dtype=float), floor_m)
        if a.size < 2 or b.size < 2 or float(b.std(ddof=1)) <= 1e-9:
            continue
        d.append((float(a.mean()) - float(b.mean())) / float(b.std(ddof=1)))
    if len(d) < 2:
        return math.nan, math.nan, len(d)
    return float(np.mean(d)), float(np.std(d, ddof=1) / math.sqrt(len(d))), len(d)


def estimator_check(records: int = 300, span_s: float = HISTORY_S, time_scale_s: float = TIME_SCALE_S,
                    seed: int = 0) -> dict[str, float]:
    """The wind estimator and the members' parameter posterior against synthetic Gauss-Markov
    records of known mean (15 m/s), sigma (2 m/s) and time scale (exact recursion at the
    skill's 0.1-s sampling, ``span_s`` long): medians and 10/90 % points of the time scale
    from the raw and the bias-corrected lag-1 coefficient (:mod:`.statistics`), and how often
    the 90 % interval of the members' mean holds the true mean, with the posterior draws and
    with the normal about the point estimate (``sigma sqrt(2 T / S)``).
    """
    from scipy.signal import lfilter

    from blade_strike_ros.advisory.statistics import (
        _lag1,
        _time_scale,
        estimate_wind,
        fit_gauss_markov,
    )

    rng = np.random.default_rng(seed)
    n = round(span_s / WIND_DT_S) + 1
    a = math.exp(-WIND_DT_S / time_scale_s)
    raw, corrected, hit_post, hit_point = [], [], 0, 0
    for _ in range(records):
        xi = rng.standard_normal((3, n))
        xi[:, 1:] *= math.sqrt(1.0 - a * a)
        x = 15.0 + 2.0 * lfilter([1.0], [1.0, -a], xi, axis=1)
        fit = _lag1([x[0], x[1]])
        assert fit is not None
        raw.append(-WIND_DT_S / math.log(min(max(fit[0], 1e-6), 1.0 - 1e-12)))
        corrected.append(_time_scale([x[0], x[1]], WIND_DT_S))
        post = fit_gauss_markov(x[0], WIND_DT_S)
        assert post is not None
        m = post.draw(rng, 400)[0]
        lo, hi = np.quantile(m, [0.05, 0.95])
        hit_post += int(lo < 15.0 < hi)
        est = estimate_wind(WIND_DT_S * np.arange(n), x.T)
        hit_point += int(abs(est.mean_m_s[0] - 15.0) < 1.645 * est.mean_stderr_m_s[0])
    q = np.quantile
    return {"records": float(records), "span_s": span_s,
            "raw_median": float(np.median(raw)), "raw_q10": float(q(raw, 0.1)),
            "raw_q90": float(q(raw, 0.9)), "median": float(np.median(corrected)),
            "q10": float(q(corrected, 0.1)), "q90": float(q(corrected, 0.9)),
            "cover_posterior": hit_post / records, "cover_point": hit_point / records}


def _member_law_lines(cfg: Any) -> list[str]:
    """Session 9's diagnosis of the members' lower tail (:func:`member_laws`, stored in
    :data:`MEMBER_LAW_CACHE`) and what was tried on it (the stored variant runs).
    """
    fps = {fingerprint(member_model=m) for m in STUDY_MEMBER_MODELS}
    rows = [r for r in _load_rows(MEMBER_LAW_CACHE) if r.get("fingerprint") in fps]
    if not rows:
        return []
    m = len(rows[0]["E"])
    out = ["## Where the heavy lower tail comes from (session 9 diagnosis)", "",
           "Symptom (session 8): at 15 % turbulence >= 10 kn below the limit a member reached "
           "contact in 11-19 % of the cases while none of the 36 truths went below the "
           "criterion. The study (`member_laws`, `--member-laws 32`, cache `" + MEMBER_LAW_CACHE
           + "`): on those 36 cases, from the same model state at the rotor start and with the "
           f"same roll draws, {m} independent members under each wind law: **E** the advisor's "
           "members (the window's estimates, the shipped start), **T** the true statistics "
           "without the direction wander, **TW** the truth generator (true statistics and the "
           "3-deg wander of 20 s), **O** the truth's own conditional law (its gust and wander "
           "processes continued from their values at the rotor start; its first sample is the "
           "truth's, to rounding). Means over the cases of the members limited at contact:", "",
           "| kind | law | cases | mean [m] | sd [m] | 10 % quantile [m] | members at contact | "
           "members below the criterion | truths below the criterion |",
           "|---|---|---|---|---|---|---|---|---|"]
    for kind in KINDS:
        for law in MEMBER_LAWS:
            sm = member_law_summary(rows, law, kind)
            if sm:
                out.append(f"| {kind}s | {law} | {sm['cases']:.0f} | {sm['mean']:.3f} | {sm['sd']:.3f} | "
                           f"{sm['q10']:.3f} | {100 * sm['contact']:.1f} % | {100 * sm['below']:.1f} % | "
                           f"{100 * sm['truth_below']:.0f} % |")
    heavy = [r for r in rows if np.mean(np.asarray(r["E"]) <= 0.0) >= 0.1]
    rest = [r for r in rows if np.mean(np.asarray(r["E"]) <= 0.0) < 0.1]
    t_heavy = ", ".join(f"{r['est_T']:.1f}" for r in sorted(heavy, key=lambda r: r["est_T"]))
    z = np.array([(e - t) / s for r in rows for e, t, s in
                  zip(r["est_mean"][:2], r["true_mean"][:2], r["est_mean_se"][:2]) if s > 0])
    out += ["", f"{len(heavy)} cases have >= 10 % of their E members at contact; their estimated "
            f"time scales: {t_heavy} s (true 2 s; the other {len(rest)} cases' median "
            f"{np.median([r['est_T'] for r in rest]):.2f} s). Over the 36 cases the window mean's "
            "error in its own standard errors (horizontal axes) has a standard deviation of "
            f"{z.std():.2f} (1 = honest). The 20-s window's T estimate has a long upper tail (the "
            "lag-1 coefficient of a short record is noisy, and T = -dt / ln(phi) grows without "
            "bound as phi nears 1), and a long T_hat widens the members three ways at once: the "
            "finite-record correction of sigma (down to its floor of 0.25 of the variance, "
            "sigma x 2), the standard error of the mean `sigma sqrt(2 T / S)` (1.66 sigma at "
            "T_hat 27.6 s, above sigma itself; Bartlett's exact form never exceeds sigma: "
            "`advisory.statistics.mean_variance_ratio`) and the members' gust length. So (b) of "
            "the session-9 brief holds: the window's estimates, not the turbulence model, make "
            "the tail heavy where they are far off. (a) does not: the truth generator's direction "
            "wander (TW against T) changes the engagements little and makes the disengagements' "
            "members *more* pessimistic, so the members' lack of a wander is not what makes them "
            "heavy (if anything it would make them optimistic; the missed-alarm count stays the "
            "check of that). The truth's own conditional law "
            "(O) is tighter than T: the gust blowing at the rotor start tells something about "
            "the next seconds, which a stationary start forgets.", "",
            "**Tried on the 216 cases (session 9, not shipped).** Members continuing from the "
            "newest wind sample (`ensemble_member_start: present`, the exact conditional law of "
            "the Markov process; test "
            "`test_members_continue_from_the_present_sample_with_the_conditional_gauss_markov_law`) "
            "together with Bartlett's exact standard error of the window mean, two draws (rows "
            "'session 9' of the history table below, all cases):", "",
            "| run | missed alarms | false alarms | availability | Brier | calibrated bins | truths "
            "below the decision quantile | GO/CAUTION at 15 % TI, >= 10 kn below |",
            "|---|---|---|---|---|---|---|---|"]
    for label, path in (("shipped (stationary start), seed 0", "docs/data/skill_cases.jsonl"),
                        ("shipped, seed 1 (session 8)", "docs/data/skill_antithetic_seed1.jsonl"),
                        ("present start + Bartlett, seed 0", "docs/data/skill_s9_present_seed0.jsonl"),
                        ("present start + Bartlett, seed 1", "docs/data/skill_s9_present_seed1.jsonl")):
        data = _load_rows(path)
        if data:
            dec = _with_rule(data, cfg, shift=0.11)
            out.append(f"| {label} | {_rule_summary(dec)} | {_goal_text(dec)} |")
    out += ["", "The goal band does not move (the same 67 and 72 % on the two draws), the Brier "
            "score moves within the draw-to-draw spread, and one draw loses a calibration bin, "
            "so it is not shipped. Also tried and dropped (throw-away runs this session, numbers "
            "not regenerated here): a log-normal prior of the time scale about the ship file's "
            "2 s (geometric sd 2, precision-weighted with the window's estimate in ln T): it cut "
            "the T tail (20-s records of T = 2 s: 10-90 % 1.5-3.5 s instead of 1.4-4.5 s), but "
            "the seed-0 run had 2 missed alarms (an engagement 5 kn below the limit, truth 0.19 m "
            "under members 0.33-0.64 m; a run-down whose truth's stops failed to extend while "
            "every run extended) and 27/36 in the goal band; without the prior both cases are "
            "NO-GO. Being centred on the truth generator's own time scale, it narrowed the "
            "members where the window rightly said the time scale was uncertain. The goal-band "
            "count itself moves by about +-3 of 36 from draw to draw (a variant with a near-flat "
            "prior gave 30/36 on the band, the final one 24/36), so no change of this size "
            "can be judged on one draw.", ""]
    return out


#: History-length studies (``--history-s S --goal-band``, own caches), shown when stored.
HISTORY_STUDIES = ((60.0, "docs/data/skill_history60_band.jsonl"),)
#: History-length studies of all 216 cases (``--history-s S``, own caches; session 11, reduced
#: look-ahead members), shown when complete: their missed alarms cover every case.
HISTORY_FULL_STUDIES = ((60.0, "docs/data/skill_history60.jsonl"),)


def _stored_history_runs() -> list[tuple[float, str, list[dict[str, Any]]]]:
    """The stored history studies with their rows (a full study: all its cases; a band study: 36)."""
    out = []
    for hist, path in HISTORY_FULL_STUDIES + HISTORY_STUDIES:
        fps = _study_fingerprints(history_s=hist)
        data = [r for r in _load_rows(path) if r.get("fingerprint") in fps.get(r["kind"], set())]
        every = len(KINDS) * len(DIRECTIONS_DEG) * len(OFFSETS_KN) * len(INTENSITIES) * len(ROLLS)
        if len(data) in (36, every):
            out.append((hist, path, data))
    return out


def _history_length_lines(rows: list[dict[str, Any]], cfg: Any) -> list[str]:
    """The goal band with more history before the rotor start (the stored studies)."""
    studies = [(h, p, [r for r in d if goal_band_row(r)]) for h, p, d in _stored_history_runs()]
    if not studies:
        return []
    out = ["## History before the rotor start (a study; the goal band only)", "",
           "The same 36 goal-band cases (15 % turbulence, >= 10 kn below the steady limit) with "
           "more inputs before the rotor start (`--history-s S --goal-band`, shipped advisor; "
           f"re-decided at `max_risk` = `decision_quantile` {cfg.max_risk:g}, the level of the study; "
           "`statistics_window_s` 120 s): the longer history changes the wind draws, so the "
           "truths are other draws of the same statistics, not the same truths.", "",
           "| history | cache | GO/CAUTION engagements | GO/CAUTION disengagements | all | truths below "
           "the criterion | missed alarms |", "|---|---|---|---|---|---|---|"]
    for hist, path, data in [(HISTORY_S, "docs/data/skill_cases.jsonl",
                              [r for r in rows if abs(r["intensity"] - 0.15) < 1e-9 and r["offset_kn"] <= -10]),
                             *studies]:
        dec = _with_rule(data, cfg)
        go = [r for r in dec if r["advice"] in ("GO", "CAUTION")]
        n_eng = sum(r["kind"] == "engage" for r in dec)
        out.append(f"| {hist:g} s | `{path}` | {sum(r['kind'] == 'engage' for r in go)}/{n_eng} | "
                   f"{sum(r['kind'] == 'disengage' for r in go)}/{len(dec) - n_eng} | "
                   f"{len(go)}/{len(dec)} = {100 * len(go) / max(len(dec), 1):.0f} % | "
                   f"{sum(_is_below(r) for r in dec)} | {sum(_is_below(r) for r in go)} |")
    out += ["", "With a longer record the window's estimates (the mean's standard error, sigma "
            "and above all the time scale) tighten, and the members' lower tail with them. One "
            "draw of each, and the goal-band count moves by about +-3 of 36 from draw to draw "
            "(the diagnosis above), so this says the direction, not the size: the availability "
            "is bought with history, which no members' model can replace. Whether a full window "
            "(120 s) reaches 90 % is not measured. The skill score itself keeps the worst case, "
            "a verdict at `min_history_s` (20 s) of inputs.", ""]
    return out


#: Risk levels of the withholding study (``max_risk`` = ``decision_quantile``, re-decided from the
#: stored members; the shipped level first).
RISK_LEVELS = (0.1, 0.125, 0.15, 0.2)


#: Risk levels of the trade-off study downward (session 11; ``max_risk`` = ``decision_quantile``,
#: re-decided from the stored members; first the level shipped until session 11).
RISK_LEVELS_DOWN = (0.1, 0.07, 0.05, 0.04, 0.03)
#: The risk level (``max_risk`` = ``decision_quantile``) at which sessions 6-11 judged their studies
#: (shipped until session 11): the report's sections on those studies re-decide at it, so that
#: their text stays true; the scores, the goal summary and the risk-level tables use the shipped one.
STUDY_RISK_LEVEL = 0.1
#: Other member draws of the shipped advisor on the same 216 cases and truths
#: (``--ensemble-seed S``, own caches): ``(seed, cache)``, shown when complete.
DRAW_STUDIES = ((1, "docs/data/skill_s11_seed1.jsonl"),)


def risk_trade_off(rows: list[dict[str, Any]], cfg: Any,
                   levels: tuple[float, ...] = RISK_LEVELS_DOWN) -> list[dict[str, Any]]:
    """The stored cases re-decided (:func:`redecide`) at each risk level, ``max_risk`` =
    ``decision_quantile`` = level (the two ensemble tests stay one: the Student-t's
    P(below criterion) exceeds the level exactly when its level-quantile is below the
    criterion), every other setting of ``cfg`` kept.

    Returns
    -------
    list of dict
        Per level: ``level``, ``missed`` and ``false`` alarms (:func:`_score`), ``go_of_safe`` of
        ``truly_safe`` (availability), ``band_go`` of ``band`` (GO or CAUTION in the goal band,
        :func:`goal_band_row`), ``brier`` (of the ensemble P, which the level does not change),
        ``missed_cases`` (name, advice, P, truth) and ``expected_missed``: the advisor's own P summed over
        the cases it advises GO or CAUTION, the missed alarms it expects per run if P is calibrated.
    """
    out = []
    for level in levels:
        if not 0.0 <= level <= 0.5:
            raise ValueError(f"risk_trade_off: level {level!r}, expected [0, 0.5] (max_risk and decision_quantile)")
        dec = _with_rule(rows, cfg.with_values({"max_risk": level, "decision_quantile": level}))
        sc = _score(dec, "advice")
        band = [r for r in dec if goal_band_row(r)]
        missed = [(r["case"], r["advice"], _probability(r, "ensemble"), r["truth_min_clearance_m"])
                  for r in dec if r["case"] in sc["missed_cases"]]
        out.append({"level": level, "missed": sc["missed"], "false": sc["false"],
                    "go_of_safe": sc["go_of_safe"], "truly_safe": sc["truly_safe"],
                    "band_go": sum(r["advice"] in ("GO", "CAUTION") for r in band), "band": len(band),
                    "brier": _brier(dec, "ensemble"), "missed_cases": missed,
                    "expected_missed": float(sum(_probability(r, "ensemble") for r in dec
                                                 if r["advice"] in ("GO", "CAUTION")))})
    return out


def _stored_draws(rows: list[dict[str, Any]]) -> list[tuple[str, str, list[dict[str, Any]]]]:
    """The shipped run and the complete stored draws of :data:`DRAW_STUDIES` (label, cache, rows)."""
    draws = [(f"{_config().ensemble_seed} (shipped)", "docs/data/skill_cases.jsonl", rows)]
    for seed, path in DRAW_STUDIES:
        if not Path(path).exists():
            continue
        data = list(_load_cache(Path(path), _fingerprints(None, seed)).values())
        if len(data) == len(rows):
            draws.append((str(seed), path, sorted(data, key=lambda r: r["case"])))
    return draws


def _risk_trade_off_lines(rows: list[dict[str, Any]], cfg: Any) -> list[str]:
    """The miss / availability trade-off of lower risk levels on every stored draw."""
    draws = _stored_draws(rows)
    out = ["## Risk level downward: missed alarms against availability (session 11)", "",
           "The same cases re-decided from the stored members (`risk_trade_off`, no new model runs) with "
           f"`max_risk` = `decision_quantile` lowered from {RISK_LEVELS_DOWN[0]:g} (shipped until session 11), on "
           "every stored member draw of the shipped advisor (`--ensemble-seed S`: other members, the same cases and truths):", "",
           "| draw (`ensemble_seed`) | cache | risk level | missed alarms | false alarms | GO/CAUTION in the "
           "goal band | availability (safe advised GO) | Brier | expected missed alarms (sum of P advised GO/CAUTION) "
           "| missed cases (advice, P, truth) |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    table = {}
    for label, path, data in draws:
        table[label] = risk_trade_off(data, cfg)
        for t in table[label]:
            cases = "; ".join(f"`{c}` ({a}, {p:.3f}, {x:.3f} m)" for c, a, p, x in t["missed_cases"]) or "-"
            out.append(f"| {label} | `{path}` | {t['level']:g}{' (shipped)' if t['level'] == cfg.max_risk else ''} "
                       f"| **{t['missed']}** | {t['false']} | {t['band_go']}/{t['band']} = "
                       f"{100 * t['band_go'] / max(t['band'], 1):.0f} % | {t['go_of_safe']}/{t['truly_safe']} = "
                       f"{100 * t['go_of_safe'] / max(t['truly_safe'], 1):.0f} % | {t['brier']:.3f} | "
                       f"{t['expected_missed']:.2f} | {cases} |")
    clean = [lv for lv in RISK_LEVELS_DOWN
             if all(next(t for t in ts if t["level"] == lv)["missed"] == 0 for ts in table.values())]
    verdict = (f"Levels with 0 missed alarms on all {len(draws)} draws: "
               + ", ".join(f"{lv:g}" for lv in clean) if clean else
               f"No level of {', '.join(f'{lv:g}' for lv in RISK_LEVELS_DOWN)} has 0 missed alarms on all "
               f"{len(draws)} draws")
    top = RISK_LEVELS_DOWN[0]
    expected = "; ".join(
        f"draw {label}: " + ", ".join(f"{t['expected_missed']:.2f} at {t['level']:g} ({t['missed']} observed)"
                                      for t in ts if t["level"] in (top, *(clean[:1] or [cfg.max_risk])))
        for label, ts in table.items())
    mean_top = float(np.mean([ts[0]["expected_missed"] for ts in table.values()]))
    out += ["", verdict + ". A lower level only turns GO into CAUTION and CAUTION into NO-GO (P and the "
            "members are the same, so the Brier score is too); each missed case leaves when the level drops "
            "below its P. The advisor's own P summed over the cases it advises GO or CAUTION is the number of "
            "missed alarms it expects per run if P is calibrated (the reliability bins above): " + expected
            + f". At a risk level of {top:g} about {mean_top:.1f} missed alarms in {len(rows)} cases are the "
            "rule working as stated, not a fault; 0 missed alarms as a goal asks for a level whose expected "
            "count is well below 1, and even then a run without any miss is likely, not certain (about exp(-expected)).",
            ""]
    if clean and cfg.max_risk == max(clean):
        b0 = {t["level"]: t for t in table[draws[0][0]]}
        out += [f"Shipped since session 11: {cfg.max_risk:g}, the highest level with 0 missed alarms on every stored "
                f"draw (the rule was set before the second draw was run: a default change only for a level with 0 "
                f"missed alarms on both). The draws share the same {len(rows)} cases and truths (only the members "
                f"differ): they test the members' sampling, not independent weather. `max_risk` is a policy "
                f"parameter (the risk an operator accepts), not a model fix: the level trades availability for "
                f"misses, GO/CAUTION in the goal band {100 * b0[top]['band_go'] / max(b0[top]['band'], 1):.0f} -> "
                f"{100 * b0[cfg.max_risk]['band_go'] / max(b0[cfg.max_risk]['band'], 1):.0f} % on draw {draws[0][0]} "
                f"(goal 90 %), expected missed alarms {b0[top]['expected_missed']:.1f} -> "
                f"{b0[cfg.max_risk]['expected_missed']:.1f} a run; a miss-free draw is a sample, not a bound. "
                f"The sections on the "
                f"earlier studies (the session-9 diagnosis, the history study, 'What made the members optimistic', "
                f"the ensemble size) re-decide at {STUDY_RISK_LEVEL:g}, the level they were judged at, so that "
                f"their text stays true.", ""]
    return out


def withheld_reasons(rows: list[dict[str, Any]]) -> dict[str, int]:
    """Why the goal band's cases were not advised GO or CAUTION: the rule that decided each.

    ``P > max_risk`` (the Student-t tail; with ``decision_quantile`` = ``max_risk`` it is the same
    test as the quantile below the criterion), ``quantile < criterion`` (P within max_risk),
    ``history`` (a STALE for too little history or a cut ensemble), or ``other``.
    """
    out = {"P > max_risk": 0, "quantile < criterion": 0, "history": 0, "other": 0}
    for r in rows:
        if r["advice"] in ("GO", "CAUTION"):
            continue
        reason = str(r.get("advice_reason", ""))
        if r["advice"] == "NO-GO" and "max_risk" in reason:
            out["P > max_risk"] += 1
        elif r["advice"] == "NO-GO":
            out["quantile < criterion"] += 1
        elif "history" in reason or "statistics" in reason or "members within" in reason:
            out["history"] += 1
        else:
            out["other"] += 1
    return out


def _withholding_lines(rows: list[dict[str, Any]], cfg: Any) -> list[str]:
    """What withholds the advice in the goal band, and what the stored members say would raise it."""
    band = [r for r in _with_rule(rows, cfg) if goal_band_row(r)]
    if not band:
        return []
    why = withheld_reasons(band)
    members = [r for r in band if r["advice"] not in ("GO", "CAUTION") and r.get("member_clearances_m")]
    far = sum(1 for r in members if min(r["member_clearances_m"][1:] or [math.inf]) < r["criterion_m"])
    contact = sum(1 for r in members if min(r["member_clearances_m"][1:] or [math.inf]) <= 0.0
                  or any(x <= 0.0 for b in (r.get("member_branch_clearances_m") or []) for x in b))
    out = ["## What withholds the advice in the goal band (session 11)", "",
           f"Of the {len(band)} goal-band cases (15 % turbulence, >= 10 kn below the steady limit; "
           f"truly at or above the criterion: {sum(not _is_below(r) for r in band)}), "
           f"{sum(r['advice'] in ('GO', 'CAUTION') for r in band)} are advised GO or CAUTION; the others by "
           "rule: " + ", ".join(f"{k} {v}" for k, v in why.items()) + ". With the shipped `decision_quantile` "
           f"= `max_risk` ({cfg.max_risk:g}) the two ensemble tests are one (the Student-t's P(below criterion) "
           f"exceeds {cfg.max_risk:g} exactly when its {100 * cfg.decision_quantile:g} % quantile is below the "
           "criterion), so raising `max_risk` alone frees nothing. "
           f"In {far} of the {len(members)} withheld cases some random member is below the criterion, in "
           f"{contact} a member or branch run reaches contact: one far member of 7 widens the Student-t and "
           "lifts the contact guard ((k + 1/2) / (N + 1) = 0.167 for one member at contact). Not the history "
           "rule (the verdict is read after `min_history_s`), not the ensemble size (6 members in the size "
           "study and session 7's 12 members do not raise it), but the spread of the members drawn from "
           "a 20-s window's estimates (the session-9 diagnosis above). Re-decided from the stored members, "
           "the risk level against the history:", "",
           "| history | risk level (`max_risk` = `decision_quantile`) | missed alarms (all cases of the run) "
           "| GO/CAUTION in the goal band | safe cases advised GO |", "|---|---|---|---|---|"]
    runs = [(HISTORY_S, rows)] + [(h, d) for h, _, d in _stored_history_runs()]
    for hist, data in runs:
        for level in sorted({cfg.max_risk, *RISK_LEVELS}):
            dec = _with_rule(data, cfg.with_values({"max_risk": level, "decision_quantile": level}))
            b = [r for r in dec if goal_band_row(r)]
            safe = [r for r in dec if r["truth_min_clearance_m"] >= r["criterion_m"] + r["margin_m"]]
            missed = sum(1 for r in dec if r["advice"] in ("GO", "CAUTION") and _is_below(r))
            avail = sum(r["advice"] in ("GO", "CAUTION") for r in b)
            out.append(f"| {hist:g} s{' (goal band only)' if len(data) == 36 else ''} | {level:g}"
                       f"{' (shipped)' if level == cfg.max_risk else ''} | {missed} of {len(dec)} | {avail}/{len(b)} = "
                       f"{100 * avail / max(len(b), 1):.0f} % | {sum(r['advice'] == 'GO' for r in safe)}/{len(safe)} |")
    longer = []
    for hist, data in runs[1:]:
        if len(data) == 36:
            continue
        missed_rows = [r for r in _with_rule(data, cfg) if r["advice"] in ("GO", "CAUTION") and _is_below(r)]
        longer.append(f"with {hist:g} s of history on all {len(data)} cases the shipped rule misses "
                      f"{len(missed_rows)}" + (" (" + "; ".join(
                          f"`{r['case']}`: {r['advice']}, P {r['probability_below']:.3f}, truth "
                          f"{r['truth_min_clearance_m']:.2f} m, members {min(r['member_clearances_m']):.2f}.."
                          f"{max(r['member_clearances_m']):.2f} m" for r in missed_rows) + ")" if missed_rows else ""))
    history_text = ("; ".join(longer) + ": the members of a longer record are tighter, and a rare outcome (a droop "
                    "stop that fails to extend, a truth far below every member) then falls outside all of them, so "
                    "more history is not a free lever either" if longer else
                    "the history keeps the risk level, but a run of the goal band only does not check the missed "
                    "alarms of the other 180 cases")
    out += ["", "One draw each (the goal-band count moves by about +-3 of 36 from draw to draw), so nothing here "
            "changes a default: a higher risk level is a policy, not a fix (it accepts more cases that go below "
            f"the criterion); {history_text}. Raising availability without any missed alarm needs sharper "
            "statistics from the same 20 s (the estimates' spread, above all the time scale's) together with "
            "a way to sample the rare branches, not a looser rule.", ""]
    return out


def goal_band_row(r: dict[str, Any]) -> bool:
    """:func:`goal_band` of a stored row."""
    return abs(float(r["intensity"]) - 0.15) < 1e-9 and float(r["offset_kn"]) <= -10.0


def _history_lines(rows: list[dict[str, Any]], cfg: Any) -> list[str]:
    """The diagnosis: what made the members optimistic, from the stored earlier runs."""
    old = _load_rows(HISTORY_RUNS[0][1])
    old12 = _load_rows(SHARED_SEED_N12)
    if not old:
        return []
    off, off_se, off_n = member_mean_offset(old, old12)
    chk = estimator_check()
    out = ["## What made the members optimistic (diagnosis)", "",
           "**One member draw shared by every case.** The advisor seeded look-ahead i with "
           "`ensemble_seed + i`, and every skill case reads its verdict on the same look-ahead "
           "(the first full ensemble at the rotor start), so all cases drew the *same* member "
           "noise (unit gust histories, standard normals of the mean and sigma draws, roll "
           "phases): the cases' ensemble errors were one draw, not one a case, and every "
           "conclusion about the members' bias (and the location shift fitted on it) was about "
           "that one draw. Measured on the stored session-6 runs (`" + HISTORY_RUNS[0][1]
           + "`, 6 members, and `" + SHARED_SEED_N12 + "`, 12 members, same seed scheme): "
           f"over {off_n} engagements the 6-member ensemble's random-member mean sits "
           f"{off:+.2f} +- {off_se:.2f} (standard error) standard deviations of the 12-member "
           "ensemble above that of the same case; two ensembles drawn independently for each "
           "case would differ by 0 within that error (`member_mean_offset`). Now the seed "
           "also mixes the estimated statistics (`advisory.ensemble.situation_seed`): "
           "independent draws from situation to situation, the same members for the same "
           "inputs (a replayed log).", "",
           "**The time scale was skewed low, and with it the spread of the members' mean.** "
           "Each random member draws its mean about the window mean with the standard error "
           "`sigma sqrt(2 T / S)`; T was the 1/e lag of the autocorrelation (median 1.7 s, "
           "10-90 % 1.0-4.7 s for T = 2 s and a 20-s window; its 90 % interval of the mean "
           "held the true mean in 84 % of such records: measured this session with the "
           "removed estimator). Now T comes from the pooled lag-1 coefficient corrected for "
           "its small-sample bias with the mean unknown (Kendall 1954; Marriott and Pope "
           "1954). Check against "
           f"{chk['records']:.0f} synthetic Gauss-Markov records of {chk['span_s']:g} s, "
           f"T = {TIME_SCALE_S:g} s (`estimator_check`): the uncorrected lag-1 time scale has "
           f"median {chk['raw_median']:.2f} s (10-90 % {chk['raw_q10']:.2f}-"
           f"{chk['raw_q90']:.2f} s), the corrected one (published as "
           f"`turbulence_time_scale_s`) {chk['median']:.2f} s ({chk['q10']:.2f}-"
           f"{chk['q90']:.2f} s); the members' 90 % interval of the mean now holds the true "
           f"mean in {100 * chk['cover_point']:.0f} % of the records (tests: "
           "`test_lag1_bias_correction_and_time_scale_against_known_statistics`, "
           "`test_member_winds_follow_the_estimated_statistics`).", "",
           "**Not shipped: members drawn from the whole posterior.** With "
           "`ensemble_parameter_draws: posterior` each member draws its mean, sigma and time "
           "scale per axis from the window's Gauss-Markov posterior "
           "(`advisory.statistics.GaussMarkovPosterior`: AR(1) regression on the 0.1-s grid, "
           "flat prior, Zellner 1971; phi about the bias-corrected estimate; the mean given phi "
           "and sigma with Bartlett's variance of a correlated mean), a predictive "
           "distribution that integrates all three parameters' uncertainty. Its 90 % "
           f"interval of the mean holds the true mean in {100 * chk['cover_posterior']:.0f} % "
           "of the records (test `test_gauss_markov_posterior_covers_the_true_parameters`), "
           "but the predictive is heavy-tailed (a member that draws a long T draws a far "
           "mean), and 5 random members cannot carry that tail: one far member inflates the "
           "Student-t spread of 5 and forbids GO, so it costs availability and over-forecasts "
           "the mid-range bins (row below). It may pay with more members.", "",
           "The same 216 cases (same truths) through each step, re-decided with the current "
           "tail:", "",
           "| run | delta | half | missed alarms | false alarms | availability | Brier | "
           "calibrated bins | truths below the decision quantile | GO/CAUTION at 15 % TI, "
           ">= 10 kn below |", "|---|---|---|---|---|---|---|---|---|---|"]
    runs = [(label, _load_rows(path), dlt) for label, path, dlt in HISTORY_RUNS]
    n_now = max((r["members"] for r in rows), default=0)
    runs.append((f"now (shipped): {n_now} members, `ensemble_member_sampling: "
                 f"{cfg.ensemble_member_sampling}`, `ensemble_member_start: "
                 f"{cfg.ensemble_member_start}` (as in session 8)",
                 rows, cfg.ensemble_location_shift))
    for label, data, dlt in runs:
        if not data:
            continue
        for half, subset in (("odd seeds", [r for r in data if r["seed"] % 2 == 1]),
                             ("even seeds", [r for r in data if r["seed"] % 2 == 0]),
                             ("all", data)):
            dec = _with_rule(subset, cfg, shift=dlt)
            out.append(f"| {label} | {dlt:g} | {half} | {_rule_summary(dec)} | {_goal_text(dec)} |")
    return out + [""]


def write_report(rows: list[dict[str, Any]], out: Path, wall_s: float, limits: dict[float, float],
                 workers: int, rundown_limits: dict[float, float] | None = None,
                 study_rows: list[dict[str, Any]] | None = None) -> dict[str, Any]:
    """Write ``docs/skill.md``: every case re-decided with the shipped decision settings
    (:func:`redecide`); ``study_rows`` (the same cases with another ensemble size) add the
    ensemble-size section; returns the headline numbers.
    """
    cfg = _config()
    recorded = sorted(rows, key=lambda r: r["case"])
    rows = _with_rule(recorded, cfg)
    eng = [r for r in rows if r["kind"] == "engage"]
    dis = [r for r in rows if r["kind"] == "disengage"]
    crit, margin = rows[0]["criterion_m"], rows[0]["margin_m"]
    scores = {name: _score(rows, key) for name, key, _ in ADVISORS}
    briers = {name: _brier(rows, pkey) for name, _, pkey in ADVISORS}
    rel = _reliability(rows)
    members = max((r["members"] for r in rows), default=0)
    rd = rundown_limits or limits
    lines = ["# Advisor skill score (`make skill`)", "",
             "Generated by `python -m blade_strike_ros.validation.skill` (issue 11, point 6); "
             "do not edit by hand.", "",
             f"{len(rows)} synthetic cases: {len(KINDS)} kinds (engagement from rotor stopped, "
             f"disengagement from rotor at speed) x {len(DIRECTIONS_DEG)} directions "
             f"({', '.join(f'{d:g}' for d in DIRECTIONS_DEG)} deg) x {len(OFFSETS_KN)} speeds "
             f"({', '.join(f'{o:+g}' for o in OFFSETS_KN)} kn from the steady limit of the "
             f"direction and kind) x {len(INTENSITIES)} turbulence intensities "
             f"({', '.join(f'{i:g}' for i in INTENSITIES)}) x {len(ROLLS)} roll cases "
             f"({', '.join(f'{a:g} deg / {p:g} s' for a, p in ROLLS)}); baseline deck and "
             f"rotor, shipped advisor parameters (ensemble of {members} members, "
             f"`lookahead_member_model: {cfg.lookahead_member_model}`: members ran "
             f"{' / '.join(sorted({str(r.get('member_model') or 'full') for r in rows}))}, the truths "
             "the full model; "
             f"`{cfg.ensemble_member_sampling}` draws starting from the "
             f"`{cfg.ensemble_member_start}` wind, "
             f"tail `{cfg.ensemble_tail}`, location shift {cfg.ensemble_location_shift:g}, "
             f"spread inflation {cfg.ensemble_spread_inflation:g}, "
             f"max_risk {cfg.max_risk:g}, decision quantile {cfg.decision_quantile:g}, "
             f"min_history_s {cfg.min_history_s:g}, droop-stop branches "
             f"{cfg.droop_extension_branches} from {cfg.droop_extension_branch_lead_s:g} s "
             "before Omega_DS). Wind: Gauss-Markov per axis, time scale "
             f"{TIME_SCALE_S:g} s, sigma_z = {VERTICAL_RATIO:g} sigma_h, {WANDER_DEG:g} deg "
             "direction wander (model/turbulence.py). Advice at the rotor start after 20 s of "
             "inputs; truth = the model from the same state through the very wind that follows "
             f"(and the true roll). Criterion {crit:.4f} m, margin {margin:.4f} m.", "",
             "Steady-wind limits (wind speed where the steady-wind minimum clearance crosses "
             "the criterion): engagements from `config/envelopes/baseline.csv` ("
             + ", ".join(f"{d:g} deg: {limits[d]:.1f} kn" for d in DIRECTIONS_DEG)
             + "); disengagements from the run-down itself, by bisection on the advisor's "
             "model (steady wind, no roll, from the steady state at speed; "
             "`rundown_limits_kn`, ~15 runs of 0.4 s a direction: "
             + ", ".join(f"{d:g} deg: {rd[d]:.1f} kn" for d in DIRECTIONS_DEG)
             + "). The run-down limit is lower: the droop stops extend as the rotor slows, and "
             "a blade flapped below the stop angle then keeps its stop from extending (paper, "
             "stop rule 2), so it flaps down unchecked.", "",
             "The advice below is the shipped decision (`advisory/tail.py`, "
             "`decide_advisory`) applied to each case's stored member clearances "
             "(`redecide`): the same functions the advisor runs on the same members, so a "
             "change of max_risk, the quantile or the tail estimator is re-scored without "
             "rerunning the members.", ""]
    fails = [r for r in dis if r["truth_min_clearance_m"] < -1.0]
    lines += ["## Droop stop failed to extend (disengagements)", "",
              f"In {len(fails)} of {len(dis)} disengagement truths the tip ends more than 1 m "
              f"below contact (lowest {min((r['truth_min_clearance_m'] for r in dis), default=0.0):.1f} m): "
              "the droop stops never extended (paper, stop rule 2: not before the blade flaps "
              "above the stop angle; conclusion 5: \"the droop stop could fail to extend, "
              "which would cause the blade to flap to the ground\"). The linear model has no "
              "ground or fuselage contact, so the depth means nothing, but the event is the "
              "paper's strike mechanism: these truths are judged below the criterion (a "
              "strike), and every clearance (members and truths) is limited at contact (0 m) "
              "where the tail is estimated.", ""]
    lines += _branch_lines(dis, cfg)
    lines += ["## Missed alarms, false alarms, availability", "",
              "| cases | advisor | cases | truly below criterion | missed alarms | truly safe | "
              "false alarms | availability (safe advised GO) | Brier score |",
              "|---|---|---|---|---|---|---|---|---|"]
    for label, subset in (("all", rows), ("engagements", eng), ("disengagements", dis)):
        if subset:
            lines += _score_lines(label, subset)
    lines += ["", "Missed alarm: GO or CAUTION, then below the criterion. False alarm: NO-GO "
              "while the truth stays above criterion + margin. Brier score of P(below "
              "criterion): the ensemble's estimate; the single-sample and mean-wind "
              "look-aheads are deterministic (P = 1 below the criterion, else 0).", ""]
    if scores["ensemble"]["missed_cases"]:
        detail = []
        for r in rows:
            if r["case"] in scores["ensemble"]["missed_cases"]:
                m = np.asarray(r.get("member_clearances_m") or [math.nan])
                p = r.get("probability_below")
                detail.append(f"`{r['case']}` ({r['advice']}, P "
                              f"{math.nan if p is None else p:.3f}, truth "
                              f"{r['truth_min_clearance_m']:.2f} m, members "
                              f"{m.min():.2f}..{m.max():.2f} m)")
        lines += ["Ensemble missed alarms: " + "; ".join(detail) + ".", ""]
        knife = [r for r in rows if r["case"] in scores["ensemble"]["missed_cases"]
                 and r["truth_min_clearance_m"] < -1.0
                 and min(r.get("member_clearances_m") or [math.nan]) > r["criterion_m"]]
        if knife:
            lines += [f"{len(knife)} of them: the truth's droop stops failed to extend while "
                      "every member's extended. Near the run-down limit the extension is a "
                      "threshold event (the blade is above or below the stop angle when the "
                      "rotor passes Omega_DS): the minimum clearance is two-valued, and a "
                      "member set that all lands on the good side gives no spread to "
                      "extrapolate from; the droop-stop branches above sample it where it is "
                      "decided.", ""]
    lines += ["## Reliability of the ensemble probability", "",
              "| cases | P bin | cases | mean predicted P | observed frequency | binomial 90 % "
              "interval of the observed frequency | inside |", "|---|---|---|---|---|---|---|"]
    lines += _reliability_lines(rel, "all")
    lines += _reliability_lines(_reliability(eng), "engagements")
    lines += _reliability_lines(_reliability(dis), "disengagements")
    lines += ["", "The interval is where the count of cases below the criterion falls with 90 % "
              "probability if the mean predicted P were the true one (binomial 5 % and 95 % "
              "points over the bin's cases).", ""]
    # the tail estimators compared, on halves of the cases (odd / even seeds)
    odd = [r for r in recorded if r["seed"] % 2 == 1]
    even = [r for r in recorded if r["seed"] % 2 == 0]
    _, lam_only = fit_recalibration(odd, shift=False)
    delta_odd, lam_odd = fit_recalibration(odd)
    delta_all, lam_all = fit_recalibration(recorded)
    variants = (("count: (k + 1/2) / (N + 1) of all N, empirical quantile", "count", 1.0, 0.0),
                ("student-t of all N members (member 0 counted as a draw)", "student-t-all",
                 1.0, 0.0),
                ("student-t of members 1..N-1 (theory: lambda 1, delta 0)", "student-t", 1.0,
                 0.0),
                (f"student-t, lambda {lam_only:.2f} (fitted alone, odd seeds)", "student-t",
                 lam_only, 0.0),
                (f"student-t, delta {delta_odd:.2f}, lambda {lam_odd:.2f} (EMOS, odd seeds)",
                 "student-t", lam_odd, delta_odd))
    lines += ["## Tail estimators compared (from the stored members)", "",
              "Recalibration of the Student-t tail (EMOS, Gneiting et al. 2005; "
              "`advisory/tail.py`): the location shift delta and the spread factor lambda are "
              "fitted by maximum likelihood of the truths under the predictive t distribution "
              "(a proper score, not the alarm counts) on the odd-seed half of the cases: "
              f"delta = {delta_odd:.2f}, lambda = {lam_odd:.2f} (lambda alone: {lam_only:.2f}; "
              f"on all cases delta {delta_all:.2f}, lambda {lam_all:.2f}). The even-seed rows "
              "are the held-out half (the fit has not seen them). Shipped: "
              f"`ensemble_tail: {cfg.ensemble_tail}`, `ensemble_location_shift: "
              f"{cfg.ensemble_location_shift:g}`, `ensemble_spread_inflation: "
              f"{cfg.ensemble_spread_inflation:g}`. Calibrated bins: of the 4 probability "
              "bins, how many have their observed frequency inside the binomial 90 % interval "
              "(with 4 bins, one miss in three studies is expected from chance alone).", "",
              "| rule | half | missed alarms | false alarms | availability | Brier | "
              "calibrated bins | truths (limited at contact) below the decision quantile (target "
              f"{100 * cfg.decision_quantile:g} %) |",
              "|---|---|---|---|---|---|---|---|"]
    rows_shipped = rows
    for label, tail, lam, dlt in variants:
        for half, subset in (("even seeds (held out)", even), ("all", recorded)):
            lines.append(f"| {label} | {half} | "
                         f"{_rule_summary(_with_rule(subset, cfg, tail, lam, dlt))} |")
    # the pairing of antithetic members ignored (as if they were independent draws)
    if any(r.get("member_sampling") == "antithetic" for r in recorded):
        for half, subset in (("even seeds (held out)", even), ("all", recorded)):
            lines.append("| shipped, antithetic pairs treated as independent draws (iid "
                         f"Student-t, not shipped) | {half} | "
                         f"{_rule_summary(_with_rule(subset, cfg, pairs=False))} |")
    # the contact guard (k + 1/2) / (R + 1) off: what the floor costs and buys
    for half, subset in (("even seeds (held out)", even), ("all", recorded)):
        lines.append("| shipped without the contact guard (Student-t alone, not shipped) | "
                     f"{half} | {_rule_summary(_with_rule(subset, cfg, contact_guard=False))} |")
    # the shipped rule without the droop-stop branches (the members' own winds only)
    for half, subset in (("even seeds (held out)", even), ("all", recorded)):
        lines.append("| shipped without the droop-stop branches (`droop_extension_branches: 1`) | "
                     f"{half} | {_rule_summary(_with_rule(subset, cfg, branches=False))} |")
    # not shipped: the droop-stop extension guard (advisory/tail.marginal_extension)
    for rev in (1.0, 2.0):
        label = (f"shipped + droop-stop extension guard, {rev:g} revolution(s) at Omega_DS "
                 "(`droop_extension_guard_rev`, not shipped)")
        for half, subset in (("even seeds (held out)", even), ("all", recorded)):
            lines.append(f"| {label} | {half} | "
                         f"{_rule_summary(_with_rule(subset, cfg, guard_rev=rev))} |")
    # not shipped: one recalibration per kind (engagement / disengagement)
    per_kind: list[dict[str, Any]] = []
    fits = []
    for kind in KINDS:
        mine = [r for r in recorded if r["kind"] == kind]
        if not mine:
            continue
        d_k, l_k = fit_recalibration([r for r in mine if r["seed"] % 2 == 1])
        fits.append(f"{kind} delta {d_k:.2f}, lambda {l_k:.2f}")
        per_kind += _with_rule(mine, cfg, "student-t", l_k, d_k)
    per_kind_note = ""
    if fits:
        label = "student-t, EMOS per kind, odd seeds (not shipped): " + "; ".join(fits)
        for half, subset in (("even seeds (held out)", [r for r in per_kind if r["seed"] % 2 == 0]),
                             ("all", per_kind)):
            lines.append(f"| {label} | {half} | {_rule_summary(subset)} |")
        pk_even = [r for r in per_kind if r["seed"] % 2 == 0]
        per_kind_note = (
            "The recalibration per kind (one delta for engagements, one for disengagements, "
            "each fitted on its odd seeds; `ensemble_location_shift_disengagement` sets the "
            "second) gives, inside their 90 % intervals on the held-out half, bins of engagements "
            f"{_kind_bins(pk_even, 'engage')}/{len(BINS)}, disengagements "
            f"{_kind_bins(pk_even, 'disengage')}/{len(BINS)}; all cases: "
            f"{_kind_bins(per_kind, 'engage')}/{len(BINS)} and "
            f"{_kind_bins(per_kind, 'disengage')}/{len(BINS)}), but the larger engagement delta "
            "also lowers every engagement's quantile, and GO/CAUTION at 15 % turbulence >= 10 kn "
            f"below the limit is {_goal_text(per_kind)} (shipped: {_goal_text(rows_shipped)}; "
            "goal 90 %): a location shift moves the cases far from the limit as much as the "
            "mid-range ones it is fitted on, so it is not shipped.")
    lines += ["", "The droop-stop extension guard (`advisory/tail.marginal_extension`; each "
              "member reports the longest time a droop stop waited to extend after Omega fell "
              "below Omega_DS, stop rule 2, `model.dynamics.droop_extension_wait_s`): a member "
              "whose stop waited longer than the given number of revolutions at Omega_DS counts "
              "as a possible strike. It was aimed at a disengagement missed alarm of issue 11 "
              "(ccw rotor) whose truth's stops never extended; but near the run-down limit many members wait seconds and "
              "still extend while the truth stays safe, so the guard also raises P there: compare "
              "its rows with the shipped rule's for missed alarms against availability and Brier "
              "(it stays off by default, `droop_extension_guard_rev: 0`)."]
    if per_kind_note:
        lines += ["", per_kind_note]
    lines += ["", "Corrections of the members kept from session 5 (measured then with throw-away "
              "scripts on the ccw rotor of issue 11, numbers not regenerated here and **stale**: "
              "measured before the session-7 seed fix, when every case drew the same member "
              "noise, `situation_seed`): (1) members "
              "drawn with the *true* statistics reproduce the truth (40 engagements at 31.5 kn "
              "from 60 deg, 25 % turbulence: mean minimum clearance 0.349 m against 0.347 m for "
              "the truth generator; the truth's 3-deg direction wander changed nothing), so the "
              "turbulence model and its 0.1-s sampling are right; (2) the sample sigma of a 20-s "
              "window is low by the finite-record bias (corrected in `advisory/statistics.py`; "
              "test `test_sigma_of_a_short_window_is_corrected_for_the_finite_record`); (3) "
              "member 0 (the mean wind, no gusts) is the most optimistic member: counted as a "
              "draw it puts too many truths below the decision quantile (last column above). "
              "The rest of the optimism that the location shift delta absorbed was the member "
              "draw shared by all cases (next section).", ""]
    lines += _sampling_lines(recorded, sorted(study_rows or [], key=lambda r: r["case"]))
    # the studies of sessions 6-11 re-decided at the risk level they were judged at (their text)
    then = cfg.with_values({"max_risk": STUDY_RISK_LEVEL, "decision_quantile": STUDY_RISK_LEVEL})
    lines += _member_law_lines(then)
    lines += _history_length_lines(recorded, then)
    lines += _withholding_lines(recorded, cfg)
    lines += _risk_trade_off_lines(recorded, cfg)
    lines += _history_lines(recorded, then)
    lines += [
              "## Availability per speed band (GO or CAUTION, all truths)", "",
              "Bands by the offset from the steady limit of the case's direction and kind.", "",
              "| kind | intensity | band (vs steady limit) | cases | ensemble GO/CAUTION | "
              "mean-wind GO/CAUTION | single-sample GO/CAUTION | truly below criterion |",
              "|---|---|---|---|---|---|---|---|"]
    goal: dict[str, float | None] = {}
    for label, subset in (("engagements", eng), ("disengagements", dis)):
        for ti in INTENSITIES:
            for band in BANDS:
                sel = [r for r in subset if r["intensity"] == ti and _band(r["offset_kn"]) == band]
                if not sel:
                    continue

                def share(key: str, sel: list[dict[str, Any]] = sel) -> str:
                    k = sum(r[key] in ("GO", "CAUTION") for r in sel)
                    return f"{k}/{len(sel)} = {100 * k / len(sel):.0f} %"

                below = sum(_is_below(r) for r in sel)
                lines.append(f"| {label} | {ti:g} | {band} | {len(sel)} | {share('advice')} | "
                             f"{share('mean_wind_advice')} | {share('single_advice')} | {below} |")
                if ti == 0.15 and band == BANDS[0]:
                    goal[label] = sum(r["advice"] in ("GO", "CAUTION") for r in sel) / len(sel)
    goal_sel = [r for r in rows if r["intensity"] == 0.15 and _band(r["offset_kn"]) == BANDS[0]]
    goal_all = (sum(r["advice"] in ("GO", "CAUTION") for r in goal_sel) / len(goal_sel)
                if goal_sel else None)
    s = scores["ensemble"]
    even_rows = [r for r in rows if r["seed"] % 2 == 0]
    calibrated = all(b.get("inside", True) for b in rel)
    bad_bins = [f"[{b['bin'][0]:.1f}, {b['bin'][1]:.1f})" for b in rel if not b.get("inside", True)]

    def pct(x: float | None) -> str:
        return "-" if x is None else f"{100 * x:.0f} %"

    lines += ["", "## Where it stands", "",
              f"- Missed alarms (all {len(rows)} cases; goal 0): ensemble **{s['missed']}** "
              f"(engagements {_score(eng, 'advice')['missed'] if eng else 0}, disengagements "
              f"{_score(dis, 'advice')['missed'] if dis else 0}), mean-wind "
              f"{scores['mean-wind']['missed']}, single-sample {scores['single-sample']['missed']}"
              f": goal {'met' if s['missed'] == 0 else '**not met**'}.",
              f"- Calibration (goal: every bin's observed frequency inside its binomial 90 % "
              f"interval, all cases): {'met' if calibrated else '**not met** (' + ', '.join(bad_bins) + ')'}"
              f" (per kind: engagements {sum(b.get('inside', True) for b in _reliability(eng))}/"
              f"{len(BINS)} bins inside, disengagements "
              f"{sum(b.get('inside', True) for b in _reliability(dis))}/{len(BINS)}); Brier "
              f"ensemble {briers['ensemble']:.3f} vs mean-wind {briers['mean-wind']:.3f} "
              f"and single-sample {briers['single-sample']:.3f}.",
              f"- Availability at 15 % turbulence, >= 10 kn below the steady limit (goal >= 90 % "
              f"GO or CAUTION): ensemble **{pct(goal_all)}** (engagements "
              f"{pct(goal.get('engagements'))}, disengagements {pct(goal.get('disengagements'))}).",
              f"- Held out (the {len(even_rows)} even-seed cases, which the EMOS fit has not seen): "
              f"missed alarms {_score(even_rows, 'advice')['missed']}, availability "
              f"{100 * _score(even_rows, 'advice')['availability']:.0f} %, Brier "
              f"{_brier(even_rows, 'ensemble'):.3f}, calibrated bins "
              f"{sum(b.get('inside', True) for b in _reliability(even_rows))}/{len(BINS)} (engagements "
              f"{_kind_bins(even_rows, 'engage')}/{len(BINS)}, disengagements "
              f"{_kind_bins(even_rows, 'disengage')}/{len(BINS)}), GO/CAUTION at 15 % turbulence "
              f">= 10 kn below {_goal_text(even_rows)}.",
              f"- Availability of truly safe cases advised GO: ensemble "
              f"{100 * s['availability']:.0f} %, mean-wind "
              f"{100 * scores['mean-wind']['availability']:.0f} %, single-sample "
              f"{100 * scores['single-sample']['availability']:.0f} %. Near the limit, gusts "
              "shrink the usable envelope: NO-GO there is the conservative answer.", "",
              f"Run time: {sum(r.get('wall_s', 0.0) for r in rows) / 60:.0f} min of case time "
              f"in all ({len(rows)} cases, {sum(r.get('wall_s', 0.0) for r in rows) / len(rows):.1f} s "
              f"a case on the shared 2-core machine); {wall_s:.0f} s in this run ({workers} "
              "worker(s)); results cached in `docs/data/skill_cases.jsonl` (a rerun resumes; "
              "`--fresh` recomputes; the decision settings are re-scored without a rerun).", ""]
    lines += _size_study_lines(recorded, sorted(study_rows or [], key=lambda r: r["case"]), then)
    current = files_sha()
    stale = [r["case"] for r in rows if r.get("files_sha") != current]
    lines += [f"Rotor and ship files: sha {current}" + (
        "." if not stale else f"; **{len(stale)} cases were computed with other files** "
        f"(sha {', '.join(sorted({str(r.get('files_sha')) for r in rows} - {current}))}): rerun "
        "with `--fresh` if the physics changed."), ""]
    lines += stale_studies_lines(current)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines))
    return {"scores": scores, "brier": briers, "reliability": rel, "goal_15_10kn": goal_all,
            "calibrated": calibrated, "recalibration_odd": (delta_odd, lam_odd)}


def stale_studies_lines(current: str, pattern: str = "docs/data/skill_*.jsonl") -> list[str]:
    """A line naming the stored studies (other than the shipped cache) computed with other
    rotor/ship files or an earlier model revision than ``current`` (:func:`files_sha`): the
    history tables above them keep the numbers of the physics they were run with.
    """
    shipped = Path("docs/data/skill_cases.jsonl").resolve()
    old = []
    for path in sorted(Path().glob(pattern)):
        if path.resolve() == shipped:
            continue
        rows = _load_rows(path)
        n = sum(1 for r in rows if r.get("files_sha") not in (None, current))  # rows without a sha: unknown
        if n:
            old.append(f"`{path.name}` ({n} of {len(rows)})")
    if not old:
        return []
    return [f"Stored studies computed with other files or an earlier model revision than sha {current} "
            f"(not rerun; their tables above show the earlier physics): {', '.join(old)}.", ""]


def pair_efficiency(rows: list[dict[str, Any]], floor_m: float = 0.0) -> tuple[float, float, int]:
    """Median over the antithetic rows of the effective sample size of the random members'
    mean, ``sigma^2 / var(xbar)`` (n for independent members; :func:`.tail.predictive_moments`,
    cases whose estimated var(xbar) is 0 count as infinite), and the median Satterthwaite
    degrees of freedom of their spread (n - 1 for independent members). Returns
    ``(n_eff, dof, cases)``.
    """
    from blade_strike_ros.advisory.ensemble import antithetic_pairs
    from blade_strike_ros.advisory.tail import predictive_moments

    n_eff, dofs = [], []
    for r in rows:
        x = np.maximum(np.asarray(r.get("member_clearances_m") or [], dtype=float)[1:], floor_m)
        p = antithetic_pairs(x.size, r.get("member_sampling", "independent"))
        if p == 0 or x.size < 4 or float(x.std()) <= 1e-9:
            continue
        _, sd, se, dof = predictive_moments(x, p)
        n_eff.append(sd * sd / (se * se) if se > 0.0 else math.inf)
        dofs.append(dof)
    if not n_eff:
        return math.nan, math.nan, 0
    return float(np.median(n_eff)), float(np.median(dofs)), len(n_eff)


def _sampling_lines(rows: list[dict[str, Any]], study: list[dict[str, Any]] | None = None) -> list[str]:
    """The variance reduction of the member draws (antithetic pairs, stratified offsets);
    ``study``: the same cases with another ensemble size (the size study).
    """
    if not any(r.get("member_sampling") == "antithetic" for r in rows):
        return []
    ref = _load_rows(S7_N12)  # the session-7 12-member ensembles, same cases
    indep = _load_rows(S7_INDEPENDENT)  # the session-7 6 independent members, same cases
    n_random = max(r["members"] for r in rows) - 1
    table = ["| kind | turbulence intensity | cases | pair correlation of the minimum clearance "
             "| effective sample size of the members' mean (median; independent: "
             f"{n_random}) | degrees of freedom of the spread (median; independent: "
             f"{n_random - 1}) |", "|---|---|---|---|---|---|"]
    for kind, label in (("engage", "engagements"), ("disengage", "disengagements")):
        for ti in INTENSITIES:
            sel = [r for r in rows if r["kind"] == kind and r["intensity"] == ti]
            rho, n = pair_correlation(sel)
            n_eff, dof, _ = pair_efficiency(sel)
            table.append(f"| {label} | {ti:g} | {n} | {rho:+.2f} | {n_eff:.1f} | {dof:.1f} |")
    runs = [(f"{n_random + 1} {rows[0].get('member_sampling', 'independent')} (shipped)", rows)]
    if study:
        runs.append((f"{max(r['members'] for r in study)} "
                     f"{study[0].get('member_sampling', 'independent')} (size study)", study))
    if indep:
        runs.append((f"{max(r['members'] for r in indep)} independent (session 7, "
                     f"`{S7_INDEPENDENT}`)", indep))
    noise = ["| members | cases | members' mean (robust sd) | decision quantile (robust sd) |",
             "|---|---|---|---|"]
    q_by = {}
    for label, data in runs:
        q, m, n = quantile_noise(data, ref) if ref else (math.nan, math.nan, 0)
        q_by[label] = q
        noise.append(f"| {label} | {n} | {m:.2f} | {q:.2f} |")
    same_n = [q for lab, q in q_by.items() if lab.startswith(str(max(r["members"] for r in indep))
                                                             + " ")] if indep else []
    rho_all, _ = pair_correlation(rows)
    return ["## Antithetic, stratified members (variance reduction of the draws)", "",
            "Shipped: `ensemble_member_sampling: antithetic` (`advisory/ensemble.py`). The random "
            "members come in pairs (1, 2 / 3, 4 / ...; an odd last member is independent): the "
            "second of a pair takes minus the first's standard normals of its Gauss-Markov "
            "history (stationary start and every innovation) and of its mean offset, and the "
            "same sigma, so the pair's winds mirror each other about the estimated mean "
            "(antithetic variates: Hammersley and Morton 1956); the low-order drivers, the "
            "members' mean and sigma offsets per axis, are also stratified over the pairs "
            "(a symmetric Latin hypercube: McKay et al. 1979, Ye et al. 2000), so the offsets "
            "no longer fall on one side by chance. Why: a stronger gust along the wind lowers "
            "the minimum clearance, a weaker one raises it, so the two members of a pair tend "
            "to err in opposite directions and their mean is nearly exact, at no extra compute. "
            "Every member keeps exactly the marginal law of an independent draw (tests: "
            "`test_antithetic_members_keep_the_gauss_markov_statistics`, mean, variance and "
            "lag autocorrelation of the Gauss-Markov histories; "
            "`test_symmetric_latin_hypercube_is_standard_normal_and_covers_every_stratum`); "
            "the situation seed is unchanged, so a replayed log draws the same members.", "",
            "The members are then not independent, and the Student-t tail must not treat them "
            "so (the iid sample variance of mirrored pairs overstates sigma^2, and var(xbar) "
            "is no longer sigma^2 / n): `advisory.tail.predictive_moments` estimates the "
            "marginal variance and the pair covariance by the method of moments (total and "
            "within-pair sums of squares), takes var(xbar) from them and gives the t the "
            "Satterthwaite degrees of freedom of the variance estimate (a mirrored pair adds "
            "one degree of freedom, not two); tests: "
            "`test_predictive_moments_reduce_to_iid_and_are_unbiased_for_pairs`, "
            "`test_paired_student_t_predictive_covers_a_new_draw` (the 10 % predictive quantile "
            "holds a new draw 10 % of the time for pair correlations from -0.8 to 0).", "",
            *table, "",
            f"Measured: the two members of a pair are anticorrelated (pooled {rho_all:+.2f}), "
            "so the members' mean is better determined than from independent draws. But the "
            "decision rests on the 10 % predictive quantile, about xbar - 1.7 s, whose sampling "
            "noise is mostly that of the spread s, and mirrored pairs carry fewer degrees of "
            "freedom of s. The sampling noise, against the 12-member ensembles of the same "
            f"engagements (session 7, `{S7_N12}`: the difference of each case's value from "
            "theirs, in their member standard deviations, robust standard deviation over the "
            "engagements, `quantile_noise`; the 12-member ensembles' own noise is in every row):",
            "", *noise, "",
            ("At the same ensemble size the pairs make the members' mean less noisy but not the "
             "decision quantile, whose noise is that of the spread; more members make both "
             "less noisy." if len(same_n) == 2 and same_n[0] >= 0.95 * same_n[1] else
             "At the same ensemble size the pairs make the decision quantile less noisy too.")
            + " Treating the pairs as independent draws instead (rule table above) changes the "
            "decisions of a few cases only.", ""]


def pair_correlation(rows: list[dict[str, Any]], floor_m: float = 0.0) -> tuple[float, int]:
    """Correlation of the two members of an antithetic pair (minimum clearances limited at
    ``floor_m``), pooled over the cases: ``1 - sum_c (B_c / p_c) / sum_c sigma_c^2`` with the
    within-pair sum B and the unbiased marginal variance of :func:`.tail.predictive_moments`
    (each case weighted by its spread; -1 = mirrored, 0 = no gain over independent draws).
    Returns ``(rho, cases)``; ``nan`` without antithetic rows.
    """
    from blade_strike_ros.advisory.ensemble import antithetic_pairs
    from blade_strike_ros.advisory.tail import predictive_moments

    within = total = 0.0
    cases = 0
    for r in rows:
        x = np.maximum(np.asarray(r.get("member_clearances_m") or [], dtype=float)[1:], floor_m)
        p = antithetic_pairs(x.size, r.get("member_sampling", "independent"))
        if p == 0 or x.size < 4:
            continue
        _, sd, _, _ = predictive_moments(x, p)
        within += 0.5 * float(np.sum((x[0:2 * p:2] - x[1:2 * p:2]) ** 2)) / p
        total += sd * sd
        cases += 1
    return (1.0 - within / total if total > 0.0 else math.nan), cases


def quantile_noise(rows: list[dict[str, Any]], reference: list[dict[str, Any]], kind: str = "engage",
                   floor_m: float = 0.0) -> tuple[float, float, int]:
    """Sampling noise of the ensemble against a larger ensemble of the same cases: the
    robust standard deviation (1.4826 x the median absolute deviation: a few cases with a
    member at contact would dominate the plain one) over the cases of ``(q - q_ref) / s_ref``
    (the Student-t decision quantile without location shift, in the reference's member
    standard deviations) and of the random members' mean ``(xbar - xbar_ref) / s_ref``; the
    reference's own noise is in both. Returns ``(sd_quantile, sd_mean, cases)``.
    """
    from blade_strike_ros.advisory.ensemble import antithetic_pairs
    from blade_strike_ros.advisory.tail import ensemble_tail

    ref = {r["case"]: r for r in reference}
    dq, dm = [], []
    for r in rows:
        o = ref.get(r["case"])
        if o is None or r["kind"] != kind or not r.get("member_clearances_m"):
            continue
        a = np.maximum(np.asarray(r["member_clearances_m"][1:], dtype=float), floor_m)
        b = np.maximum(np.asarray(o["member_clearances_m"][1:], dtype=float), floor_m)
        if a.size < 2 or b.size < 2 or float(b.std(ddof=1)) <= 1e-9:
            continue
        s_ref = float(b.std(ddof=1))
        crit, q = r["criterion_m"], 0.1
        t_a = ensemble_tail(r["member_clearances_m"], crit, q, pairs=antithetic_pairs(
            a.size, r.get("member_sampling", "independent")))
        t_b = ensemble_tail(o["member_clearances_m"], crit, q, pairs=antithetic_pairs(
            b.size, o.get("member_sampling", "independent")))
        dq.append((t_a.quantile_clearance_m - t_b.quantile_clearance_m) / s_ref)
        dm.append((float(a.mean()) - float(b.mean())) / s_ref)
    if len(dq) < 2:
        return math.nan, math.nan, len(dq)

    def robust_sd(v: list[float]) -> float:  # 1.4826 x the median absolute deviation
        a = np.asarray(v)
        return float(1.4826 * np.median(np.abs(a - np.median(a))))

    return robust_sd(dq), robust_sd(dm), len(dq)


def contact_icc(rows: list[dict[str, Any]], floor_m: float = 0.0) -> tuple[float, int]:
    """Intra-member correlation of contact over the runs of split members, and the cases used.

    Per case, the random members' runs (own wind and branches) as a one-way layout of the
    indicator "reached contact"; the mean squares between and within members are pooled over
    the cases where some but not all runs reached contact, and
    ``ICC = (MSB - MSW) / (MSB + (K - 1) MSW)`` (K runs a member). About 0: a member's runs
    are as different as those of different members (the state at the split does not decide
    the contact), so the runs count as independent draws in the contact guard.
    """
    msb, msw, k_runs = [], [], 0
    for r in rows:
        m = r.get("member_clearances_m") or []
        b = r.get("member_branch_clearances_m") or []
        if len(m) < 3 or len(b) != len(m) or not any(b):
            continue
        sets = [[m[i], *b[i]] for i in range(1, len(m))]
        if len({len(x) for x in sets}) != 1:
            continue
        x = np.asarray(sets, dtype=float) <= floor_m
        if x.all() or not x.any():
            continue
        n, k_runs = x.shape
        mi = x.mean(axis=1)
        msb.append(k_runs * float(((mi - x.mean()) ** 2).sum()) / (n - 1))
        msw.append(float(((x - mi[:, None]) ** 2).sum()) / (n * (k_runs - 1)))
    if not msb or k_runs < 2:
        return math.nan, 0
    b_, w_ = float(np.mean(msb)), float(np.mean(msw))
    return (b_ - w_) / (b_ + (k_runs - 1) * w_), len(msb)


def _branch_lines(dis: list[dict[str, Any]], cfg: Any) -> list[str]:
    """The droop-stop branches of the disengagement members (``droop_extension_branches``)."""
    split = [r for r in dis if r.get("member_branch_clearances_m")
             and any(r["member_branch_clearances_m"])]
    if not split:
        return []
    fails = {r["case"] for r in dis if r["truth_min_clearance_m"] < -1.0}
    with_contact, only_branch, caught = 0, 0, 0
    for r in split:
        own = np.asarray(r["member_clearances_m"][1:], dtype=float) <= 0.0
        extra = any(min(b) <= 0.0 for b in r["member_branch_clearances_m"][1:] if b)
        if own.any() or extra:
            with_contact += 1
            caught += r["case"] in fails
        if extra and not own.any():
            only_branch += 1
    icc, n_icc = contact_icc(split)
    lead = cfg.droop_extension_branch_lead_s
    k = cfg.droop_extension_branches
    return ["**Sampled where it is decided: droop-stop branches** (`droop_extension_branches: "
            f"{k}`, `droop_extension_branch_lead_s: {lead:g}`; `model.ensemble.run_branched`). "
            "Whether a droop stop extends is decided in the revolutions around the moment Omega "
            "falls below Omega_DS, and a failure is a rare branch of the gusts there: N whole "
            "members sample it N times only. So every random member of a disengagement runs to "
            f"{lead:g} s (one gust time scale) before that moment and then continues from its "
            f"own state in {k} runs: its own wind and {k - 1} fresh continuations of its "
            "Gauss-Markov wind (its own mean and sigma, `advisory.ensemble.branch_winds`), each "
            "a draw of its future given its past (splitting, as in rare-event simulation). The "
            "Student-t body stays that of the members' own runs (unchanged, as fitted); the "
            "contact guard counts runs: P >= (k + 1/2) / (R + 1) for k of all R runs at contact, "
            "and the decision quantile is at most that of all runs. Counting runs as independent "
            "draws is measured, not assumed: the intra-member correlation of contact over the "
            f"runs is {icc:+.2f} ({n_icc} cases with some but not all runs at contact; "
            "`contact_icc`), i.e. the state at the split does not decide the contact. In "
            f"{with_contact} of {len(split)} disengagements some run reached contact, in "
            f"{only_branch} of them only a branch (no member's own run); of the {len(fails)} "
            f"truths whose stops failed to extend, {caught} had a run at contact. The lead "
            "matters (measured with throw-away runs on the case the unsplit members missed, "
            "`disengage-d60-o+0-ti0.05-r0-s1133` of the ccw rotor of issue 11, numbers not regenerated here, "
            "stale: before the session-7 seed fix): split 1 s "
            "before Omega_DS, 0 of its 20 runs reached contact with 4 runs a member and 4 of 40 "
            "with 8; split 2 s before, 3 of 20 and 7 of 40 (the gust that decides is older than "
            "a second); 4 runs a member keep the look-ahead inside `lookahead_period_s` (README).",
            ""]


def _fingerprints(members: int | None = None, seed: int | None = None,
                  history_s: float = HISTORY_S) -> dict[str, str]:
    return {kind: fingerprint(members, kind, seed, history_s) for kind in KINDS}


def _study_fingerprints(members: int | None = None, history_s: float = HISTORY_S) -> dict[str, set[str]]:
    """Per kind, the fingerprints of a stored study the report shows (:data:`STUDY_MEMBER_MODELS`)."""
    return {kind: {fingerprint(members, kind, None, history_s, m) for m in STUDY_MEMBER_MODELS} for kind in KINDS}


def _load_cache(path: Path, fp: dict[str, str] | dict[str, set[str]]) -> dict[str, dict[str, Any]]:
    """The cached cases of ``path`` whose fingerprint is their kind's in ``fp`` (one, or a set)."""
    done: dict[str, dict[str, Any]] = {}
    if path.exists():
        for line in path.read_text().splitlines():
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                continue  # a line cut by an interrupted run
            want = fp.get(rec.get("kind", ""))
            if rec.get("fingerprint") == want or (isinstance(want, set) and rec.get("fingerprint") in want):
                done[rec["case"]] = rec
    return done


def run(out: Path, cache: Path, workers: int, limit: int | None = None,
        fresh: bool = False, members: int | None = None,
        seed: int | None = None, history_s: float | None = None,
        band_only: bool = False) -> dict[str, Any]:
    """Compute the missing cases (cached; all with ``fresh``), then write the report
    (``members``: another ensemble size than the shipped one, for a study; ``history_s``:
    another history before the rotor start; ``band_only``: only the goal band's 36 cases).
    """
    limits = steady_limits_kn(ENVELOPE_FILE)
    rundown = rundown_limits_kn()
    cases = make_cases(limits, rundown)
    if band_only:
        cases = [c for c in cases if goal_band(c)]
    if limit is not None:
        cases = cases[:limit]
    hist = HISTORY_S if history_s is None else float(history_s)
    fp = _fingerprints(members, seed, hist)
    done = {} if fresh else _load_cache(cache, fp)
    if fresh and cache.exists():
        cache.unlink()
    todo = [c for c in cases if c.name not in done]
    print(f"skill: {len(cases)} cases, {len(done)} cached, {len(todo)} to run "
          f"({workers} worker(s))", file=sys.stderr)
    wall0 = time.perf_counter()
    cache.parent.mkdir(parents=True, exist_ok=True)
    with cache.open("a") as f:
        for rec in _map(functools.partial(run_case, members=members, seed=seed, history_s=hist), todo,
                        workers):
            rec["fingerprint"] = fp[rec["kind"]]
            f.write(json.dumps(rec) + "\n")
            f.flush()
            done[rec["case"]] = rec
            print(f"  {rec['case']}: {rec['advice']} truth {rec['truth_min_clearance_m']:.3f} m "
                  f"({rec['wall_s']} s)", file=sys.stderr)
    rows = [done[c.name] for c in cases]
    study: list[dict[str, Any]] = []
    if members is None and seed is None and history_s is None and not band_only \
            and Path(STUDY_CACHE).exists():
        cached = _load_cache(Path(STUDY_CACHE), _study_fingerprints(STUDY_MEMBERS))
        if all(c.name in cached for c in cases):
            study = [cached[c.name] for c in cases]
    return write_report(rows, out, time.perf_counter() - wall0, limits, workers, rundown, study)


def goal_band(case: SkillCase) -> bool:
    """The issue's availability band: 15 % turbulence, >= 10 kn below the steady limit."""
    return abs(case.intensity - 0.15) < 1e-9 and case.offset_kn <= -10.0


def run_member_laws(cache: Path, members: int) -> list[dict[str, Any]]:
    """:func:`member_laws` for every goal-band case not yet in ``cache`` (one process)."""
    cases = [c for c in make_cases(steady_limits_kn(ENVELOPE_FILE), rundown_limits_kn()) if goal_band(c)]
    fp = fingerprint()
    done = {r["case"]: r for r in _load_rows(cache)
            if r.get("fingerprint") == fp and len(r.get("E", [])) == members}
    with cache.open("a") as f:
        for c in cases:
            if c.name in done:
                continue
            rec = {**member_laws(c, members), "fingerprint": fp}
            f.write(json.dumps(rec) + "\n")
            f.flush()
            done[c.name] = rec
            print(f"  member laws {c.name}: truth {rec['truth']:.3f} m ({rec['wall_s']} s)", file=sys.stderr)
    return [done[c.name] for c in cases]


def _map(fn: Any, items: list[SkillCase], workers: int) -> Iterable[dict[str, Any]]:
    if workers <= 1 or len(items) <= 1:
        for it in items:
            yield fn(it)
        return
    import multiprocessing

    with ProcessPoolExecutor(max_workers=workers,
                             mp_context=multiprocessing.get_context("spawn")) as pool:
        yield from pool.map(fn, items, chunksize=1)


def main(argv: list[str] | None = None) -> int:
    """``python -m blade_strike_ros.validation.skill``."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("docs/skill.md"))
    p.add_argument("--cache", type=Path, default=Path("docs/data/skill_cases.jsonl"))
    p.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    p.add_argument("--limit", type=int, default=None, help="only the first N cases (a smoke run)")
    p.add_argument("--fresh", action="store_true", help="ignore and replace the cache")
    p.add_argument("--members", type=int, default=None,
                   help="ensemble size instead of the shipped one (a study; use its own --cache "
                        "and --out)")
    p.add_argument("--member-laws", type=int, default=None, metavar="N",
                   help="first run the session-9 diagnosis (member_laws, N members per law on the "
                        "36 goal-band cases, cached in " + MEMBER_LAW_CACHE + ")")
    p.add_argument("--history-s", type=float, default=None,
                   help=f"seconds of inputs before the rotor start instead of {HISTORY_S:g} (a study: "
                        "other wind draws; own --cache and --out)")
    p.add_argument("--goal-band", action="store_true",
                   help="only the 36 goal-band cases (15 %% turbulence, >= 10 kn below the limit)")
    p.add_argument("--ensemble-seed", type=int, default=None,
                   help="ensemble_seed instead of the shipped one (other member draws of the "
                        "same cases: a study of the sampling noise; own --cache and --out)")
    args = p.parse_args(argv)
    if args.workers < 1:
        p.error("--workers: expected >= 1")
    if args.member_laws is not None:
        if args.member_laws < 4:
            p.error("--member-laws: expected >= 4 members")
        run_member_laws(Path(MEMBER_LAW_CACHE), args.member_laws)
    if args.history_s is not None and not HISTORY_S <= args.history_s <= 600.0:
        p.error(f"--history-s: expected [{HISTORY_S:g}, 600] s")
    summary = run(args.out, args.cache, args.workers, args.limit, args.fresh, args.members,
                  args.ensemble_seed, args.history_s, args.goal_band)
    s = summary["scores"]["ensemble"]
    print(json.dumps({"missed": s["missed"], "false": s["false"],
                      "availability": s["availability"], "brier": summary["brier"],
                      "goal_15_10kn": summary["goal_15_10kn"],
                      "calibrated": summary["calibrated"]}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
