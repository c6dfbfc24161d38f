"""Advisor configuration: the parameter table (names, types, ranges) and its validation.

The node declares one ROS parameter per :data:`PARAMETER_SPECS` entry, with the same range
in its descriptor; offline replay builds the same :class:`AdvisorConfig` from a parameter
file. Both go through :func:`validate_parameter`, so a bad value gets the same message
(field, unit, expected range) everywhere.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

import yaml

from blade_strike_ros.advisory.ensemble import MEMBER_START
from blade_strike_ros.advisory.tail import MEMBER_SAMPLING, TAIL_METHODS
from blade_strike_ros.errors import ConfigError
from blade_strike_ros.model.aero import AERO_MODELS  # re-exported
from blade_strike_ros.model.environment import GUST_MODELS  # re-exported
from blade_strike_ros.model.member_models import MEMBER_MODEL_CHOICES

#: Values of the ``gust_model`` parameter: the ship file's airwake, or one model for every wind.
GUST_CHOICES: tuple[str, ...] = ("ship", *GUST_MODELS)


@dataclass(frozen=True)
class ParameterSpec:
    """One advisor parameter.

    Attributes
    ----------
    name
        Parameter name (snake_case, unit suffix).
    kind
        ``"double"``, ``"integer"``, ``"bool"`` or ``"string"``.
    default
        Default value.
    description
        One line for the descriptor and the README.
    minimum, maximum
        Inclusive range for numbers.
    choices
        Allowed strings, if restricted.
    read_only
        Fixed after start-up (changes the model structure).
    """

    name: str
    kind: str
    default: Any
    description: str
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[str, ...] | None = None
    read_only: bool = False

    def expected(self) -> str:
        """Human-readable expected range."""
        if self.choices is not None:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.minimum is not None and self.maximum is not None:
            return f"{self._article()} {self.kind} in [{self.minimum:g}, {self.maximum:g}]"
        return f"{self._article()} {self.kind}"

    def _article(self) -> str:
        return "an" if self.kind[0] in "aeiou" else "a"


#: How the ensemble members draw their wind parameters (``ensemble_parameter_draws``).
PARAMETER_DRAWS = ("point", "posterior")
#: Look-ahead modes (``lookahead_mode``).
LOOKAHEAD_MODES = ("ensemble", "mean-wind", "single-sample")

PARAMETER_SPECS: tuple[ParameterSpec, ...] = (
    ParameterSpec("rotor_file", "string", "config/h46.yaml",
                  "rotor model file (path, or relative to the package share directory)",
                  read_only=True),
    ParameterSpec("aero_model", "string", "quasi-steady-nonlinear",
                  "blade-element aerodynamic model", choices=AERO_MODELS, read_only=True),
    ParameterSpec("ship_file", "string", "config/ships/baseline.yaml",
                  "ship file: airwake, hub height above the roll axis, anemometer (path, or "
                  "relative to the package share directory)", read_only=True),
    ParameterSpec("gust_model", "string", "ship",
                  "gust distribution over the disk: 'ship' = the ship file's airwake (per "
                  "wind direction); a model name overrides it", choices=GUST_CHOICES,
                  read_only=True),
    ParameterSpec("modal_swapping", "bool", True,
                  "cantilevered modes while a blade is on a stop (eq. 16)", read_only=True),
    ParameterSpec("n_modes", "integer", 12, "number of modes per blade", 1, 20,
                  read_only=True),
    ParameterSpec("dt_s", "double", 0.0,
                  "model time step [s]; 0 = automatic (2 ms where RK4 is stable with n_modes, else "
                  "1 ms, 0.5 ms, ...)", 0.0, 0.02, read_only=True),
    ParameterSpec("update_rate_hz", "double", 50.0,
                  "real-time model update rate [Hz]", 1.0, 500.0),
    ParameterSpec("publish_rate_hz", "double", 10.0,
                  "tip clearance and advisory publish rate [Hz]", 0.5, 100.0),
    ParameterSpec("marker_rate_hz", "double", 5.0,
                  "blade marker publish rate [Hz]", 0.1, 30.0),
    ParameterSpec("input_timeout_s", "double", 0.5,
                  "an input older than this is stale [s]", 0.02, 10.0),
    ParameterSpec("stamp_tolerance_s", "double", 0.5,
                  "a sample stamped more than this after its receive time is rejected [s]",
                  0.0, 60.0),
    ParameterSpec("stuck_timeout_s", "double", 3.0,
                  "an input repeating the identical value this long is stuck [s]; 0 = off",
                  0.0, 120.0),
    ParameterSpec("recovery_s", "double", 0.5,
                  "inputs must be valid this long before leaving STALE [s]", 0.0, 10.0),
    ParameterSpec("clearance_criterion_m", "double", -1.0,
                  "NO-GO below this predicted clearance [m]; negative = rotor file's "
                  "strike.clearance_criterion_m", -1.0, 5.0),
    ParameterSpec("caution_margin_m", "double", 0.1016,
                  "CAUTION band above the criterion [m]", 0.0, 5.0),
    ParameterSpec("lookahead_period_s", "double", 8.0,
                  "how often a look-ahead prediction starts; also its wall-time budget (a "
                  "look-ahead that would not finish within it gives no GO) [s]", 0.1, 120.0),
    ParameterSpec("prediction_timeout_s", "double", 16.0,
                  "a prediction older than this is not used [s] (>= 2 lookahead_period_s: the "
                  "next look-ahead may take a whole period)", 0.1, 600.0),
    ParameterSpec("max_lag_s", "double", 0.5,
                  "model lag behind real time above which the advisory is not GO [s]",
                  0.001, 60.0),
    ParameterSpec("max_step_s", "double", 0.25,
                  "largest model interval per update tick [s] (bounds executor blocking)",
                  0.001, 5.0),
    ParameterSpec("lookahead_in_process", "bool", True,
                  "run the look-ahead in a worker process (else a thread)", read_only=True),
    ParameterSpec("lookahead_mode", "string", "ensemble",
                  "ensemble = N members from the wind/roll statistics; mean-wind = the "
                  "mean-wind member only; single-sample = the held last samples (no history "
                  "needed)", choices=LOOKAHEAD_MODES),
    ParameterSpec("ensemble_members", "integer", 8,
                  "members N of the ensemble look-ahead (member 0 = the mean wind)", 2, 256),
    ParameterSpec("lookahead_member_model", "string", "auto",
                  "discretisation of the ensemble look-ahead's members: full = the live model's "
                  "(12 modes, 2 ms, 16 stations); reduced = the validated reduced member "
                  "(model/member_models.py; refused where it is not validated); auto = reduced "
                  "where it is validated, else full (docs/validation.md, 'Reduced member in "
                  "the look-ahead')", choices=MEMBER_MODEL_CHOICES, read_only=True),
    ParameterSpec("ensemble_parameter_draws", "string", "point",
                  "what each random member draws its wind's mean, sigma and time scale from: "
                  "point = normal about the window's estimates with their standard errors (T "
                  "held); posterior = the window's Gauss-Markov posterior per axis "
                  "(advisory/statistics.py; docs/skill.md: wider, costs availability with few "
                  "members)", choices=PARAMETER_DRAWS),
    ParameterSpec("ensemble_member_sampling", "string", "antithetic",
                  "how the random members are drawn: independent; or antithetic = pairs "
                  "(members 1, 2 / 3, 4 / ...) with mirrored normals (gust histories, mean "
                  "and sigma offsets, roll errors), the mean offsets stratified over the "
                  "pairs; the tail accounts for the pairing (advisory/tail.py; docs/skill.md)",
                  choices=MEMBER_SAMPLING),
    ParameterSpec("ensemble_member_start", "string", "stationary",
                  "where each random member's Gauss-Markov gusts start: stationary = a fresh "
                  "stationary draw; present = from the newest wind sample (the exact "
                  "conditional law of the Markov process, relaxing to the member's mean over "
                  "its time scale; docs/skill.md: measured, not shipped)",
                  choices=MEMBER_START),
    ParameterSpec("max_risk", "double", 0.04,
                  "largest estimated P(clearance < criterion) that still allows GO", 0.0, 0.5),
    ParameterSpec("decision_quantile", "double", 0.04,
                  "quantile of the members' minimum clearance decided on (and published)",
                  0.0, 0.5),
    ParameterSpec("ensemble_tail", "string", "student-t",
                  "how P(below criterion) and the quantile come from the N members: "
                  "student-t = predictive t of the member minima (advisory/tail.py); count = "
                  "(k + 1/2) / (N + 1) and the empirical quantile", choices=TAIL_METHODS),
    ParameterSpec("ensemble_spread_inflation", "double", 1.0,
                  "lambda multiplying the predictive spread of the members (student-t; "
                  "1 = theory; docs/skill.md: how it was chosen)", 1.0, 5.0),
    ParameterSpec("ensemble_location_shift", "double", 0.11,
                  "delta: the predictive location moves down by delta member standard "
                  "deviations (student-t; 0 = theory; 0.11 fitted on half the skill cases, "
                  "docs/skill.md)",
                  0.0, 3.0),
    ParameterSpec("ensemble_location_shift_disengagement", "double", -1.0,
                  "delta of the disengagement (run-down) look-ahead; negative = "
                  "ensemble_location_shift for both kinds (docs/skill.md: fitted per kind)",
                  -1.0, 3.0),
    ParameterSpec("droop_extension_guard_rev", "double", 0.0,
                  "a member whose droop stop waited more than this many revolutions at "
                  "Omega_DS to extend (stop rule 2) counts as a possible strike (student-t "
                  "contact guard); 0 = off (docs/skill.md: 1 removes the last missed alarm "
                  "but costs availability and calibration)", 0.0, 20.0),
    ParameterSpec("droop_extension_branches", "integer", 4,
                  "disengagement look-ahead: each random member runs to "
                  "droop_extension_branch_lead_s before Omega falls below Omega_DS, then "
                  "continues from its state in this many runs (its own wind and fresh gusts; "
                  "the contact guard counts all runs); 1 = no split (docs/skill.md)", 1, 32),
    ParameterSpec("droop_extension_branch_lead_s", "double", 2.0,
                  "how long before Omega falls below Omega_DS the members are split [s]",
                  0.0, 30.0),
    ParameterSpec("min_history_s", "double", 20.0,
                  "wind and roll history needed before a verdict (ensemble, mean-wind) [s]",
                  5.0, 600.0),
    ParameterSpec("statistics_window_s", "double", 120.0,
                  "sliding window of the wind and roll statistics [s]", 10.0, 3600.0),
    ParameterSpec("ensemble_seed", "integer", 0,
                  "seed of the ensemble draws (mixed with the look-ahead index and the estimates)", 0, 2**31 - 1),
    ParameterSpec("frame_id", "string", "rotor_hub", "frame of the blade markers"),
    ParameterSpec("record_path", "string", "",
                  "recording of every input and output: NAME.mcap one MCAP file, a path "
                  "without .mcap a rosbag2 directory (metadata.yaml); empty = off"),
    ParameterSpec("envelope_file", "string", "config/envelopes/baseline.csv",
                  "envelope of 'blade-strike envelope' (--csv or --json) drawn on "
                  "blade_strike/envelope_image (path, or relative to the package share "
                  "directory); empty = no image", read_only=True),
    ParameterSpec("envelope_image_rate_hz", "double", 1.0,
                  "blade_strike/envelope_image publish rate [Hz]", 0.1, 10.0, read_only=True),
    ParameterSpec("foxglove_port", "integer", 0,
                  "Foxglove WebSocket server port serving the outputs without ROS on the viewer; "
                  "0 = off", 0, 65535, read_only=True),
    ParameterSpec("foxglove_host", "string", "127.0.0.1",
                  "interface the Foxglove server binds (0.0.0.0 = every interface)",
                  read_only=True),
)

SPECS_BY_NAME: dict[str, ParameterSpec] = {s.name: s for s in PARAMETER_SPECS}


def validate_parameter(name: str, value: Any) -> Any:
    """Check one parameter value and return it normalised.

    Parameters
    ----------
    name
        Parameter name from :data:`PARAMETER_SPECS`.
    value
        Proposed value.

    Returns
    -------
    Any
        The value converted to the parameter's Python type.

    Raises
    ------
    ConfigError
        Naming the parameter, the bad value and the expected range.
    """
    spec = SPECS_BY_NAME.get(name)
    if spec is None:
        raise ConfigError(f"{name}: unknown advisor parameter (known: {', '.join(SPECS_BY_NAME)})")
    bad = ConfigError(f"{name}: expected {spec.expected()}, got {value!r}")
    if spec.kind == "bool":
        if not isinstance(value, bool):
            raise bad
        return value
    if spec.kind == "string":
        if not isinstance(value, str):
            raise bad
        if spec.choices is not None and value not in spec.choices:
            raise bad
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise bad
    if spec.kind == "integer":
        if isinstance(value, float):
            if not value.is_integer():
                raise bad
            value = int(value)
    else:
        value = float(value)
    if not math.isfinite(float(value)):
        raise bad
    if spec.minimum is not None and value < spec.minimum:
        raise bad
    if spec.maximum is not None and value > spec.maximum:
        raise bad
    return value


@dataclass(frozen=True)
class AdvisorConfig:
    """All advisor settings (SI). Field names equal the ROS parameter names."""

    rotor_file: str = "config/h46.yaml"
    aero_model: str = "quasi-steady-nonlinear"
    ship_file: str = "config/ships/baseline.yaml"
    gust_model: str = "ship"
    modal_swapping: bool = True
    n_modes: int = 12
    dt_s: float = 0.0
    update_rate_hz: float = 50.0
    publish_rate_hz: float = 10.0
    marker_rate_hz: float = 5.0
    input_timeout_s: float = 0.5
    stamp_tolerance_s: float = 0.5
    stuck_timeout_s: float = 3.0
    recovery_s: float = 0.5
    clearance_criterion_m: float = -1.0
    caution_margin_m: float = 0.1016
    lookahead_period_s: float = 8.0
    prediction_timeout_s: float = 16.0
    max_lag_s: float = 0.5
    max_step_s: float = 0.25
    lookahead_in_process: bool = True
    lookahead_mode: str = "ensemble"
    ensemble_members: int = 8
    lookahead_member_model: str = "auto"
    ensemble_parameter_draws: str = "point"
    ensemble_member_sampling: str = "antithetic"
    ensemble_member_start: str = "stationary"
    max_risk: float = 0.04
    decision_quantile: float = 0.04
    ensemble_tail: str = "student-t"
    ensemble_spread_inflation: float = 1.0
    ensemble_location_shift: float = 0.11
    ensemble_location_shift_disengagement: float = -1.0
    droop_extension_guard_rev: float = 0.0
    droop_extension_branches: int = 4
    droop_extension_branch_lead_s: float = 2.0
    min_history_s: float = 20.0
    statistics_window_s: float = 120.0
    ensemble_seed: int = 0
    frame_id: str = "rotor_hub"
    record_path: str = ""
    envelope_file: str = "config/envelopes/baseline.csv"
    envelope_image_rate_hz: float = 1.0
    foxglove_port: int = 0
    foxglove_host: str = "127.0.0.1"

    def __post_init__(self) -> None:
        for f in fields(self):
            validate_parameter(f.name, getattr(self, f.name))
        if self.prediction_timeout_s < self.lookahead_period_s:
            raise ConfigError(
                f"prediction_timeout_s: expected >= lookahead_period_s "
                f"({self.lookahead_period_s:g} s), got {self.prediction_timeout_s:g}"
            )
        if self.statistics_window_s < self.min_history_s:
            raise ConfigError(
                f"statistics_window_s: expected >= min_history_s ({self.min_history_s:g} s), "
                f"got {self.statistics_window_s:g}"
            )

    def with_values(self, values: Mapping[str, Any]) -> AdvisorConfig:
        """Return a copy with ``values`` applied (each validated)."""
        clean = {k: validate_parameter(k, v) for k, v in values.items()}
        return replace(self, **clean)

    def location_shift(self, rundown: bool) -> float:
        """EMOS location shift delta of a run-up (``rundown`` False) or run-down look-ahead."""
        if rundown and self.ensemble_location_shift_disengagement >= 0.0:
            return self.ensemble_location_shift_disengagement
        return self.ensemble_location_shift

    def criterion_m(self, rotor_criterion_m: float) -> float:
        """The clearance criterion in use: the parameter, or the rotor file's when negative."""
        if self.clearance_criterion_m < 0.0:
            return float(rotor_criterion_m)
        return float(self.clearance_criterion_m)


