"""The skill-score study (validation/skill.py): case grid, steady limits and the scoring.

The study itself runs in ``make skill`` (minutes); here its parts are checked on the shipped
envelope and on hand-made result rows with known counts.
"""

from __future__ import annotations

import csv

import pytest

from blade_strike_ros.resources import resolve_resource
from blade_strike_ros.validation import skill


def test_steady_limits_interpolate_the_envelope_at_the_criterion():
    limits = skill.steady_limits_kn(skill.ENVELOPE_FILE)
    rows = [r for r in csv.DictReader(resolve_resource(skill.ENVELOPE_FILE).open())
            if float(r["wod_dir_deg"]) == 90.0]
    pts = sorted((float(r["wod_speed_kn"]), float(r["min_clearance_m"])) for r in rows)
    (s0, c0), (s1, c1) = next((a, b) for a, b in zip(pts, pts[1:]) if a[1] >= 0.2032 > b[1])
    assert limits[90.0] == pytest.approx(s0 + (s1 - s0) * (c0 - 0.2032) / (c0 - c1))
    assert 30.0 < limits[90.0] < 45.0
    assert set(skill.DIRECTIONS_DEG) <= set(limits)


def test_case_grid_covers_the_issue():
    cases = skill.make_cases(skill.steady_limits_kn(skill.ENVELOPE_FILE))
    assert len(cases) >= 200 and len({c.name for c in cases}) == len(cases)
    assert {c.kind for c in cases} == {"engage", "disengage"}
    assert {c.intensity for c in cases} >= {0.15}
    assert len({c.direction_deg for c in cases}) >= 3 and len({c.roll_deg for c in cases}) >= 2
    assert min(c.offset_kn for c in cases) <= -10.0 and max(c.offset_kn for c in cases) > 0.0


def _row(name, truth, advice, p, mean_c, single_c, ti=0.15, off=-10.0, seed=1):
    return {"case": name, "kind": "engage", "seed": seed, "criterion_m": 0.2, "margin_m": 0.1, "truth_min_clearance_m": truth,
            "advice": advice, "probability_below": p, "members": 6,
            "mean_wind_clearance_m": mean_c, "mean_wind_advice": "GO" if mean_c >= 0.3 else "NO-GO",
            "single_clearance_m": single_c, "single_advice": "GO" if single_c >= 0.3 else "NO-GO",
            "intensity": ti, "offset_kn": off}


def test_scores_count_missed_false_alarms_and_availability(tmp_path):
    rows = [
        _row("a", 0.9, "GO", 0.07, 0.8, 0.8),        # safe, GO
        _row("b", 0.9, "NO-GO", 0.5, 0.8, 0.1),      # safe, NO-GO: a false alarm
        _row("c", 0.1, "CAUTION", 0.07, 0.8, 0.8),   # below, CAUTION: a missed alarm
        _row("d", 0.1, "NO-GO", 0.9, 0.1, 0.8),      # below, NO-GO: correct
        _row("e", 0.25, "GO", 0.07, 0.8, 0.8),       # between criterion and margin: neither
    ]
    s = skill._score(rows, "advice")
    assert (s["truly_below"], s["missed"], s["truly_safe"], s["false"], s["go_of_safe"]) == (
        2, 1, 2, 1, 1)
    assert s["missed_cases"] == ["c"] and s["availability"] == 0.5
    single = skill._score(rows, "single_advice")
    assert single["missed"] == 2 and single["false"] == 1  # c and d: GO while below
    # Brier: mean of (p - outcome)^2
    expected = ((0.07 - 0) ** 2 + 0.5 ** 2 + (0.07 - 1) ** 2 + (0.9 - 1) ** 2 + 0.07 ** 2) / 5
    assert skill._brier(rows, "ensemble") == pytest.approx(expected)
    assert skill._brier(rows, "mean") == pytest.approx(1 / 5)  # only c: mean says safe, truth below
    rel = skill._reliability(rows)
    first = rel[0]
    assert first["n"] == 3 and first["k"] == 1 and first["mean_p"] == pytest.approx(0.07)
    out = tmp_path / "skill.md"
    limits = dict.fromkeys(skill.DIRECTIONS_DEG, 40.0)
    summary = skill.write_report(rows, out, 1.0, limits, 1)
    text = out.read_text()
    assert "| engagements | ensemble | 5 | 2 | **1** | 2 | 1 | 1/2 = 50 %" in text
    assert "| all | ensemble | 5 | 2 | **1** |" in text
    assert "## Reliability" in text and "Where it stands" in text
    assert summary["goal_15_10kn"] == pytest.approx(3 / 5)  # a, c, e


