"""``blade-strike envelope``: safe engage/disengage envelope over a WOD speed x direction grid.

    blade-strike envelope --config config/h46.yaml --profile run-up --gust uniform \
        --alpha-w-deg 15 --speeds-kn 10:60:5 --dirs-deg 0:345:15 --workers 2 --json \
        --csv cases.csv --plot envelope.png

Each case is one transient (paper "Engage Envelope Study", Figs. 7-9); a case is safe when
the blade-to-fuselage clearance stays above the criterion (8 in unless ``--criterion-in``).
The safe-area fraction weights each case by its polar cell (speed annulus x direction
width), see :mod:`blade_strike_ros.analysis.envelope`. Cases run on a local process pool
(``--workers``) or on a Dask cluster (``--dask-scheduler``); ``--csv`` is appended and
flushed per case, and ``--resume`` skips the cases already in it. ``--stop-when-unsafe`` stops a
case once its clearance is at or below the criterion (the verdicts are those of the full runs;
the case's maxima are then those up to the stop, marked ``truncated``). ``--screen`` runs every
case on a coarser screening level first (4 modes @ 10 ms, 6 stations for the quasi-steady
sections; the reduced ensemble member for Leishman-Beddoes) and again on the full model those within
``--screen-band-mm`` of the criterion (:mod:`blade_strike_ros.analysis.screening`; each case's
``model`` says which model produced it); a reduced case stops once its clearance is at or below
the criterion minus the band (truncated, unsafe) unless ``--screen-whole-runs``. ``--ensemble N``
cells run their members on ``--member-model`` (default ``auto``: the reduced member where it is
validated, as ``simulate --ensemble``; each cell's ``model`` says which).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from pathlib import Path

from blade_strike_ros.analysis.cases import CaseResult, EnvelopeSetup
from blade_strike_ros.analysis.envelope import Envelope, envelope_from_cases, run_envelope
from blade_strike_ros.analysis.execution import load_batch_kernels
from blade_strike_ros.analysis.screening import (
    DEFAULT_BAND_M,
    check_band,
    run_screened_envelope,
    screen_level,
    screening_setup,
)
from blade_strike_ros.analysis.store import (
    cases_from_json,
    open_for_append,
    read_cases_csv,
    write_csv_header,
    write_csv_row,
)
from blade_strike_ros.commands._common import print_json
from blade_strike_ros.commands._environment_args import (
    add_gust_and_roll_args,
    add_ship_arg,
    gust_and_roll_from_args,
    ship_from_args,
)
from blade_strike_ros.commands._grid import ProgressBar, grid_from_options
from blade_strike_ros.commands.simulate import (
    add_member_model_arg,
    add_model_args,
    add_turbulence_args,
    settings_from_args,
)
from blade_strike_ros.errors import ConfigError
from blade_strike_ros.model.environment import ShipRoll
from blade_strike_ros.model.member_models import REDUCED_CLEARANCE_BOUND_M
from blade_strike_ros.model.member_models import describe as describe_members
from blade_strike_ros.model.profiles import resolve_profile, truncate_profile
from blade_strike_ros.model.rotor_config import load_rotor_config
from blade_strike_ros.model.simulator import BladeStrikeSimulator
from blade_strike_ros.units import KNOT_M_S, METRE_PER_INCH

INTERRUPTED_EXIT = 130


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``envelope`` subcommand."""
    p = subparsers.add_parser(
        "envelope", help="safe engage/disengage envelope over wind-over-deck speed and direction",
        description="Run the transient for every WOD speed x direction of a grid and mark each case "
                    "safe when the blade-to-fuselage clearance stays above the criterion "
                    "(Keller & Smith 1999, Figs. 7-9).")
    add_model_args(p)
    p.add_argument("--aero-stations", type=int, default=16, help="aerodynamic stations per blade, 4..64")
    p.add_argument("--profile", default="run-up", help="run-up, run-down or a CSV (time_s, omega_rad_s)")
    p.add_argument("--duration-s", type=float, default=None,
                   help="simulate only the first DURATION seconds of the profile (quick looks)")
    add_ship_arg(p)
    add_gust_and_roll_args(p)
    add_turbulence_args(p)
    add_member_model_arg(p, "members of the --ensemble cells")
    p.add_argument("--speeds-kn", default="10:60:5", help="WOD speeds [kn]: START:STOP:STEP or a list, 0..150")
    p.add_argument("--dirs-deg", default="0:345:15",
                   help="WOD directions [deg] (from, clockwise from the bow): START:STOP:STEP or a list")
    p.add_argument("--criterion-in", type=float, default=None,
                   help="clearance criterion [in] (default: the rotor file's, 8 in)")
    p.add_argument("--stop-when-unsafe", action="store_true",
                   help="stop a case once its clearance is at or below the criterion (same safe/unsafe "
                        "verdicts, less work); such cases are marked truncated: their minimum clearance "
                        "and maximum deflection are those up to the stop (not for strike calibration)")
    p.add_argument("--screen", action="store_true",
                   help="screened envelope: every case on a coarser screening level (quasi-steady: 4 modes @ 10 "
                        "ms, 6 stations; Leishman-Beddoes: the reduced member; validated to 1 cm for the default "
                        "model options only, refused elsewhere), "
                        "then on the full model each case within --screen-band-mm of the criterion (same "
                        "verdicts; column 'model' says which model produced a case)")
    p.add_argument("--screen-band-mm", type=float, default=None,
                   help="with --screen: re-run band around the criterion [mm], 10..10000 (default 20; "
                        "not below the reduced model's validated 10 mm)")
    p.add_argument("--screen-whole-runs", action="store_true",
                   help="with --screen: run every reduced case to the end (default: a reduced case stops, "
                        "truncated and unsafe, once its clearance is at or below the criterion minus the band)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None,
                       help="local worker processes (default: one per core; 1 = in this process)")
    where.add_argument("--dask-scheduler", metavar="ADDRESS", default=None,
                       help="run the cases on this Dask distributed scheduler (e.g. tcp://127.0.0.1:8786)")
    p.add_argument("--csv", metavar="CSV", help="write the cases here, one row per case as it finishes")
    p.add_argument("--resume", action="store_true", help="keep the cases already in --csv and run the rest")
    p.add_argument("--plot", metavar="PNG", help="polar envelope chart")
    p.add_argument("--compare", metavar="FILE",
                   help="second envelope to overlay on the plot (its --csv or --json output)")
    p.add_argument("--compare-label", default="compare", help="legend label of --compare")
    p.add_argument("--json", action="store_true", help="print JSON (default)")
    p.set_defaults(func=run)


