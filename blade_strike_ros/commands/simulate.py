"""``blade-strike simulate``: transient blade response along a run-up or run-down.

    blade-strike simulate --wod-speed-kn 40 --wod-dir-deg 90 --json
    blade-strike simulate --wind-csv gusts.csv --json
    blade-strike simulate --wod-speed-kn 40 --wod-dir-deg 90 --ensemble 16 \
        --turbulence-intensity 0.15 --seed 1 --json

The deck is the ship file's (``--ship``, default the paper's baseline deck: uniform gust,
alpha_w 15 deg, hub 10 m above the roll axis). ``--wind-csv`` drives the run with a wind
history (:mod:`blade_strike_ros.model.wind_csv`); ``--ensemble N`` adds N - 1 runs through
turbulent winds drawn around the steady wind (:mod:`blade_strike_ros.model.turbulence`,
:mod:`blade_strike_ros.model.turbulent_runs`) and an ``ensemble`` object to the output.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path

from blade_strike_ros.commands._common import print_json
from blade_strike_ros.commands._environment_args import (
    add_gust_and_roll_args,
    add_ship_arg,
    add_wod_args,
    gust_and_roll_from_args,
    ship_from_args,
    wind_over_deck_from_args,
)
from blade_strike_ros.errors import ConfigError
from blade_strike_ros.model.aero import AERO_MODELS
from blade_strike_ros.model.member_models import MEMBER_MODEL_CHOICES
from blade_strike_ros.model.profiles import resolve_profile
from blade_strike_ros.model.rotor_config import load_rotor_config
from blade_strike_ros.model.simulator import (
    METHODS,
    BladeStrikeSimulator,
    SimulationResult,
    SimulationSettings,
)
from blade_strike_ros.units import KNOT_M_S, METRE_PER_INCH


def add_model_args(p: argparse.ArgumentParser) -> None:
    """Options that choose the aeroelastic model (shared with envelope and studies)."""
    p.add_argument("--config", default="config/h46.yaml", help="rotor file (YAML)")
    p.add_argument("--aero", choices=AERO_MODELS, default="quasi-steady-nonlinear", help="section aerodynamics")
    p.add_argument("--method", choices=METHODS, default="modal-swapping", help="integration method")
    p.add_argument("--modes", type=int, default=12, help="modes per mode set, 1..40")
    p.add_argument("--dt-s", type=float, default=None,
                   help="time step [s], 1e-6..0.02 (default: automatic, 2 ms for the modal methods where "
                        "RK4 is stable, else 1 ms, 0.5 ms, ...; 1 ms for physical)")
    p.add_argument("--flap-only", action="store_true", help="flap-only structure (no torsion DOFs)")
    p.add_argument("--flap-damper-n-m-s-rad", type=float, default=None,
                   help="flap damper C_beta [N m s/rad] (default: the rotor file's)")


def settings_from_args(args: argparse.Namespace, gust) -> SimulationSettings:
    """Simulation settings from the model options."""
    return SimulationSettings(aero_model=args.aero, method=args.method, n_modes=args.modes,
                              dt_s=args.dt_s, gust=gust, include_torsion=not args.flap_only,
                              flap_damper_n_m_s_rad=args.flap_damper_n_m_s_rad)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``simulate`` subcommand."""
    p = subparsers.add_parser(
        "simulate", help="transient response during rotor engage/disengage",
        description="Integrate the blade equations of motion along a rotor-speed profile "
                    "(paper Figs. 4-5) and print a JSON summary.")
    add_model_args(p)
    p.add_argument("--profile", default="run-up", help="run-up, run-down or a CSV (time_s, omega_rad_s)")
    add_wod_args(p, required=False)
    add_ship_arg(p)
    add_gust_and_roll_args(p)
    p.add_argument("--wind-csv", metavar="CSV", default=None,
                   help="wind history instead of --wod-*: columns time_s,x_m_s,y_m_s,z_m_s (time from the "
                        "profile start [s]; ship-frame air velocity [m/s] as on the wind topic; linear, held "
                        "after the end; the ship's airwake on top)")
    add_turbulence_args(p)
    add_member_model_arg(p)
    p.add_argument("--json", action="store_true", help="print JSON (default)")
    p.add_argument("--csv", metavar="CSV", help="write the time history")
    p.add_argument("--plot", metavar="PNG", help="plot tip deflection and hinge angle against time")
    p.set_defaults(func=run)


def add_member_model_arg(p: argparse.ArgumentParser, members: str = "--ensemble members") -> None:
    """``--member-model`` (shared with envelope): the discretisation of the ensemble members
    (:func:`blade_strike_ros.model.member_models.member_settings`).
    """
    p.add_argument("--member-model", choices=MEMBER_MODEL_CHOICES, default="auto",
                   help=f"discretisation of the {members}: 'full' = the single run's; 'reduced' = 8 modes, "
                        "10/3-ms step, 8 aero stations (16 with leishman-beddoes), validated against the full "
                        "model within 1 cm (docs/validation.md, Reduced member model); 'auto' (default) = reduced "
                        "where validated (default model options, quasi-steady-nonlinear or leishman-beddoes), "
                        "else full")


