# Parameters of the blade_strike_ros advisor node (ros2 params-file format).
#   ros2 run blade_strike_ros advisor --ros-args --params-file config/advisor.yaml
# Units are SI and in the names. Ranges are enforced when set (see README, "Parameters").
advisor:
  ros__parameters:
    rotor_file: config/h46.yaml        # read-only; path or relative to the package share dir
    aero_model: quasi-steady-nonlinear # read-only; quasi-steady-linear | quasi-steady-nonlinear | leishman-beddoes
    ship_file: config/ships/baseline.yaml  # read-only; airwake (gust model), hub height (eq. 9), anemometer
    gust_model: ship                   # read-only; ship (the ship file's airwake) | none | uniform | linear | step
    modal_swapping: true               # read-only; cantilevered modes while on a stop (eq. 16)
    n_modes: 12                        # read-only; [1, 20]
    dt_s: 0.0                          # read-only; model time step [0, 0.02] s; 0 = automatic (2 ms, or less where RK4 needs it)
    update_rate_hz: 50.0               # real-time model update [1, 500] Hz
    publish_rate_hz: 10.0              # tip clearance + advisory [0.5, 100] Hz
    marker_rate_hz: 5.0                # blade markers [0.1, 30] Hz
    input_timeout_s: 0.5               # older input = stale [0.02, 10] s
    stamp_tolerance_s: 0.5             # header.stamp later than the receive time by more = rejected [0, 60] s
    stuck_timeout_s: 3.0               # identical IMU/wind value this long = stuck; 0 = off [0, 120] s
    recovery_s: 0.5                    # inputs valid this long before leaving STALE [0, 10] s
    clearance_criterion_m: -1.0        # NO-GO below [m]; negative = rotor file's criterion (0.2032 m) [-1, 5]
    caution_margin_m: 0.1016           # CAUTION band above the criterion [0, 5] m
    lookahead_period_s: 8.0            # a look-ahead (the whole ensemble) starts this often, and must finish within it (else no GO) [0.1, 120] s
    prediction_timeout_s: 16.0         # older predictions are not used [0.1, 600] s; >= 2 lookahead_period_s
    max_lag_s: 0.5                     # lag behind real time: STALE, the model skips ahead [0.001, 60] s
    max_step_s: 0.25                   # longest model interval per update tick [0.001, 5] s
    lookahead_in_process: true         # read-only; look-ahead in a worker process (else a thread)
    lookahead_mode: ensemble           # ensemble | mean-wind | single-sample (held last samples, no history)
    ensemble_members: 8                # members N of the ensemble look-ahead, member 0 = mean wind [2, 256]
    lookahead_member_model: auto       # read-only; members' model: auto (the validated reduced member where it applies, else full) | full | reduced (docs/validation.md)
    ensemble_parameter_draws: point    # point (mean, sigma about the estimates, T held) | posterior (mean, sigma, T per axis from the window's posterior; docs/skill.md)
    ensemble_member_sampling: antithetic  # independent | antithetic (pairs of members with mirrored gusts and mean/sigma offsets, mean offsets stratified; docs/skill.md)
    ensemble_member_start: stationary  # stationary (a fresh stationary draw) | present (each member's gusts continue from the newest wind sample; docs/skill.md: measured, not shipped)
    max_risk: 0.04                     # GO only if P(clearance < criterion) <= this [0, 0.5]
    decision_quantile: 0.04            # quantile of the members' minimum clearance decided on and published [0, 0.5]
    ensemble_tail: student-t           # student-t (predictive t of the member minima) | count ((k + 1/2) / (N + 1), empirical quantile)
    ensemble_spread_inflation: 1.0     # lambda on the predictive spread (student-t) [1, 5]; docs/skill.md says how it was chosen
    ensemble_location_shift: 0.11      # delta: predictive location down by delta member sd (student-t) [0, 3]; fitted on the odd-seed skill cases (docs/skill.md)
    ensemble_location_shift_disengagement: -1.0  # delta of disengagement look-aheads; negative = ensemble_location_shift for both kinds [-1, 3]
    droop_extension_branches: 4        # disengagement: each random member splits droop_extension_branch_lead_s before Omega_DS into this many branches (its own wind + fresh gusts); 1 = no split (docs/skill.md) [1, 32]
    droop_extension_branch_lead_s: 2.0 # how long before Omega falls below Omega_DS the members split [0, 30] s
    droop_extension_guard_rev: 0.0     # > 0: a member whose droop stop waited longer than this many revolutions at Omega_DS counts as a possible strike; 0 = off (docs/skill.md) [0, 20]
    min_history_s: 20.0                # wind + roll history before any GO [5, 600] s (earlier: only a mean-wind NO-GO)
    statistics_window_s: 120.0         # sliding window of the wind/roll statistics [10, 3600] s
    ensemble_seed: 0                   # seed of the ensemble draws, mixed with the look-ahead index and the estimates [0, 2147483647]
    frame_id: rotor_hub                # frame of blade_strike/blade_markers
    record_path: ""                    # NAME.mcap: one MCAP file; a path without .mcap: a rosbag2 directory (metadata.yaml); empty = off
    envelope_file: config/envelopes/baseline.csv  # read-only; envelope on blade_strike/envelope_image; "" = no image
    envelope_image_rate_hz: 1.0        # read-only; envelope image rate [0.1, 10] Hz
    foxglove_port: 0                   # read-only; Foxglove WebSocket server port [0, 65535]; 0 = off
    foxglove_host: 127.0.0.1           # read-only; interface of the Foxglove server; 0.0.0.0 = every interface