def turbulent_cells_from_args(args: argparse.Namespace, ship, member_model: str = "full"):
    """:class:`TurbulentCells` from ``--ensemble`` and the turbulence options (``None`` without ``--ensemble``).

    A cell is then safe when at most ``--max-risk`` of its members go below the criterion and
    its mean-wind member does not (:meth:`EnsembleRun.decision_clearance_m`). ``member_model``:
    the model its members run on, ``"full"`` or ``"reduced"`` (already resolved from
    ``--member-model``, see :func:`member_model_from_args`).
    """
    if args.ensemble is None:
        return None
    from blade_strike_ros.commands.simulate import turbulence_from_args
    from blade_strike_ros.model.environment import WindOverDeck
    from blade_strike_ros.model.ship_config import load_ship_config
    from blade_strike_ros.model.turbulent_runs import TurbulentCells, check_max_risk, check_members

    check_members(args.ensemble)
    check_max_risk(args.max_risk)
    deck = ship if ship is not None else load_ship_config()
    stats = turbulence_from_args(args, deck, WindOverDeck(1.0, 0.0))  # validates; sigma scales with each cell
    ti = deck.turbulence.intensity if args.turbulence_intensity is None else args.turbulence_intensity
    return TurbulentCells(args.ensemble, args.seed, ti, stats.time_scale_s, stats.wander_sigma_rad,
                          stats.wander_time_scale_s, deck.turbulence.vertical_ratio, args.max_risk,
                          member_model=member_model)


def member_model_from_args(args: argparse.Namespace, rotor, settings, roll) -> tuple[BladeStrikeSimulator, str]:
    """The members' simulator and model used (``"full"``/``"reduced"``) for ``--member-model``.

    As ``simulate --ensemble`` (:func:`blade_strike_ros.model.member_models.member_simulator`):
    ``auto`` = the reduced member where it is validated (default model options, rotor whose 8
    modes are stable at 10/3 ms), else full; ``reduced`` raises a :class:`ConfigError` naming
    ``--member-model`` elsewhere.
    """
    from blade_strike_ros.model.member_models import member_simulator

    return member_simulator(BladeStrikeSimulator(rotor, settings, roll), args.member_model)


