"""The rotation-sense check against Fig. 7 (validation/rotation_sense.py) and the three H-46 files of issue 13.

- ``config/h46_paper.yaml``: the paper configuration (ccw, the paper's psi_wod), every comparison with the paper;
- ``config/h46.yaml``: the shipped aircraft, the same rotor in cw with the same calibration;
- ``config/h46_cw.yaml``: reading A, cw with Fig. 7 read in our convention (its own strike deflection).
"""

from __future__ import annotations

import shutil

import numpy as np
import pytest
import yaml

from blade_strike_ros.model.rotor_config import load_rotor_config
from blade_strike_ros.plots.envelope_image import BASELINE_ENVELOPE_FILE, load_envelope_file
from blade_strike_ros.validation.rotation_sense import (
    fig7_target_kn,
    grid_directions_deg,
    limits_at_strike_kn,
    mirrored_limits_kn,
    other_sense,
    rotation_sense_lines,
    score_senses,
    write_product_envelope,
)
from blade_strike_ros.validation.strike_fit import fit_strike_deflection

SHIPPED, PAPER, READING_A = "config/h46.yaml", "config/h46_paper.yaml", "config/h46_cw.yaml"
PAPER_SWEEP = "docs/data/baseline_envelope.csv"  # the studies' baseline, run in the paper configuration


def _yaml(path: str) -> dict:
    with open(path) as handle:
        return yaml.safe_load(handle)


def test_fig7_targets_follow_the_papers_words():
    assert [fig7_target_kn(d) for d in (0, 45, 60, 75, 90, 150, 180, 210, 330, 345, 405)] == [
        35, 40, 40, 40, 35, 35, 30, 30, 30, 30, 40]


def test_mirror_maps_psi_to_minus_psi_and_needs_a_symmetric_grid():
    deg = np.arange(0.0, 360.0, 90.0)
    assert mirrored_limits_kn(deg, np.array([1.0, 2.0, 3.0, 4.0])).tolist() == [1.0, 4.0, 3.0, 2.0]
    with pytest.raises(ValueError, match="symmetric"):
        mirrored_limits_kn(np.array([0.0, 90.0]), np.array([1.0, 2.0]))
    assert other_sense("cw") == "ccw" and other_sense("ccw") == "cw"


def test_paper_sweep_scored_both_ways():
    paper, shipped, reading_a = (load_rotor_config(f) for f in (PAPER, SHIPPED, READING_A))
    assert (paper.rotation, shipped.rotation, reading_a.rotation) == ("ccw", "cw", "cw")
    strike = paper.strike.strike_tip_deflection_m
    assert shipped.strike.strike_tip_deflection_m == strike  # the calibration is applied, not redone
    env = load_envelope_file(PAPER_SWEEP, criterion_m=0.2032)
    ccw, cw_same, cw_a = score_senses(env, strike, "ccw", reading_a.strike.strike_tip_deflection_m)
    assert (ccw.sense, cw_same.sense, cw_a.sense) == ("ccw", "cw", "cw")
    deg = grid_directions_deg(env)
    # at the same strike deflection the cw limits are the ccw ones mirrored ...
    assert list(cw_same.limits_kn) == mirrored_limits_kn(deg, np.array(ccw.limits_kn)).tolist()
    # ... and those of the shipped cw sweep itself (config/envelopes/baseline.csv, run in cw)
    product = load_envelope_file(BASELINE_ENVELOPE_FILE, criterion_m=0.2032)
    assert list(cw_same.limits_kn) == limits_at_strike_kn(product, strike).tolist()
    # the limits at the file's strike are the sweep's own safe flags (it was judged with that strike)
    assert np.array_equal(np.array(ccw.limits_kn),
                          np.nan_to_num(env.max_safe_speeds_m_s() / 0.514444, nan=5.0).round(3))
    targets = np.array([fig7_target_kn(d) for d in deg])
    assert ccw.rms_kn == pytest.approx(float(np.sqrt(np.mean((np.array(ccw.limits_kn) - targets) ** 2))))
    # each file's strike sits in its own Fig. 7 interval, chosen there by the rule of validation/strike_fit.py
    lo, hi = ccw.strike_interval_m
    assert lo < strike <= hi
    lo, hi = cw_a.strike_interval_m
    assert lo < cw_a.strike_m <= hi
    assert cw_a.strike_m == pytest.approx(fit_strike_deflection(env, mirror=True).strike_m, abs=1e-9)
    assert all(s.limits_kn[i] == 40.0 for s in (ccw, cw_a) for i, d in enumerate(deg) if 45 <= d <= 75)
    # without a given strike the other sense gets the rule's value, the same as the file's
    _, _, ruled = score_senses(env, strike, "ccw")
    assert ruled.strike_m == pytest.approx(cw_a.strike_m, abs=1e-9)
    text = "\n".join(rotation_sense_lines(env, strike, "ccw", cw_a.strike_m))
    for s in (ccw, cw_same, cw_a):
        assert f"| {s.sense} | {s.strike_m:.3f} | {s.rms_kn:.1f} |" in text
    assert "**paper configuration**" in text and "**Reading A**" in text


def test_a_reduced_grid_is_said_not_scored():
    env = load_envelope_file(PAPER_SWEEP, criterion_m=0.2032)
    from blade_strike_ros.analysis.envelope import envelope_from_cases

    port_only = envelope_from_cases([c for c in env.cases if c.direction_rad > np.radians(200)], 0.2032)
    lines = rotation_sense_lines(port_only, 2.13, "ccw")
    assert any(line.startswith("Not scored on this grid:") for line in lines)


def test_the_three_files_differ_only_where_they_should():
    shipped, paper, reading_a = (_yaml(f) for f in (SHIPPED, PAPER, READING_A))
    assert shipped["rotor"]["rotation"]["value"] == "cw" and shipped["rotor"]["rotation"]["source"] == "public"
    note = shipped["rotor"]["rotation"]["note"]
    assert "Zilliac and Long" in note and "20020073383" in note and "config/h46_paper.yaml" in note
    assert paper["rotor"]["rotation"]["value"] == "ccw"
    assert shipped["name"] == paper["name"]  # keeps the stored studies' case ids valid
    for data in (shipped, paper, reading_a):
        data.pop("name")
        data["rotor"].pop("rotation")
        data["strike"]["strike_tip_deflection_m"].pop("note")
    strike_a = reading_a["strike"].pop("strike_tip_deflection_m")
    assert shipped == paper  # the paper configuration is the shipped rotor in ccw
    shipped["strike"].pop("strike_tip_deflection_m")
    assert shipped == reading_a and strike_a["value"] != 2.13  # reading A: only its strike deflection


def test_product_envelope_is_rewritten_from_its_own_rows(tmp_path):
    """write_product_envelope reuses the stored rows of its setup and drops any others."""
    out = tmp_path / "baseline.csv"
    shutil.copyfile(BASELINE_ENVELOPE_FILE, out)
    with out.open("a") as handle:  # a stale row of another setup must not survive
        handle.write(open(PAPER_SWEEP).read().splitlines()[1] + "\n")
    envelope = write_product_envelope(SHIPPED, out)
    assert out.read_text() == open(BASELINE_ENVELOPE_FILE).read()
    assert len(envelope.cases) == 11 * 24