def add_turbulence_args(p: argparse.ArgumentParser, ensemble_default: int | None = None) -> None:
    """Turbulent-wind ensemble options (shared with envelope and study)."""
    p.add_argument("--ensemble", type=int, default=ensemble_default, metavar="N",
                   help="also run N - 1 engagements in turbulent wind drawn around the steady wind (N >= 2, "
                        "the mean-wind run included) and report their statistics")
    p.add_argument("--turbulence-intensity", type=float, default=None, metavar="TI",
                   help="sigma per axis / mean horizontal speed, 0..1 (default: the ship file's, 0.15)")
    p.add_argument("--time-scale-s", type=float, default=None,
                   help="integral time scale of the turbulence [s] (default: the ship file's, 2 s)")
    p.add_argument("--wander-deg", type=float, default=None,
                   help="standard deviation of the direction wander [deg] (default: the ship file's, 3 deg)")
    p.add_argument("--seed", type=int, default=1, help="seed of the turbulence draws (same seed, same result)")
    p.add_argument("--max-risk", type=float, default=0.1,
                   help="ensemble criterion: safe when at most this fraction of the members goes below the "
                        "clearance criterion and the mean-wind member does not (default 0.1)")


def turbulence_from_args(args: argparse.Namespace, ship, wod):
    """Turbulence statistics around ``wod`` from the options and the ship file's defaults."""
    from blade_strike_ros.model.turbulence import TurbulenceStatistics

    d = ship.turbulence
    for name in ("turbulence_intensity", "time_scale_s", "wander_deg"):
        value = getattr(args, name)
        if value is not None and not math.isfinite(value):
            raise ConfigError(f"--{name.replace('_', '-')}: must be finite")
    ti = d.intensity if args.turbulence_intensity is None else args.turbulence_intensity
    if not 0.0 <= ti <= 1.0:
        raise ConfigError(f"--turbulence-intensity: expected [0, 1] (sigma / mean speed), got {ti:g}")
    scale = d.time_scale_s if args.time_scale_s is None else args.time_scale_s
    if not 1e-3 <= scale <= 600.0:
        raise ConfigError(f"--time-scale-s: expected [0.001, 600] s, got {scale:g}")
    wander = d.wander_sigma_rad if args.wander_deg is None else math.radians(args.wander_deg)
    if not 0.0 <= wander <= math.pi / 2:
        raise ConfigError(f"--wander-deg: expected [0, 90] deg, got {math.degrees(wander):g}")
    if isinstance(args.seed, bool) or args.seed < 0:
        raise ConfigError(f"--seed: expected an integer >= 0, got {args.seed}")
    return TurbulenceStatistics.from_wod(wod, ti, scale, wander, d.wander_time_scale_s, d.vertical_ratio)


def turbulence_json(stats, seed: int) -> dict:
    """The statistics an ensemble was drawn from (for the outputs)."""
    return {"intensity": stats.intensity, "sigma_m_s": list(stats.sigma_m_s), "time_scale_s": stats.time_scale_s,
            "wander_deg": math.degrees(stats.wander_sigma_rad), "wander_time_scale_s": stats.wander_time_scale_s,
            "mean_wind_m_s": list(stats.mean_wind_m_s), "seed": seed,
            "model": "first-order Gauss-Markov per ship axis + direction wander (model/turbulence.py)"}


