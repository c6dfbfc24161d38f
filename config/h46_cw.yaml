# READING A (an alternative, not the shipped default): config/h46.yaml (cw) with the strike deflection
# recalibrated to Fig. 7 read in OUR direction convention (psi_wod clockwise from the bow, 90 deg =
# starboard) instead of in the paper configuration. Everything else is config/h46.yaml's
# (test/test_rotation_sense_fig7.py checks it). Kept with its calibration (docs/data/cw/) and skill
# cases (docs/data/cw/skill_cases.jsonl) for comparison: docs/studies.md, rotation sense.
# Representative H-46 Sea Knight aft-rotor blade (docs/design.md, "Rotor model data").
#
# The paper's H-46 property tables (its Ref. 7) are not public. Every value is tagged:
#   paper              - stated in Keller & Smith (the seed paper)
#   public             - public specifications of the CH-46 (radius, chord, speed, airfoil)
#   assumed/calibrated - our assumption, with what it was calibrated to in `note`
# SI units throughout; angles in degrees in this file.
name: H-46 aft rotor (representative), clockwise, reading A (Fig. 7 in the ship frame; not the shipped default)
rotor:
  number_of_blades: {value: 3, source: public}
  rotation: {value: cw, source: public,
             note: "clockwise seen from above (Zilliac and Long, 'Modeling of H-46 Tip Strikes', AHS 55th Annual Forum, 1999 (NASA NTRS 20020073383, https://ntrs.nasa.gov/citations/20020073383): 'The H-46 rear rotor rotates clockwise (opposite to that of most single rotor helicopters in the U.S.)' - quoted from that paper in a public source file (us_ch46_seaknight.js, code index); the primary was not opened here, and no source found says ccw). Reading A: Fig. 7 read in our direction convention; the shipped config/h46.yaml is the same cw rotor with the paper-configuration calibration (docs/studies.md, rotation sense)"}
  nominal_rotor_speed_rad_s: {value: 27.646, source: public, note: "264 rpm"}
  radius_m: {value: 7.772, source: public, note: "25.5 ft"}
  hinge_offset_m: {value: 0.19, source: assumed/calibrated,
                   note: "about 2.4 % R; puts the first hinged flap mode just above 1/rev (1.02/rev)"}
  retention_radius_m: {value: 0.9, source: assumed/calibrated,
                       note: "two-pin retention where the static test clamps the blade"}
  droop_stop_speed_rad_s: {value: 16.588, source: assumed/calibrated,
                           note: "Omega_DS = 60 % of Omega_0; stops extended below it. Chosen so that in calm air the gravity coning at Omega_DS (-0.46 deg) is above the -0.54 deg droop-stop angle, or the stop could never extend on run-down (paper, conclusion 5)"}
blade:
  number_of_elements: {value: 12, source: paper}
  chord_m: {value: 0.4636, source: public, note: "18.25 in"}
  airfoil: naca0012            # public (modified NACA 0012 family)
  linear_twist_deg: {value: -4.0, source: assumed/calibrated,
                     note: "linear from hinge to tip, collective referenced at the hinge; gives near-zero thrust at the standard controls, as the paper assumes"}
  # Span-wise properties. Shapes are assumed (heavy, stiff root fitting; uniform spar; tip
  # weight). The span flap stiffness was calibrated so that the blade clamped at the
  # retention deflects 15.3 in (0.3886 m) at the tip under its own weight, the paper's value
  # (within 2.6 % of the Boeing test average).
  properties:
    source: assumed/calibrated
    radius_m:               [0.19,   0.60,   0.90,   1.50,   3.00,   5.00,   7.00,   7.45,   7.772]
    mass_kg_m:              [35.0,   35.0,   14.0,   8.2,    8.2,    8.2,    8.2,    14.0,   14.0]
    flap_stiffness_n_m2:    [4.0e6,  4.0e6,  1.0e6,  4.8167e+4, 4.8167e+4, 4.8167e+4, 4.8167e+4, 4.8167e+4, 4.8167e+4]
    torsion_stiffness_n_m2: [1.0e6,  1.0e6,  4.0e5,  1.5e5,  1.5e5,  1.5e5,  1.5e5,  1.5e5,  1.5e5]
    torsional_inertia_kg_m: [0.40,   0.40,   0.20,   0.12,   0.12,   0.12,   0.12,   0.16,   0.16]
    cg_offset_m:            [0.0,    0.0,    0.0,    0.0,    0.0,    0.0,    0.0,    0.0,    0.0]
hinge:
  droop_stop_angle_deg: {value: -0.54, source: paper}
  flap_stop_angle_deg: {value: 1.5, source: paper}
  stop_stiffness_n_m_rad: {value: 3.8505e+7, source: paper, note: "K_beta = 2.84e7 ft-lb/rad"}
  flap_damper_n_m_s_rad: {value: 0.0, source: paper,
                          note: "no damper on the H-46; 5x lead-lag damper = 17,500 ft-lb/(rad/s) = 23,727 N m s/rad"}
  pitch_link_stiffness_n_m_rad: {value: 3.3479e+4, source: assumed/calibrated,
                                 note: "first torsion mode near 5.5/rev at Omega_0"}
controls:
  collective_deg: {value: 3.0, source: paper, note: "standard control inputs"}
  longitudinal_cyclic_deg: {value: 2.5, source: paper}
  lateral_cyclic_deg: {value: 0.0693, source: paper}
strike:
  strike_tip_deflection_m: {value: 2.268, source: assumed/calibrated,
                            note: "downward tip deflection at which a blade touches the fuselage (tunnel), calibrated to the paper's Fig. 7 read in our convention (reading A) by the rule of config/h46_paper.yaml (validation/strike_fit.py, session 11; `python -m blade_strike_ros.validation.strike_fit --config config/h46_paper.yaml --mirror --compare config/h46_cw.yaml`): inside the interval (2.259, 2.417] m that makes WOD 45-75 deg safe to 40 kn and unsafe at 45 kn with the 8-in criterion (the cw rotor at 45-75 deg is the ccw sweep at 285-315 deg), 2.268 m minimises the RMS over the 24 directions of the highest safe speed against Fig. 7's words: 6.37 kn, every value in (2.259, 2.276] m giving the same envelope. Before: 2.338 m, the middle of the interval (session 10; RMS 8.48 kn), and 2.371 m before the reversed-flow fix (validation/rotation_sense.py, docs/studies.md)"}
  clearance_criterion_m: {value: 0.2032, source: paper, note: "8 in"}
  azimuth_window_deg: {value: [150.0, 210.0], source: assumed/calibrated,
                       note: "synchronisation-shaft tunnel forward of the aft hub (psi = 180 deg is forward)"}
environment:
  gravity_m_s2: {value: 9.80665, source: public}
  air_density_kg_m3: {value: 1.225, source: public, note: "ISA sea level"}
  speed_of_sound_m_s: {value: 340.3, source: public}