def test_disengagement_cases_sit_around_their_own_limits():
    eng = dict.fromkeys(skill.DIRECTIONS_DEG, 40.0)
    rd = dict.fromkeys(skill.DIRECTIONS_DEG, 25.0)
    cases = skill.make_cases(eng, rd)
    for c in cases:
        ref = 40.0 if c.kind == "engage" else 25.0
        assert c.speed_kn == pytest.approx(max(1.0, ref + c.offset_kn))
    assert [skill._band(o) for o in (-20, -10, -5, 0, 5)] == [
        ">= 10 kn below", ">= 10 kn below", "5 kn below", "at the limit", "5 kn above"]


def _member_row(members, truth, current=1.5, seed=1):
    return {"case": f"c{seed}", "kind": "engage", "seed": seed, "criterion_m": 0.2032,
            "margin_m": 0.1016, "truth_min_clearance_m": truth, "advice": "STALE",
            "probability_below": None, "ensemble_quantile_m": None,
            "member_clearances_m": list(members), "current_clearance_m": current}


def test_redecide_applies_the_shipped_tail_and_decision_to_the_members():
    from blade_strike_ros.advisory.config import AdvisorConfig
    from blade_strike_ros.advisory.tail import tail_estimate

    cfg = AdvisorConfig()
    wide = _member_row([0.9, 0.3, 0.7, 1.1, 0.25, 0.8], 0.1)
    d = skill.redecide(wide, cfg)
    # member 0 (the mean wind) is not a draw: the tail is of members 1..5
    est = tail_estimate(wide["member_clearances_m"][1:], 0.2032, cfg.decision_quantile,
                        spread_inflation=cfg.ensemble_spread_inflation,
                        location_shift=cfg.ensemble_location_shift)
    assert d["probability_below"] == pytest.approx(est.probability_below)
    assert d["ensemble_quantile_m"] == pytest.approx(est.quantile_clearance_m)
    assert d["advice"] == "NO-GO" and est.probability_below > cfg.max_risk
    # the count on the same members says GO (no member below): the tail matters (at a level above
    # the count's floor (0 + 1/2) / (5 + 1) = 0.083 of 5 members; below it the count never allows GO)
    at10 = cfg.with_values({"max_risk": 0.1, "decision_quantile": 0.1})
    assert skill.redecide(wide, at10, tail="count")["advice"] in ("GO", "CAUTION")
    assert skill.redecide(wide, at10)["advice"] == "NO-GO"
    narrow = _member_row([1.0, 1.02, 0.98, 1.01, 0.99, 1.0], 1.0)
    assert skill.redecide(narrow, cfg)["advice"] == "GO"
    # a current clearance below the criterion decides, as in the advisor
    assert skill.redecide({**narrow, "current_clearance_m": 0.1}, cfg)["advice"] == "NO-GO"
    # rows without members keep the recorded advice
    assert skill.redecide({**narrow, "member_clearances_m": []}, cfg)["advice"] == "STALE"