def write_history_csv(result: SimulationResult, path: str | Path) -> None:
    """Time, rotor speed, azimuth, tip deflection and hinge angle per blade, stop states."""
    h = result.history
    blades = h["tip_deflection_m"].shape[1]
    columns = ["time_s", "omega_rad_s", "azimuth_rad"]
    for b in range(1, blades + 1):
        columns += [f"tip_deflection_down_m_blade{b}", f"hinge_angle_rad_blade{b}",
                    f"contact_blade{b}", f"droop_stop_extended_blade{b}", f"flap_stop_extended_blade{b}"]
    contact_names = {0: "none", 1: "droop", 2: "flap"}
    with open(path, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(columns)
        for i, t in enumerate(h["time_s"]):
            row = [f"{t:.6f}", f"{h['omega_rad_s'][i]:.6f}", f"{h['azimuth_rad'][i]:.6f}"]
            for b in range(blades):
                row += [f"{h['tip_deflection_m'][i, b]:.6f}", f"{h['hinge_angle_rad'][i, b]:.8f}",
                        contact_names[int(h['contact'][i, b])], str(int(h['droop_extended'][i, b])),
                        str(int(h['flap_extended'][i, b]))]
            writer.writerow(row)


def run(args: argparse.Namespace) -> int:
    """Run one transient (and an ensemble) and print its summary."""
    rotor = load_rotor_config(args.config)
    ship = ship_from_args(args)
    history = None
    if args.wind_csv is not None:
        from blade_strike_ros.model.wind_csv import read_wind_csv

        if args.wod_speed_kn != 0.0 or args.wod_dir_deg != 0.0 or args.wod_vert_m_s != 0.0:
            raise ConfigError("--wind-csv: replaces --wod-speed-kn/--wod-dir-deg/--wod-vert-m-s; give one or the other")
        if args.ensemble is not None:
            raise ConfigError("--ensemble: draws turbulence around the steady --wod-* wind; not with --wind-csv")
        history = read_wind_csv(args.wind_csv)
        wind = history.mean()  # only for the airwake sector of the mean direction
    else:
        wind = wind_over_deck_from_args(args)
    gust, roll = gust_and_roll_from_args(args, ship, wind)
    if args.flap_damper_n_m_s_rad is not None and not (
            math.isfinite(args.flap_damper_n_m_s_rad) and 0 <= args.flap_damper_n_m_s_rad <= 1e9):
        raise ConfigError("--flap-damper-n-m-s-rad: expected [0, 1e9] N m s/rad")
    settings = settings_from_args(args, gust)
    profile = resolve_profile(args.profile, rotor.nominal_rotor_speed_rad_s)
    stats = None
    if args.ensemble is not None:
        from blade_strike_ros.model.member_models import member_settings
        from blade_strike_ros.model.turbulent_runs import check_max_risk, check_members

        check_members(args.ensemble)
        check_max_risk(args.max_risk)
        member_settings(settings, args.member_model)  # refuses 'reduced' where it is not validated
        stats = turbulence_from_args(args, ship, wind)
    simulator = BladeStrikeSimulator(rotor, settings, roll)
    template = simulator.copy()
    drive = wind if history is None else history
    simulator.start_along(profile, drive)
    result = simulator.run(profile, drive)
    summary = dict(result.summary)
    criterion = rotor.strike.clearance_criterion_m
    summary["max_downward_tip_deflection_in"] = summary["max_downward_tip_deflection_m"] / METRE_PER_INCH
    summary["min_clearance_in"] = summary["min_clearance_m"] / METRE_PER_INCH
    summary["clearance_criterion_m"] = criterion
    summary["safe"] = bool(summary["min_clearance_m"] > criterion)
    summary["inputs"] = {
        "config": str(args.config), "ship": args.ship, "profile": profile.name, "aero": args.aero,
        "method": args.method, "modes": args.modes, "dt_s": simulator.dt_s, "gust": gust.kind,
        "alpha_w_deg": math.degrees(gust.alpha_w_rad), "kappa_vert": gust.kappa_vert, "kappa_lat": gust.kappa_lat,
        "hub_height_m": roll.hub_height_m, "wod_speed_kn": wind.speed_m_s / KNOT_M_S,
        "wod_dir_deg": math.degrees(wind.direction_rad), "flap_only": args.flap_only}
    if history is not None:
        summary["inputs"]["wind_csv"] = {"file": str(args.wind_csv), "samples": int(history.time_s.size),
                                         "start_s": float(history.time_s[0]), "end_s": float(history.time_s[-1]),
                                         "mean_wod_speed_kn": wind.speed_m_s / KNOT_M_S,
                                         "mean_wod_dir_deg": math.degrees(wind.direction_rad)}
        del summary["inputs"]["wod_speed_kn"], summary["inputs"]["wod_dir_deg"]
        if args.gust is None and ship is not None:
            crossed = ship.gusts_along(history.at(float(t)) for t in history.time_s)
            if len(crossed) > 1:  # the gust model is one per run: say so, do not pretend
                note = (f"the wind history crosses {len(crossed)} airwake sectors of {args.ship} "
                        f"({', '.join(g.kind for g in crossed)}); the gust model of the mean direction "
                        f"({math.degrees(wind.direction_rad):.0f} deg: {gust.kind}) is used for the whole run")
                summary["inputs"]["wind_csv"]["airwake_note"] = note
                print(f"blade-strike simulate: warning: {note}", file=sys.stderr)
    if stats is not None:
        from blade_strike_ros.model.turbulent_runs import run_ensemble

        ens = run_ensemble(template, profile, stats, args.ensemble, args.seed, criterion,
                           member_model=args.member_model)
        summary["ensemble"] = ens.as_json(args.max_risk) | {"turbulence": turbulence_json(stats, args.seed)}
    if args.csv:
        write_history_csv(result, args.csv)
    if args.plot:
        from blade_strike_ros.plots.transient_plot import plot_transient

        where = (f"wind {args.wind_csv}" if history is not None
                 else f"{wind.speed_m_s / KNOT_M_S:g} kn from {math.degrees(wind.direction_rad):g} deg")
        plot_transient(result.history, args.plot, f"{profile.name}: {gust.kind} gust, {where}",
                       rotor.nominal_rotor_speed_rad_s, rotor.strike.strike_tip_deflection_m,
                       rotor.droop_stop_angle_rad)
    print_json(summary)
    return 0