def _check_spec_matches_dataclass() -> None:
    names = [f.name for f in fields(AdvisorConfig)]
    if names != [s.name for s in PARAMETER_SPECS]:  # pragma: no cover - developer error
        raise RuntimeError("AdvisorConfig fields and PARAMETER_SPECS disagree")


_check_spec_matches_dataclass()


def load_params_file(path: str | Path, node_name: str = "advisor") -> dict[str, Any]:
    """Read the ``ros__parameters`` of ``node_name`` from a ros2 parameter file.

    Accepts ``advisor:``, ``/advisor:``, ``/**:`` and namespaced keys ending in the node
    name.

    Raises
    ------
    ConfigError
        When the file is not a ros2 parameter file or has no section for the node.
    """
    try:
        data = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(f"{path}: cannot read parameter file: {exc}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping '<node>: ros__parameters: {{...}}'")
    merged: dict[str, Any] = {}
    found = False
    for key, section in data.items():
        k = str(key).strip("/")
        if k in ("**", node_name) or k.endswith("/" + node_name):
            if not isinstance(section, dict) or not isinstance(
                section.get("ros__parameters"), dict
            ):
                raise ConfigError(f"{path}: {key}: expected a 'ros__parameters' mapping")
            merged.update(section["ros__parameters"])
            found = True
    if not found:
        raise ConfigError(f"{path}: no '{node_name}: ros__parameters:' section")
    return merged


def config_from_params(values: Mapping[str, Any], base: AdvisorConfig | None = None) -> AdvisorConfig:
    """Build an :class:`AdvisorConfig` from parameter values (unknown names rejected)."""
    base = base or AdvisorConfig()
    return base.with_values(values)