def _load_compare(path: str, criterion_m: float) -> Envelope:
    file = Path(path)
    if not file.exists():
        raise FileNotFoundError(f"--compare: {file}: no such file")
    if file.suffix.lower() == ".json":
        try:
            payload = json.loads(file.read_text())
        except json.JSONDecodeError as exc:
            raise ConfigError(f"--compare: {file}: not JSON ({exc})") from None
        cases = cases_from_json(payload)
        criterion_m = float(payload.get("criterion_m") or criterion_m)
    else:
        cases = read_cases_csv(file)
    return envelope_from_cases(cases, criterion_m)


def run(args: argparse.Namespace) -> int:
    """Run the sweep, print the JSON envelope; 130 when interrupted (done cases kept)."""
    grid = grid_from_options(args.speeds_kn, args.dirs_deg)
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers: expected an integer >= 1, got {args.workers}")
    if args.resume and not args.csv:
        raise ConfigError("--resume: needs --csv (the file of the interrupted sweep)")
    if not (isinstance(args.aero_stations, int) and 4 <= args.aero_stations <= 64):
        raise ConfigError(f"--aero-stations: expected an integer in 4..64, got {args.aero_stations}")
    criterion_m = None
    if args.criterion_in is not None:
        if not (math.isfinite(args.criterion_in) and args.criterion_in >= 0):
            raise ConfigError(f"--criterion-in: must be finite and >= 0 in, got {args.criterion_in}")
        criterion_m = args.criterion_in * METRE_PER_INCH
    rotor = load_rotor_config(args.config)
    ship = ship_from_args(args)
    gust, roll = gust_and_roll_from_args(args, ship)
    if roll.amplitude_rad == 0.0:
        roll = ShipRoll()  # no roll: the hub height does not matter (keeps setup ids of stored envelopes)
    settings = dataclasses.replace(settings_from_args(args, gust), aero_stations=args.aero_stations,
                                   record_interval_s=0.0)
    profile = resolve_profile(args.profile, rotor.nominal_rotor_speed_rad_s)
    if args.duration_s is not None:
        if not (math.isfinite(args.duration_s) and args.duration_s > 0):
            raise ConfigError(f"--duration-s: must be > 0 s, got {args.duration_s}")
        profile = truncate_profile(profile, args.duration_s)
    sector_ship = ship if (ship is not None and ship.sectors and args.gust is None) else None
    members = None  # (simulator, model used) of the --ensemble cells' members
    if args.ensemble is not None:
        members = member_model_from_args(args, rotor, settings, roll)
    turbulence = turbulent_cells_from_args(args, ship, "full" if members is None else members[1])
    if args.stop_when_unsafe and turbulence is not None:
        raise ConfigError("--stop-when-unsafe: steady cases only, not with --ensemble")
    setup = EnvelopeSetup(rotor, settings, profile, roll, criterion_m, ship=sector_ship, turbulence=turbulence,
                          stop_when_unsafe=args.stop_when_unsafe)
    criterion = rotor.strike.clearance_criterion_m if criterion_m is None else criterion_m
    compare = _load_compare(args.compare, criterion) if args.compare else None

    setup_id = setup.setup_id()
    band_m = None
    screen_id = None
    if args.screen_band_mm is not None and not args.screen:
        raise ConfigError("--screen-band-mm: needs --screen")
    if args.screen_whole_runs and not args.screen:
        raise ConfigError("--screen-whole-runs: needs --screen")
    stop = not args.screen_whole_runs
    if args.screen:
        band_m = check_band(DEFAULT_BAND_M if args.screen_band_mm is None else args.screen_band_mm / 1000.0)
        screen_id = screening_setup(setup, band_m if stop else None).setup_id()
    own = "full" if turbulence is None else turbulence.member_model  # the model of this setup's rows
    ids = {own: setup_id} if screen_id is None else {"full": setup_id, "reduced": screen_id}
    done: list[CaseResult] = []
    csv_path = Path(args.csv) if args.csv else None
    if csv_path is not None and args.resume and csv_path.exists():
        done = read_cases_csv(csv_path, tuple(ids.values()))
        if any(ids.get(c.model) is None for c in done):  # (the setup ids already keep them apart)
            raise ConfigError(f"--resume: {csv_path} holds reduced-model cases; resume it with --screen")
    total = grid.shape[0] * grid.shape[1]
    resumed = len({grid.index(c.speed_m_s, c.direction_rad) for c in done} - {None})  # grid points kept
    stream = None
    writer = None
    optional: bool | int = True
    if csv_path is not None:
        if args.resume and csv_path.exists() and csv_path.stat().st_size > 0:
            stream, writer, optional = open_for_append(csv_path)
        else:
            stream = csv_path.open("w", newline="")
            writer = write_csv_header(stream)
    progress = ProgressBar(total - resumed)

    def on_case(result: CaseResult) -> None:
        if stream is not None:
            write_csv_row(writer, stream, result, ids[result.model], optional)
        progress.step()

    def on_pass2(n: int) -> None:
        progress.total += n

    # kernels loaded (or compiled) before the clock starts: reported as compile_s, apart (the lock-step
    # kernel of the batches too, so the forked workers of a local pool inherit it)
    compile_s = BladeStrikeSimulator(rotor, settings).load_kernels()
    if args.dask_scheduler is None and turbulence is None:
        compile_s += load_batch_kernels(setup)
    start = time.perf_counter()
    screened = None
    try:
        if band_m is None:
            envelope = run_envelope(grid, setup, workers=args.workers, scheduler_address=args.dask_scheduler,
                                    done=done, on_case=on_case)
        else:
            screened = run_screened_envelope(grid, setup, band_m, stop=stop, workers=args.workers,
                                             scheduler_address=args.dask_scheduler, done=done,
                                             on_case=on_case, on_pass2=on_pass2)
            envelope = screened.envelope
    except KeyboardInterrupt:
        progress.close()
        kept = resumed + progress.done  # (with --screen: rows, a case may have a reduced and a full one)
        where = f" in {csv_path}; rerun with --resume to finish" if csv_path else " (no --csv: nothing kept)"
        print(f"blade-strike envelope: interrupted after {kept} of {total} cases{where}", file=sys.stderr)
        return INTERRUPTED_EXIT
    finally:
        if stream is not None:
            stream.close()
    progress.close()
    wall = time.perf_counter() - start

    payload = envelope.as_json()
    payload["grid"] = {"speeds_kn": [round(v / KNOT_M_S, 9) for v in grid.speeds_m_s],
                       "dirs_deg": [round(math.degrees(d), 9) for d in grid.directions_rad]}
    payload["criterion_in"] = envelope.criterion_m / METRE_PER_INCH
    payload["inputs"] = {
        "config": str(args.config), "ship": args.ship, "profile": profile.name, "gust": gust.kind,
        "airwake_sectors": bool(sector_ship), "aero": args.aero,
        "method": args.method, "modes": args.modes, "dt_s": BladeStrikeSimulator(rotor, settings).dt_s,
        "aero_stations": args.aero_stations,
        "alpha_w_deg": math.degrees(gust.alpha_w_rad), "kappa_vert": gust.kappa_vert, "kappa_lat": gust.kappa_lat,
        "roll_amp_deg": args.roll_amp_deg, "hub_height_m": roll.hub_height_m, "setup_id": setup_id,
        "turbulence": None if turbulence is None else turbulence.describe(),
        "member_model": None if members is None else describe_members(*members),
        "stop_when_unsafe": args.stop_when_unsafe,
        "screen": None if screened is None else {
            "band_m": screened.band_m, "reduced_setup_id": screen_id, "stop_below_criterion_minus_band": screened.stop,
            "reduced_model": dataclasses.asdict(screen_level(settings.aero_model)[0]),
            "validated_bound_m": REDUCED_CLEARANCE_BOUND_M,
            "validation": "docs/validation.md, sections Screening levels: the clearance trajectory (quasi-steady) "
                          "and Reduced member model (Leishman-Beddoes)"}}
    payload["run"] = {"cases_run": total - resumed if screened is None else screened.reduced_run + screened.rerun,
                      "cases_resumed": resumed,
                      "cases_truncated": sum(1 for c in envelope.cases if c.truncated), "wall_time_s": wall,
                      "compile_s": compile_s, "workers": args.workers, "dask_scheduler": args.dask_scheduler, "csv": args.csv}
    if screened is not None:
        payload["run"] |= {"screen_reduced_run": screened.reduced_run, "screen_rerun_full": screened.rerun,
                           "screen_stopped": screened.cases_stopped,
                           "cases_full": screened.cases_full, "cases_reduced": screened.cases_reduced}
    if args.plot:
        from blade_strike_ros.plots.envelope_plot import plot_envelope

        label = f"{profile.name}, {gust.kind} gust" + (
            "" if turbulence is None else f", TI {turbulence.intensity:g}, {turbulence.members} members")
        plot_envelope(envelope, args.plot, label=label, compare=compare,
                      compare_label=args.compare_label)
        payload["plot"] = args.plot
    if compare is not None:
        payload["compare"] = {"file": args.compare,
                              "safe_area_fraction": compare.safe_area_fraction() if compare.complete else None}
    print_json(payload)
    return 0