def test_the_recorded_advice_is_what_redecide_gives_with_the_run_settings():
    """Every cached case: the advice the replayed advisor gave equals :func:`redecide` on its
    stored members with the decision settings of that run (so re-scoring is faithful).
    Cases from tail version 1 (every member in the Student-t tail) are checked against that
    rule (:func:`tail_estimate` over all members).
    """
    import json
    import math
    from pathlib import Path

    from blade_strike_ros.advisory.config import AdvisorConfig
    from blade_strike_ros.advisory.decision import decide_advisory
    from blade_strike_ros.advisory.tail import tail_estimate

    path = Path(skill.__file__).resolve().parents[2] / "docs" / "data" / "skill_cases.jsonl"
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    rows = [r for r in rows if r.get("current_clearance_m") is not None and r["members"] > 0]
    assert len(rows) >= 50
    for r in rows:
        run = dict(r.get("decision", {"max_risk": 0.1, "decision_quantile": 0.1,
                                      "ensemble_tail": "student-t",
                                      "ensemble_spread_inflation": 1.0}))
        version = run.pop("tail_version", 1)
        cfg = AdvisorConfig(**run)
        if version >= 2:
            assert skill.redecide(r, cfg)["advice"] == r["advice"], r["case"]
            continue
        est = tail_estimate(r["member_clearances_m"], r["criterion_m"], cfg.decision_quantile,
                            cfg.ensemble_tail, cfg.ensemble_spread_inflation)
        if r["advice"] == "STRIKE":
            continue
        adv = decide_advisory(
            strike_clearance_m=math.inf, current_clearance_m=r["current_clearance_m"],
            predicted_min_clearance_m=est.quantile_clearance_m, prediction_age_s=0.0,
            prediction_timeout_s=10.0, input_problems=[], model_problems=[],
            criterion_m=r["criterion_m"], caution_margin_m=r["margin_m"],
            probability_below_criterion=est.probability_below, max_risk=cfg.max_risk)
        assert adv.level.word == r["advice"], r["case"]


@pytest.mark.parametrize("true_shift, true_factor", [(0.0, 1.0), (0.5, 2.0)])
def test_recalibration_fit_recovers_a_known_shift_and_factor(true_shift, true_factor):
    """(0, 1): members and truth from one normal population, the theory needs no correction
    (the t predictive is exact there); (0.5, 2): truths drawn from the recalibrated
    predictive law itself, whose parameters the maximum-likelihood fit must recover."""
    import math

    import numpy as np

    rng = np.random.default_rng(int(true_factor * 10))
    rows = []
    for i in range(400):
        mu, sd = rng.uniform(0.5, 1.5), rng.uniform(0.05, 0.3)
        members = mu + sd * rng.standard_normal(7)  # member 0 is left out by the fit
        if true_shift == 0.0 and true_factor == 1.0:
            truth = mu + sd * rng.standard_normal()
        else:
            draws = members[1:]
            s = float(np.std(draws, ddof=1))
            truth = (draws.mean() - true_shift * s
                     + true_factor * s * math.sqrt(1 + 1 / 6) * rng.standard_t(5))
        rows.append(_member_row(members, truth, seed=i))
    delta, lam = skill.fit_recalibration(rows, floor_m=-10.0)
    assert delta == pytest.approx(true_shift, abs=0.12)
    assert lam == pytest.approx(true_factor, rel=0.12)


def test_redecide_counts_the_stored_droop_stop_branches_and_the_shift_of_the_kind():
    from blade_strike_ros.advisory.config import AdvisorConfig

    cfg = AdvisorConfig()
    row = {**_member_row([1.4, 1.2, 1.1, 1.15, 1.05, 1.12], 1.0), "kind": "disengage"}
    assert skill.redecide(row, cfg)["advice"] == "GO"  # every member's own run clears
    branches = [[], [1.2, 1.21, 1.19], [1.1, -8.0, 1.05], [1.15, 1.1, 1.2], [1.0, -2.0, 1.05], [1.1, 1.1, 1.1]]
    split = {**row, "member_branch_clearances_m": branches}
    d = skill.redecide(split, cfg)
    # two of the 20 runs at contact: P >= (2 + 1/2) / 21 > max_risk
    assert d["advice"] == "NO-GO" and d["probability_below"] == pytest.approx(2.5 / 21)
    assert skill.redecide(split, cfg, branches=False)["advice"] == "GO"
    # the location shift of the row's kind
    wide = {**_member_row([0.9, 0.5, 0.7, 1.1, 0.45, 0.8], 1.0), "kind": "disengage"}
    per_kind = cfg.with_values({"ensemble_location_shift": 0.0, "ensemble_location_shift_disengagement": 1.0})
    p_dis = skill.redecide(wide, per_kind)["probability_below"]
    p_eng = skill.redecide({**wide, "kind": "engage"}, per_kind)["probability_below"]
    assert p_dis > p_eng
    assert p_eng == pytest.approx(skill.redecide(wide, cfg, shift=0.0)["probability_below"])
    assert per_kind.location_shift(True) == 1.0 and per_kind.location_shift(False) == 0.0
    assert cfg.location_shift(True) == cfg.ensemble_location_shift  # negative: one delta for both


