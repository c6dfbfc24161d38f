"""The reduced member in the advisor's look-ahead (``lookahead_member_model``): the live-state map
onto the reduced modes (model/member_models.py), the adapter's choice of members, the names in
the outputs, and the study's bars (validation/member_lookahead.py).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from blade_strike_ros.advisory.config import AdvisorConfig
from blade_strike_ros.advisory.ensemble import EnsembleRequest, run_ensemble
from blade_strike_ros.advisory.inputs import RotorSample, ShipMotionSample, WindSample
from blade_strike_ros.advisory.lookahead import ModelInputs
from blade_strike_ros.advisory.model_adapter import SimulatorModel
from blade_strike_ros.advisory.phase import RotorPhase
from blade_strike_ros.advisory.statistics import StatisticsSnapshot, WindEstimate
from blade_strike_ros.advisory.values import ensemble_values
from blade_strike_ros.errors import ConfigError
from blade_strike_ros.model.dynamics import SimulationSettings, build_modal_system
from blade_strike_ros.model.environment import WindOverDeck
from blade_strike_ros.model.member_models import (
    basis_maps,
    dropped_tip_deflection_m,
    map_state,
    member_simulator,
)
from blade_strike_ros.model.rotor_config import load_rotor_config
from blade_strike_ros.model.simulator import BladeStrikeSimulator, RotorInputs
from blade_strike_ros.validation import member_lookahead as ml

SYNC = AdvisorConfig(lookahead_in_process=False)


def _inputs(omega: float, wind: tuple[float, float, float]) -> ModelInputs:
    return ModelInputs(RotorSample(omega, None), ShipMotionSample(0.0, 0.0), WindSample(*wind))


def _live_run_up(sim: BladeStrikeSimulator, seconds: float, wind: WindOverDeck) -> None:
    """Advance ``sim`` ``seconds`` into the standard run-up in steady ``wind`` (live stepping)."""
    from blade_strike_ros.model.profiles import run_up_fraction

    omega0 = sim.rotor.nominal_rotor_speed_rad_s
    for i in range(1, round(seconds / 0.05) + 1):
        sim.advance(0.05, RotorInputs(omega_rad_s=float(omega0 * run_up_fraction(0.05 * i)), wind=wind))


def test_the_reduced_mode_sets_are_the_leading_full_modes_and_the_map_keeps_their_coordinates(h46_path):
    sim = BladeStrikeSimulator(load_rotor_config(h46_path))
    reduced, used = member_simulator(sim, "reduced")
    assert used == "reduced"
    t, c = basis_maps(sim.system, reduced.system)
    for b in range(len(sim.bases)):
        assert np.allclose(t[b], np.eye(8, 12), atol=1e-9) and np.allclose(c[b], 0.0, atol=1e-12)
    _live_run_up(sim, 3.0, WindOverDeck(20.0, math.radians(90.0)))  # blades on the droop stops, moving
    st = sim.state
    mapped = map_state(st, sim.system, reduced.system)
    assert np.allclose(mapped.eta, st.eta[:, :8], atol=1e-12)
    assert np.allclose(mapped.eta_dot, st.eta_dot[:, :8], atol=1e-12)
    assert np.array_equal(mapped.basis, st.basis) and mapped.time_s == st.time_s
    assert mapped.omega_rad_s == st.omega_rad_s and mapped.azimuth_rad == st.azimuth_rad
    assert np.array_equal(mapped.stops.contact, st.stops.contact)
    assert mapped.aero_state.shape == (sim.n_blades, 8)  # quasi-steady: a fresh state on 8 stations
    # what the map drops is exactly the tip displacement of modes 9-12 (independent sum)
    expected = np.einsum("bk,bk->b", sim.system.tip[st.basis][:, 8:], st.eta[:, 8:])
    assert np.allclose(dropped_tip_deflection_m(st, sim.system, reduced.system), expected, atol=1e-12)
    assert mapped.eta is not st.eta and mapped.stops is not st.stops  # an independent copy


def test_a_map_onto_modes_that_are_not_nested_is_refused(h46_path):
    rotor = load_rotor_config(h46_path)
    full = build_modal_system(rotor, SimulationSettings())
    other = build_modal_system(rotor, SimulationSettings(n_modes=8, dt_s=0.002, modes_reference_omega_fraction=1.0))
    with pytest.raises(ConfigError, match="state map: mode set 0 of the target is not the leading 8 modes"):
        basis_maps(full, other)
    more = build_modal_system(rotor, SimulationSettings(n_modes=14, dt_s=1e-3))
    with pytest.raises(ConfigError, match="not the leading 14 modes of the source's 12"):
        basis_maps(full, more)


def test_the_adapter_runs_reduced_members_where_validated_and_names_the_parameter_otherwise():
    model = SimulatorModel(SYNC)
    assert SYNC.lookahead_member_model == "auto"
    for phase in RotorPhase:
        assert model.member_model_for(phase) == "reduced"
    assert SimulatorModel(SYNC.with_values({"lookahead_member_model": "full"})).member_model_for(
        RotorPhase.STOPPED) == "full"
    linear = SYNC.with_values({"aero_model": "quasi-steady-linear"})
    assert SimulatorModel(linear).member_model_for(RotorPhase.STOPPED) == "full"  # auto: not validated
    with pytest.raises(ConfigError, match="lookahead_member_model: 'reduced' is not validated for aero model"):
        SimulatorModel(linear.with_values({"lookahead_member_model": "reduced"}))
    lb = SYNC.with_values({"aero_model": "leishman-beddoes"})
    lb_model = SimulatorModel(lb)  # auto: reduced from rest (validated), full from the live state (not)
    assert lb_model.member_model_for(RotorPhase.STOPPED) == "reduced"
    assert lb_model.member_model_for(RotorPhase.ENGAGING) == "full"
    assert lb_model.members_start(RotorPhase.AT_SPEED, _inputs(27.6, (0.0, 5.0, 0.0)))[2] == "full"
    with pytest.raises(ConfigError, match="not validated for look-aheads from the live state with aero model "
                                          "'leishman-beddoes'"):
        SimulatorModel(lb.with_values({"lookahead_member_model": "reduced"}))
    with pytest.raises(ConfigError, match="lookahead_member_model: expected one of 'auto', 'full', 'reduced'"):
        SYNC.with_values({"lookahead_member_model": "half"})


def _request(members: int = 2) -> EnsembleRequest:
    wind = WindEstimate(samples=200, span_s=20.0, mean_m_s=(0.0, 18.0, 0.0), mean_stderr_m_s=(0.4, 0.4, 0.2),
                        sigma_m_s=(1.5, 1.5, 0.75), sigma_stderr_m_s=(0.2, 0.2, 0.1), time_scale_s=2.0,
                        direction_spread_rad=0.05, posterior=(None, None, None))
    return EnsembleRequest(statistics=StatisticsSnapshot(t_s=0.0, wind=wind, roll=None), start_time_s=0.0,
                           members=members, seed=3, criterion_m=0.2032, max_risk=0.1, quantile=0.1,
                           extension_branches=1)


def test_reduced_look_ahead_members_match_full_ones_from_rest_and_from_the_live_state():
    """Independent check: the same members on the full model (12 modes, 2 ms, 16 stations)."""
    full_cfg = SYNC.with_values({"lookahead_member_model": "full"})
    for phase, seconds in ((RotorPhase.STOPPED, 0.0), (RotorPhase.ENGAGING, 3.0)):
        live = SimulatorModel(SYNC)
        wind = (0.0, 18.0, 0.0)
        omega = 0.0
        if seconds:
            from blade_strike_ros.model.profiles import run_up_fraction

            for i in range(1, round(seconds / 0.05) + 1):
                omega = float(live.nominal_rotor_speed_rad_s * run_up_fraction(0.05 * i))
                live.advance(0.05, _inputs(omega, wind))
        inputs = _inputs(omega, wind)
        reduced = run_ensemble(live.copy(), phase, inputs, _request())
        full = run_ensemble(SimulatorModel(full_cfg, _sim=live.sim.copy(), _rotor=live.rotor, _ship=live.ship,
                                           _templates=live._templates), phase, inputs, _request())
        assert reduced.ensemble.member_model == "reduced" and full.ensemble.member_model == "full"
        diff = np.abs(np.subtract(reduced.ensemble.member_clearances_m, full.ensemble.member_clearances_m))
        assert np.all(diff < 0.01), (phase, diff)  # the reduced member's 1-cm bar
        assert diff.max() > 0.0  # really another model
        assert ensemble_values(reduced.ensemble, True)["ensemble_member_model"] == "reduced"


def _row(full_verdict: str, reduced_verdict: str, shift_m: float = 0.0) -> dict:
    base = {"cpu_s": 1.0, "quantile_m": 0.5, "probability": 0.05, "members_m": [0.6, 0.5], "branches_m": [[0.4]]}
    reduced = dict(base, cpu_s=0.4, quantile_m=0.5 + shift_m, members_m=[0.6 + shift_m, 0.5], verdict=reduced_verdict)
    return {"situation": {"case": "c", "kind": "engage", "start": "from rest"}, "dropped_tip_m": 0.0,
            "full": dict(base, verdict=full_verdict), "reduced": reduced}


def test_the_studys_bars_fail_a_gained_go_and_a_member_over_one_centimetre():
    ok = ml.compare(_row("GO", "GO", 0.004))
    assert ok["pass"] and ok["member_m"] == pytest.approx(0.004) and ok["runs"] == 3
    assert ok["cpu_ratio"] == pytest.approx(2.5)
    assert not ml.compare(_row("CAUTION", "GO"))["pass"]  # never a GO the full members do not give
    lost = ml.compare(_row("GO", "CAUTION"))
    assert lost["pass"] and lost["lost_go"]  # counted against the lost-GO share per start kind
    assert not ml.compare(_row("GO", "GO", 0.011))["pass"]
    rows = [_row("GO", "GO")] * 19 + [_row("GO", "CAUTION")]
    assert ml.start_kind_passes(rows)["engage, from rest"]  # 1 of 20 = 5 %
    assert not ml.start_kind_passes(rows + [_row("GO", "CAUTION")])["engage, from rest"]
    text = ml.section_markdown({"rows": [_row("GO", "GO")], "wall_s": 1.0})
    assert ("| first (roll 3 deg) | revised | engage, from rest | 1 | 3 | 0.0 | 0.0 | 0.000 | 0 | 0.00 | 0 / 0 "
            "| 1/1 | 2.50 | yes |") in text


def test_the_revised_bar_limits_at_contact_but_fails_a_run_at_contact_in_one_model_only():
    deep = _row("NO-GO", "NO-GO")
    deep["full"]["branches_m"], deep["reduced"]["branches_m"] = [[-91.5]], [[-93.5]]  # both flapped to the ground
    assert not ml.compare(deep, revised=False)["pass"]  # the first bar: 2 m apart
    assert ml.compare(deep)["pass"] and ml.compare(deep)["member_m"] == 0.0  # limited at contact: the same
    split = _row("NO-GO", "NO-GO")
    split["full"]["branches_m"], split["reduced"]["branches_m"] = [[-0.004]], [[0.004]]
    got = ml.compare(split)
    assert got["contact_disagreements"] == 1 and not got["pass"]  # within 1 cm, but one at contact only
    second = dict(_row("GO", "GO", 0.02), set="second")
    assert ml.deciding_rows([_row("GO", "GO"), second]) == [second]
    assert not ml.start_kind_passes(ml.deciding_rows([_row("GO", "GO"), second]))["engage, from rest"]


def test_skill_studies_stored_with_full_members_stay_shown_and_new_runs_are_keyed_apart(tmp_path):
    import json

    from blade_strike_ros.validation import skill

    full = skill.fingerprint(kind="engage", member_model="full")
    shipped = skill.fingerprint(kind="engage")
    assert full != shipped  # a rerun with the reduced look-ahead member is another cache entry
    assert skill.LEGACY_DEFAULTS["lookahead_member_model"] == "full"  # = the advisor before the parameter
    path = tmp_path / "study.jsonl"
    path.write_text("".join(json.dumps({"case": c, "kind": "engage", "fingerprint": fp}) + "\n"
                            for c, fp in (("a", full), ("b", shipped), ("c", "0123456789ab"))))
    assert set(skill._load_cache(path, skill._study_fingerprints())) == {"a", "b"}
    assert set(skill._load_cache(path, skill._fingerprints())) == {"b"}  # a resume takes only its own


def test_a_sector_switch_builds_the_reduced_members_of_its_airwake_on_the_live_loop(tmp_path):
    import yaml

    from blade_strike_ros.model.ship_config import DEFAULT_SHIP_FILE
    from blade_strike_ros.resources import resolve_resource

    data = yaml.safe_load(resolve_resource(DEFAULT_SHIP_FILE).read_text())
    data["airwake"]["sectors"] = [{"from_deg": 60, "to_deg": 120, "gust_model": "linear", "kappa_vert": 0.25}]
    path = tmp_path / "sectors.yaml"
    path.write_text(yaml.safe_dump(data))
    model = SimulatorModel(SYNC.with_values({"ship_file": str(path)}))
    model.advance(0.1, _inputs(0.0, (0.0, 10.0, 0.0)))  # from starboard: the linear sector
    gust = model.sim.settings.gust
    assert gust.kind == "linear" and ("members", gust) in model._templates
    start, _, used = model.copy().members_start(RotorPhase.STOPPED, _inputs(0.0, (0.0, 10.0, 0.0)))
    assert used == "reduced" and start.settings.gust == gust and start.settings.n_modes == 8


def test_withheld_advice_is_sorted_by_the_rule_that_decided_it():
    from blade_strike_ros.validation import skill

    rows = [{"advice": "GO", "advice_reason": "ok"},
            {"advice": "NO-GO", "advice_reason": "P(clearance < criterion 0.2032 m) = 0.208 > max_risk 0.1"},
            {"advice": "NO-GO", "advice_reason": "predicted clearance 0.1 m < criterion 0.2032 m"},
            {"advice": "STALE", "advice_reason": "statistics: wind history 12.0 s < min_history_s 20 s"},
            {"advice": "STALE", "advice_reason": "input wind stale"}]
    assert skill.withheld_reasons(rows) == {"P > max_risk": 1, "quantile < criterion": 1, "history": 1, "other": 1}
    assert skill.goal_band_row({"intensity": 0.15, "offset_kn": -10.0})
    assert not skill.goal_band_row({"intensity": 0.25, "offset_kn": -10.0})
    assert not skill.goal_band_row({"intensity": 0.15, "offset_kn": -5.0})
