"""Advisory key-values of the ensemble and the wind statistics (README, "Advisory key-values").

Numbers are formatted with :func:`fmt`: ``"unknown"`` when not finite, so no NaN goes on the wire.
"""

from __future__ import annotations

import math

from blade_strike_ros.advisory.lookahead import EnsembleSummary
from blade_strike_ros.advisory.statistics import WindEstimate
from blade_strike_ros.model.environment import wod_from_ship_vector


def fmt(value: float | None) -> str:
    """A number for a key-value; ``"unknown"`` when not finite (never a NaN on the wire)."""
    if value is None or not math.isfinite(value):
        return "unknown"
    return f"{value:.6g}"


def ensemble_values(ens: EnsembleSummary | None, needs_history: bool) -> dict[str, str]:
    """Key-values of the ensemble behind the current prediction.

    Parameters
    ----------
    ens
        The ensemble summary, or ``None`` for a single look-ahead (or none yet).
    needs_history
        The advisor runs an ensemble once enough history is there (then ``ensemble_members``
        reads 0 until it has), else a single look-ahead (1 member).
    """
    if ens is None:
        return {"probability_below_criterion": "unknown",
                "ensemble_members": "0" if needs_history else "1"}
    return {
        "probability_below_criterion": fmt(ens.probability_below_criterion),
        "probability_below_criterion_upper90": fmt(ens.probability_upper_90),
        "ensemble_members": str(ens.members),
        "ensemble_members_requested": str(ens.requested),
        "ensemble_members_below_criterion": str(ens.below),
        "decision_quantile": fmt(ens.quantile),
        "quantile_min_clearance_m": fmt(ens.quantile_clearance_m),
        "mean_wind_min_clearance_m": fmt(ens.mean_member_clearance_m),
        "ensemble_lowest_min_clearance_m": fmt(ens.lowest_clearance_m),
        "max_risk": fmt(ens.max_risk),
        "roll_phase_spread": ens.roll_phase_spread,
        "ensemble_member_model": ens.member_model,
        # disengagement members split before Omega_DS: the mean share of their branches at contact
        "droop_branch_contact_share": ("none" if ens.split_time_s is None
                                       else fmt(ens.branch_strike_fraction)),
    }


def wind_statistics_values(w: WindEstimate | None) -> dict[str, str]:
    """Key-values of the estimated wind (mean over deck, turbulence); empty before an estimate."""
    if w is None:
        return {}
    mwod = wod_from_ship_vector(w.mean_m_s)
    return {
        "wind_mean_speed_m_s": fmt(w.mean_speed_m_s),
        "wind_mean_direction_deg": fmt(math.degrees(mwod.direction_rad) % 360.0
                                       if w.mean_speed_m_s > 1e-6 else float("nan")),
        "wind_sigma_x_m_s": fmt(w.sigma_m_s[0]),
        "wind_sigma_y_m_s": fmt(w.sigma_m_s[1]),
        "wind_sigma_z_m_s": fmt(w.sigma_m_s[2]),
        "turbulence_intensity": fmt(w.intensity),
        "turbulence_time_scale_s": fmt(w.time_scale_s),
    }