def test_files_sha_ignores_provenance_notes_but_not_values(tmp_path):
    import yaml

    from blade_strike_ros.resources import resolve_resource

    cfg = skill._config()
    rotor = yaml.safe_load(resolve_resource(cfg.rotor_file).read_text())
    ship = str(resolve_resource(cfg.ship_file))
    reworded = tmp_path / "reworded.yaml"
    rotor["rotor"]["rotation"]["note"] = "another note"
    reworded.write_text(yaml.safe_dump(rotor))
    assert skill.files_sha((reworded, ship)) == skill.files_sha()
    rotor["rotor"]["radius_m"]["value"] = 7.8
    changed = tmp_path / "changed.yaml"
    changed.write_text(yaml.safe_dump(rotor))
    assert skill.files_sha((changed, ship)) != skill.files_sha()


def test_member_laws_share_the_state_and_the_oracle_continues_the_truths_processes():
    case = skill.SkillCase("engage", 90.0, -10.0, 26.0, 0.15, 0.0, 9.0, 1051)
    row = skill.member_laws(case, members=4)
    assert all(len(row[law]) == 4 for law in skill.MEMBER_LAWS)
    # the oracle starts at the truth's own wind sample, and the truth is run_case's
    assert row["oracle_start_err"] < 1e-9
    assert row["truth"] == skill.run_case(case)["truth_min_clearance_m"]
    s = skill.member_law_summary([row], "O", "engage")
    x = [max(v, 0.0) for v in row["O"]]
    assert s["cases"] == 1 and s["mean"] == pytest.approx(sum(x) / 4)
    assert s["contact"] == pytest.approx(sum(v <= 0.0 for v in x) / 4)
    assert skill.member_law_summary([row], "O", "disengage") == {}


def _spread_row(name, centre, truth, offset_kn=-10.0):
    members = [centre, centre - 0.2, centre + 0.2, centre - 0.1, centre + 0.1, centre - 0.15,
               centre + 0.15, centre]
    return {**_member_row(members, truth), "case": name, "intensity": 0.15, "offset_kn": offset_kn}


def test_risk_trade_off_moves_each_case_where_its_probability_crosses_the_level():
    """Lowering max_risk = decision_quantile: a case below the criterion stops being a missed alarm,
    and a safe case becomes a false alarm, exactly when the level drops below its P (the two
    ensemble tests are one), while P and so the Brier score stay."""
    cfg = skill._config()
    rows = [_spread_row("miss", 0.50, 0.10), _spread_row("near", 0.55, 0.15),
            _spread_row("safe", 0.60, 0.60), _spread_row("far", 0.70, 0.90, offset_kn=-5.0)]
    p = {r["case"]: skill.redecide(r, cfg)["probability_below"] for r in rows}
    levels = (0.1, 0.07, 0.05, 0.04, 0.03, 0.01)
    # the rows straddle the levels (else the test would not test the crossing)
    assert 0.07 < p["miss"] < 0.1 and 0.04 < p["near"] < 0.05 and 0.03 < p["safe"] < 0.04
    out = skill.risk_trade_off(rows, cfg, levels)
    assert [t["level"] for t in out] == list(levels)
    for t in out:
        lv = t["level"]
        assert t["missed"] == sum(p[c] <= lv for c in ("miss", "near"))
        assert t["false"] == sum(p[c] > lv for c in ("safe", "far"))
        assert {c for c, *_ in t["missed_cases"]} == {c for c in ("miss", "near") if p[c] <= lv}
        assert (t["truly_safe"], t["band"]) == (2, 3)
        assert t["brier"] == pytest.approx(out[0]["brier"])
        assert t["expected_missed"] == pytest.approx(sum(v for v in p.values() if v <= lv))
    # availability (GO) and the goal band's GO/CAUTION only fall as the level drops
    assert all(a["go_of_safe"] >= b["go_of_safe"] and a["band_go"] >= b["band_go"]
               for a, b in zip(out, out[1:]))
    assert out[0]["band_go"] == 3 and out[-1]["go_of_safe"] < out[0]["go_of_safe"]
    with pytest.raises(ValueError, match="level"):
        skill.risk_trade_off(rows, cfg, (0.6,))
