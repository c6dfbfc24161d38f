"""The reduced member in the advisor's look-ahead, against full members on the same draws.

    python -m blade_strike_ros.validation.report --update docs/validation.md --sections member_lookahead

The advisor's ensemble look-ahead (``lookahead_member_model``, :mod:`blade_strike_ros.advisory.model_adapter`)
may run its members on the reduced member of :mod:`blade_strike_ros.model.member_models` (8 modes,
10/3 ms, 8 stations QS-NL; validated for ``simulate --ensemble`` in docs/validation.md, "Reduced
member model"). A look-ahead of a stopped rotor starts every member from rest, as that study did;
any other starts from the live full-model state, mapped onto the reduced modes
(:func:`~blade_strike_ros.model.member_models.map_state`: the 8 modes are the leading 8 of the
12, so the map keeps their coordinates and drops modes 9-12). This study checks the look-ahead's
*outputs* on the same draws: each situation is a skill case (:mod:`.skill`) replayed through the
shipped advisor to its rotor start (20 s of wind and roll), then, from that state and at a point
part-way through the phase (the live model advanced by the case's own inputs), one ensemble
request (the same statistics, seed and draws) is run twice, on full and on reduced members.

Bars, fixed before the comparison (:data:`BARS`), per situation:

- every member's (and every droop-stop branch run's) minimum clearance within 1 cm of the full
  member on the same draw (the reduced member's own bar);
- the decision quantile within 1 cm, P(below criterion) within 0.02;
- no GO from reduced members where full members do not give GO (the advisor never says GO on a
  cheaper model when the full one would not); verdict flips the other way (a GO lost) at most
  5 % of the situations.

Two sets of situations (:data:`SETS`). On the first (the rolling ship) the member bar as first
fixed failed only on runs far below contact (-1 to -98 m: a blade that flapped to the ground,
where the linear model's depth means nothing and the advisor's tail limits every clearance at
contact, 0 m), every other number inside its bar. So the member bar was revised *before* the
second set was run (:data:`REVISED_BARS`): the clearances limited at contact within 1 cm, and
every run at contact in one model at contact in the other. The second set (the ship not
rolling: other cases, seeds and draws) decides: a start kind (from rest, at speed, part-way)
whose second-set situations do not all pass the revised bars keeps the full members in
``lookahead_member_model: auto``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

#: The bars, fixed before the comparison (see the module doc).
BARS: dict[str, float] = {"member_m": 0.01, "quantile_m": 0.01, "probability": 0.02,
                          "lost_go_fraction": 0.05}
#: The member bar revised after the first set and before the second (see the module doc):
#: clearances limited at contact, and the same runs at contact.
REVISED_BARS: dict[str, float] = {**BARS, "contact_m": 0.0}
#: The skill cases of the study: both kinds, every direction, speeds around the steady limit,
#: strong turbulence; the first set on the rolling ship, the second (deciding) without roll.
OFFSETS_KN = (-10.0, -5.0, 0.0)
INTENSITIES = (0.15, 0.25)
SETS: dict[str, float] = {"first": 3.0, "second": 0.0}  # set name -> roll amplitude [deg]
#: Part-way starts [s into the phase]: early in the run-up (blades on the droop stops, before the
#: minimum) and in the run-down before the droop-stop branches split.
MID_RUN_UP_S = 3.0
MID_RUN_DOWN_S = 8.0


@dataclass(frozen=True)
class Situation:
    """One look-ahead compared: a case and where in its phase the look-ahead starts."""

    case: str
    kind: str
    start: str  # "from rest", "at speed", "part-way"
    phase: str
    seconds_into_phase: float


def _cases(roll_deg: float) -> list[Any]:
    from blade_strike_ros.validation.skill import ENVELOPE_FILE, make_cases, rundown_limits_kn, steady_limits_kn

    return [c for c in make_cases(steady_limits_kn(ENVELOPE_FILE), rundown_limits_kn())
            if c.offset_kn in OFFSETS_KN and c.intensity in INTENSITIES and c.roll_deg == roll_deg]


def _advance(rep: Any, case: Any, seconds: float) -> tuple[Any, float]:
    """The replayed live model advanced ``seconds`` into its phase by the case's own inputs
    (rotor speed on the standard profile, the case's wind and roll); returns the held inputs at
    the end and the rotor speed there.
    """
    from blade_strike_ros.advisory.inputs import RotorSample, ShipMotionSample, WindSample
    from blade_strike_ros.advisory.lookahead import ModelInputs
    from blade_strike_ros.model.profiles import run_down_fraction, run_up_fraction
    from blade_strike_ros.validation.skill import TICK_S, WIND_DT_S

    model = rep.model
    omega0 = model.nominal_rotor_speed_rad_s
    engage = case.kind == "engage"
    n = round(seconds / TICK_S)
    inputs = None
    omega = 0.0
    for i in range(1, n + 1):
        tp = i * TICK_S
        rel = rep.history_s + tp
        frac = run_up_fraction(tp) if engage else run_down_fraction(np.array(tp))
        omega = float(omega0 * float(frac))
        roll = rep.amp_rad * math.sin(rep.w_roll_rad_s * rel + rep.phase0_rad)
        rate = rep.amp_rad * rep.w_roll_rad_s * math.cos(rep.w_roll_rad_s * rel + rep.phase0_rad)
        v = rep.wind.air_velocity_m_s[round(rel / WIND_DT_S)]
        inputs = ModelInputs(RotorSample(omega, None), ShipMotionSample(roll, rate),
                             WindSample(float(v[0]), float(v[1]), float(v[2])))
        model.advance(TICK_S, inputs)
    assert inputs is not None
    return inputs, omega


def _pair(model: Any, phase: Any, inputs: Any, request: Any) -> dict[str, Any]:
    """One request on full and on reduced members (the same draws), with their CPU times."""
    from blade_strike_ros.advisory.ensemble import run_ensemble
    from blade_strike_ros.advisory.model_adapter import SimulatorModel

    out: dict[str, Any] = {}
    for name in ("full", "reduced"):
        cfg = model.config.with_values({"lookahead_member_model": name})
        m = SimulatorModel(cfg, _sim=model.sim.copy(), _rotor=model.rotor, _ship=model.ship,
                           _templates=model._templates)
        cpu0 = time.process_time()
        pred = run_ensemble(m, phase, inputs, request)
        ens = pred.ensemble
        assert ens is not None and ens.member_model == name
        out[name] = {"cpu_s": time.process_time() - cpu0, "quantile_m": ens.quantile_clearance_m,
                     "probability": ens.probability_below_criterion,
                     "members_m": list(ens.member_clearances_m),
                     "branches_m": [list(b) for b in ens.branch_clearances_m]}
    return out


def _verdict(quantile_m: float, probability: float, current_m: float, criterion_m: float, margin_m: float,
             max_risk: float) -> str:
    """The ensemble's verdict: :func:`~blade_strike_ros.advisory.decision.decide_advisory` with
    every input fresh, the live model's clearance now ``current_m`` and the prediction new.
    """
    from blade_strike_ros.advisory.decision import decide_advisory

    adv = decide_advisory(strike_clearance_m=math.inf, current_clearance_m=current_m,
                          predicted_min_clearance_m=quantile_m,
                          prediction_age_s=0.0, prediction_timeout_s=1.0, input_problems=[],
                          model_problems=[], criterion_m=criterion_m, caution_margin_m=margin_m,
                          probability_below_criterion=probability, max_risk=max_risk)
    return str(adv.level.word)


def _dropped_tip_m(model: Any) -> float:
    """Largest tip deflection over the blades that the live-state map drops [m]."""
    from blade_strike_ros.model.member_models import dropped_tip_deflection_m, member_simulator

    reduced, _ = member_simulator(model.sim, "reduced")
    return float(np.max(np.abs(dropped_tip_deflection_m(model.sim.state, model.sim.system, reduced.system))))


def run_case(case: Any) -> list[dict[str, Any]]:
    """The situations of one skill case: from its rotor start, and part-way through its phase."""
    from blade_strike_ros.advisory.phase import RotorPhase
    from blade_strike_ros.validation.skill import _config, _replay

    cfg = _config().with_values({"lookahead_member_model": "full"})
    rep = _replay(case, cfg)
    core, model = rep.core, rep.model
    engage = case.kind == "engage"
    rows = []
    starts = [("from rest" if engage else "at speed", 0.0),
              ("part-way", MID_RUN_UP_S if engage else MID_RUN_DOWN_S)]
    for start, seconds in starts:
        t = rep.t_start_s + seconds
        if seconds == 0.0:
            phase, inputs = core.phase, core.held_inputs(rep.t_start_s)
        else:
            inputs, _ = _advance(rep, case, seconds)
            phase = RotorPhase.ENGAGING if engage else RotorPhase.DISENGAGING
        request = dataclasses.replace(core.ensemble_request(rep.t_start_s), start_time_s=t)
        pair = _pair(model, phase, inputs, request)
        crit, margin = core.criterion_m, cfg.caution_margin_m
        row: dict[str, Any] = {
            "situation": dataclasses.asdict(Situation(case.name, case.kind, start, phase.value, seconds)),
            "dropped_tip_m": 0.0 if phase is RotorPhase.STOPPED else _dropped_tip_m(model), **pair}
        current = model.state().min_clearance_m
        for name in ("full", "reduced"):
            row[name]["verdict"] = _verdict(pair[name]["quantile_m"], pair[name]["probability"], current, crit,
                                            margin, cfg.max_risk)
        rows.append(row)
    return rows


def compare(row: dict[str, Any], revised: bool = True) -> dict[str, Any]:
    """The differences of one situation and whether it passes the bars (:data:`REVISED_BARS`,
    or with ``revised`` False the first :data:`BARS`: clearances not limited at contact).
    """
    f, r = row["full"], row["reduced"]
    runs_f = np.array(f["members_m"] + [x for b in f["branches_m"] for x in b])
    runs_r = np.array(r["members_m"] + [x for b in r["branches_m"] for x in b])
    contact = int(np.count_nonzero((runs_f <= 0.0) != (runs_r <= 0.0)))
    if revised:
        runs_f, runs_r = np.maximum(runs_f, 0.0), np.maximum(runs_r, 0.0)
    member = float(np.max(np.abs(runs_r - runs_f)))
    quantile = abs(r["quantile_m"] - f["quantile_m"])
    prob = abs(r["probability"] - f["probability"])
    gained_go = r["verdict"] == "GO" and f["verdict"] != "GO"
    lost_go = f["verdict"] == "GO" and r["verdict"] != "GO"
    bars = REVISED_BARS if revised else BARS
    ok = (member <= bars["member_m"] and quantile <= bars["quantile_m"] and prob <= bars["probability"]
          and not gained_go and (not revised or contact == 0))
    return {"member_m": member, "quantile_m": quantile, "probability": prob, "gained_go": gained_go,
            "lost_go": lost_go, "runs": int(runs_f.size), "contact_disagreements": contact, "pass": ok,
            "cpu_ratio": f["cpu_s"] / max(r["cpu_s"], 1e-9)}


def study(sets: tuple[str, ...] = tuple(SETS)) -> dict[str, Any]:
    """Run every situation of ``sets`` (one process; ~3 CPU-min a set)."""
    wall0 = time.perf_counter()
    rows = [{**row, "set": name} for name in sets for case in _cases(SETS[name]) for row in run_case(case)]
    return {"rows": rows, "wall_s": time.perf_counter() - wall0}


def _start_kinds(rows: list[dict[str, Any]]) -> list[tuple[str, list[dict[str, Any]]]]:
    keys = [("engage", "from rest"), ("engage", "part-way"), ("disengage", "at speed"), ("disengage", "part-way")]
    return [(f"{kind}, {start}", [r for r in rows if r["situation"]["kind"] == kind
                                  and r["situation"]["start"] == start]) for kind, start in keys]


def start_kind_passes(rows: list[dict[str, Any]], revised: bool = True) -> dict[str, bool]:
    """Per start kind, whether every situation passes and GO is lost in at most the bar's share."""
    out = {}
    for label, sel in _start_kinds(rows):
        cmp = [compare(r, revised) for r in sel]
        lost = sum(c["lost_go"] for c in cmp)
        out[label] = bool(cmp) and all(c["pass"] for c in cmp) and lost <= BARS["lost_go_fraction"] * len(cmp)
    return out


def deciding_rows(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The situations that decide (the second set; all rows when none is labelled)."""
    second = [r for r in rows if r.get("set") == "second"]
    return second if second else rows


def _table_lines(rows: list[dict[str, Any]], set_label: str, revised: bool) -> list[str]:
    passes = start_kind_passes(rows, revised)
    out = []
    for label, sel in _start_kinds(rows):
        if not sel:
            continue
        cmp = [compare(r, revised) for r in sel]
        same = sum(r["full"]["verdict"] == r["reduced"]["verdict"] for r in sel)
        out.append(
            f"| {set_label} | {'revised' if revised else 'first'} | {label} | {len(sel)} | {sum(c['runs'] for c in cmp)} "
            f"| {max(c['member_m'] for c in cmp) * 1e3:.1f} | {max(c['quantile_m'] for c in cmp) * 1e3:.1f} "
            f"| {max(c['probability'] for c in cmp):.3f} | {sum(c['contact_disagreements'] for c in cmp)} "
            f"| {max(r['dropped_tip_m'] for r in sel) * 1e3:.2f} | {sum(c['gained_go'] for c in cmp)} / "
            f"{sum(c['lost_go'] for c in cmp)} | {same}/{len(sel)} "
            f"| {float(np.median([c['cpu_ratio'] for c in cmp])):.2f} | {'yes' if passes[label] else '**no**'} |")
    return out


def section_markdown(data: dict[str, Any]) -> str:
    """The docs/validation.md section."""
    rows = data["rows"]
    first = [r for r in rows if r.get("set", "first") == "first"]
    second = [r for r in rows if r.get("set") == "second"]
    deciding = deciding_rows(rows)
    passes = start_kind_passes(deciding)
    first_bars = start_kind_passes(first, revised=False)
    verdicts = {w: sum(r["full"]["verdict"] == w for r in rows) for w in ("GO", "CAUTION", "NO-GO")}
    lines = [
        "## Reduced member in the look-ahead",
        "",
        "Generated by `python -m blade_strike_ros.validation.report --update docs/validation.md --sections "
        "member_lookahead` (`validation/member_lookahead.py`, ~6 CPU-min). The advisor's ensemble look-ahead "
        "(`lookahead_member_model`) on the reduced member (8 modes @ 10/3 ms, 8 stations QS-NL; section "
        "\"Reduced member model\") against full members (12 modes @ 2 ms, 16 stations) on the same request "
        "(statistics, seed, draws, droop-stop branches). Situations: skill cases (both kinds, 60/90/270 deg, "
        f"{', '.join(f'{o:+g}' for o in OFFSETS_KN)} kn from the steady limit, turbulence "
        f"{', '.join(f'{i:g}' for i in INTENSITIES)}) replayed through the shipped advisor to the rotor start "
        "(20 s of inputs); each gives a look-ahead from there (rotor stopped: the members start from rest; at "
        f"speed: from the live state) and one part-way ({MID_RUN_UP_S:g} s into the run-up, blades on the droop "
        f"stops; {MID_RUN_DOWN_S:g} s into the run-down, before the droop-stop split), the live model advanced "
        "by the case's own inputs. First set: the ship rolling 3 deg; second set: not rolling (other cases, "
        "seeds and draws).",
        "",
        "**Live-state map** (`model.member_models.map_state`): the reduced mode sets are the leading 8 "
        "columns of the full ones (same structure, reference speed and solver; checked to 1e-9 on every "
        "call, measured 3e-14), so the M-orthogonal projection keeps modal coordinates 1-8 and drops "
        "modes 9-12; stops, mode sets, rotor speed and azimuth are copied, the quasi-steady sections "
        "have no state. The map is not exact: the dropped modes' displacement and velocity are lost "
        "(column 'dropped tip'), and the reduced system's own equilibrium differs a little from the "
        "truncated full one's; what that does to the outputs is what the table measures.",
        "",
        f"**Bars**, fixed before the first set: every member and branch run within {BARS['member_m'] * 100:g} cm "
        f"of the full one; decision quantile within {BARS['quantile_m'] * 100:g} cm; P(below criterion) "
        f"within {BARS['probability']:g}; no GO that the full members do not give; GO lost in at most "
        f"{BARS['lost_go_fraction'] * 100:g} % of a start kind's situations. When the first set was first run "
        "(session 11, strike deflection 2.18 m, before that session's refit moved the cases' speeds), its "
        "member bar failed only on runs far below contact (-1 to -98 m, 4.6 m apart at worst: a blade that "
        "flapped to the ground, where the linear model's depth means nothing and the advisor's tail limits "
        "every clearance at contact, 0 m); every other number was inside its bar. So, before the second set "
        "was run, the member bar was revised to what the advice uses: the clearances limited at contact "
        f"within {REVISED_BARS['member_m'] * 100:g} cm, and every run at contact in one model at contact in "
        "the other ('contact disagreements'). The second set decides. In this run the first set "
        + ("passes the first bars too." if first and all(first_bars.values())
           else "fails the first bars in: " + "; ".join(k for k, v in first_bars.items() if not v) + ".")
        + f" GO verdicts (full members): {verdicts['GO']} of {len(rows)} situations, CAUTION "
        f"{verdicts['CAUTION']}, NO-GO {verdicts['NO-GO']} (the cases sit at and below the steady limit, "
        "where the answer is mostly NO-GO).",
        "",
        "| set | bars | start | situations | runs compared | largest run difference [mm] | largest quantile "
        "difference [mm] | largest P difference | contact disagreements | dropped tip (map) [mm] | GO gained / lost "
        "| verdicts equal | CPU full / reduced (median) | passes |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    if first:
        lines += _table_lines(first, "first (roll 3 deg)", revised=False)
        lines += _table_lines(first, "first (roll 3 deg)", revised=True)
    if second:
        lines += _table_lines(second, "second (no roll)", revised=True)
    worst = max(deciding, key=lambda r: compare(r)["member_m"])
    wc = compare(worst)
    lines += [
        "",
        f"Worst run of the deciding set (limited at contact): {worst['situation']['case']} "
        f"({worst['situation']['start']}), {wc['member_m'] * 1e3:.1f} mm; verdicts full / reduced there "
        f"{worst['full']['verdict']} / {worst['reduced']['verdict']}. Study time {data['wall_s']:.0f} s wall, "
        "one process.",
        "",
        "Shipped (`lookahead_member_model: auto`): "
        + ("every start kind passes on the deciding set, so the look-ahead runs reduced members from rest "
           "and from the live state (`advisory/model_adapter.py`, `SimulatorModel.member_model_for`)."
           if all(passes.values()) else
           "the start kinds that fail on the deciding set ("
           + ", ".join(k for k, v in passes.items() if not v)
           + ") keep full members (`advisory/model_adapter.py`, `SimulatorModel.member_model_for`)."),
    ]
    return "\n".join(lines) + "\n"


def member_lookahead_section(json_out: str | None = "build/member_lookahead.json") -> str:
    """Run the study, store its numbers in ``json_out`` (re-render: ``--from-json``) and return the
    markdown section (``validation.report``).
    """
    import json
    from pathlib import Path

    data = study()
    if json_out:
        Path(json_out).parent.mkdir(parents=True, exist_ok=True)
        Path(json_out).write_text(json.dumps(data))
    return section_markdown(data)


def main(argv: list[str] | None = None) -> int:
    """Run the study (or render a stored one) and splice its section into the report."""
    import argparse
    import json
    from pathlib import Path

    from blade_strike_ros.validation.report import write_sections

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--update", default="docs/validation.md", help="report whose section is rewritten")
    parser.add_argument("--json-out", default="build/member_lookahead.json", help="raw numbers of the study")
    parser.add_argument("--from-json", default=None, help="render from a study's JSON instead of running it")
    args = parser.parse_args(argv)
    if args.from_json:
        data = json.loads(Path(args.from_json).read_text())
    else:
        data = study()
        Path(args.json_out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json_out).write_text(json.dumps(data))
    write_sections(Path(args.update), {"member_lookahead": section_markdown(data)}, update=True)
    print(json.dumps(start_kind_passes(deciding_rows(data["rows"]))))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
