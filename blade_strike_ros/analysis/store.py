"""The case store: one codec for envelope cases in CSV (flushed per case) and in JSON.

CSV columns (:data:`CSV_COLUMNS`, then the optional :data:`OPTIONAL_CSV_COLUMNS`): knots and
degrees only in the column names that people read (``wod_speed_kn``, ``wod_dir_deg``), SI
otherwise; ``safe``, ``strike`` and ``truncated`` as 0/1; ``setup_id`` ties a row to its setup
so a resume or a cache cannot mix setups. A truncated last line (a sweep killed while writing)
is skipped. ``truncated`` = 1 marks a case stopped once unsafe
(:attr:`~blade_strike_ros.analysis.cases.EnvelopeSetup.stop_when_unsafe`): its minimum
clearance and maximum deflection are those of the run up to the stop. ``model`` names the model
that produced the row: ``full``, or ``reduced`` for pass 1 of a screened envelope
(:mod:`blade_strike_ros.analysis.screening`; such a row carries the reduced setup's ``setup_id``,
so it is never read back as a full-model case). Files written before a column existed keep their
columns when rows are appended (the first ``n`` optional ones); a row without ``model`` is full.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Collection, Iterator, Mapping
from pathlib import Path
from typing import Any, TextIO

from blade_strike_ros.analysis.cases import CaseResult
from blade_strike_ros.errors import ConfigError
from blade_strike_ros.units import KNOT_M_S

#: Required columns of the cases CSV, in order.
CSV_COLUMNS: tuple[str, ...] = (
    "wod_speed_kn", "wod_dir_deg", "min_clearance_m", "max_downward_tip_deflection_m",
    "safe", "strike", "time_of_min_clearance_s", "wall_time_s", "setup_id",
)
#: Columns written after :data:`CSV_COLUMNS` by this version; read when present.
OPTIONAL_CSV_COLUMNS: tuple[str, ...] = ("time_of_max_downward_s", "truncated", "model")

#: Values of the ``model`` column (:attr:`~blade_strike_ros.analysis.cases.CaseResult.model`).
CASE_MODELS: tuple[str, ...] = ("full", "reduced")


# ----------------------------------------------------------------------------- JSON
def case_to_json(case: CaseResult) -> dict[str, Any]:
    """The case as the CLI prints it (kn and deg named in the keys)."""
    return {
        "wod_speed_kn": case.speed_m_s / KNOT_M_S,
        "wod_dir_deg": math.degrees(case.direction_rad),
        "min_clearance_m": case.min_clearance_m,
        "max_downward_tip_deflection_m": case.max_downward_tip_deflection_m,
        "safe": case.safe,
        "strike": case.strike,
        "time_of_min_clearance_s": case.time_of_min_clearance_s,
        "truncated": case.truncated,
        "model": case.model,
    }


def _number(value: Any) -> float:
    return float("nan") if value is None else float(value)


def _model(value: Any) -> str:
    """A stored ``model`` value (missing: ``full``, as every case before the column was)."""
    if value in (None, ""):
        return "full"
    if value not in CASE_MODELS:
        raise ValueError(f"model: expected one of {', '.join(CASE_MODELS)}, got {value!r}")
    return str(value)


def cases_from_json(payload: dict[str, Any]) -> list[CaseResult]:
    """Cases of a ``blade-strike envelope --json`` payload.

    Raises
    ------
    ConfigError
        When the payload has no readable ``cases`` list (field ``compare``).
    """
    try:
        return [CaseResult(
            speed_m_s=float(c["wod_speed_kn"]) * KNOT_M_S,
            direction_rad=math.radians(float(c["wod_dir_deg"])),
            min_clearance_m=_number(c["min_clearance_m"]),
            max_downward_tip_deflection_m=_number(c["max_downward_tip_deflection_m"]),
            safe=bool(c["safe"]), strike=bool(c.get("strike", False)),
            time_of_min_clearance_s=float(c.get("time_of_min_clearance_s") or 0.0),
            wall_time_s=0.0, truncated=bool(c.get("truncated", False)),
            model=_model(c.get("model"))) for c in payload["cases"]]
    except (KeyError, TypeError, ValueError):
        raise ConfigError("compare: expected the JSON of 'blade-strike envelope' with a 'cases' list "
                          "(wod_speed_kn, wod_dir_deg, min_clearance_m, max_downward_tip_deflection_m, safe)",
                          field="compare") from None


# ------------------------------------------------------------------------------ CSV
def _n_optional(optional: bool | int) -> int:
    """How many of :data:`OPTIONAL_CSV_COLUMNS` a row carries: all (True), none (False) or the first ``n``."""
    if optional is True:
        return len(OPTIONAL_CSV_COLUMNS)
    return max(0, min(int(optional), len(OPTIONAL_CSV_COLUMNS)))


def case_to_row(case: CaseResult, setup_id: str, optional: bool | int = True) -> list[Any]:
    """The CSV row of a case with its optional columns: all (True), none (False) or the first ``n``."""
    row: list[Any] = [
        repr(round(case.speed_m_s / KNOT_M_S, 9)), repr(round(math.degrees(case.direction_rad), 9)),
        repr(case.min_clearance_m), repr(case.max_downward_tip_deflection_m),
        int(case.safe), int(case.strike), repr(case.time_of_min_clearance_s),
        repr(round(case.wall_time_s, 3)), setup_id,
    ]
    extra = [repr(case.time_of_max_downward_s), int(case.truncated), case.model]
    return row + extra[:_n_optional(optional)]


def case_from_row(row: Mapping[str | None, Any]) -> tuple[CaseResult, str]:
    """A case and its setup id from a CSV row (a ``csv.DictReader`` mapping).

    Raises
    ------
    ValueError, TypeError, KeyError
        A missing or unreadable value.
    """
    values = {k: row[k] for k in CSV_COLUMNS}
    if any(v is None or v == "" for v in values.values()):
        raise ValueError("empty field")
    extra = row.get("time_of_max_downward_s")
    cut = row.get("truncated")
    case = CaseResult(
        speed_m_s=float(values["wod_speed_kn"]) * KNOT_M_S,
        direction_rad=math.radians(float(values["wod_dir_deg"])),
        min_clearance_m=float(values["min_clearance_m"]),
        max_downward_tip_deflection_m=float(values["max_downward_tip_deflection_m"]),
        safe=bool(int(values["safe"])),
        strike=bool(int(values["strike"])),
        time_of_min_clearance_s=float(values["time_of_min_clearance_s"]),
        wall_time_s=float(values["wall_time_s"]),
        time_of_max_downward_s=float(extra) if extra not in (None, "") else math.nan,
        truncated=bool(int(cut)) if cut not in (None, "") else False,
        model=_model(row.get("model")),
    )
    return case, str(values["setup_id"])


def write_csv_header(stream: TextIO) -> Any:
    """Write the header of a cases CSV and return the writer."""
    writer = csv.writer(stream)
    writer.writerow(CSV_COLUMNS + OPTIONAL_CSV_COLUMNS)
    stream.flush()
    return writer


def write_csv_row(writer: Any, stream: TextIO, result: CaseResult, setup_id: str,
                  optional: bool | int = True) -> None:
    """Append one case and flush (and fsync), so an interrupted sweep keeps it.

    ``optional``: the optional columns of the file (as :func:`case_to_row`).

    Raises
    ------
    ConfigError
        A truncated case for a file without the ``truncated`` column.
    """
    n = _n_optional(optional)
    if result.truncated and n < 2:
        raise ConfigError("truncated case: the cases CSV has no 'truncated' column (written by an older "
                          "version); write to a new file", field="csv")
    if result.model != "full" and n < 3:
        raise ConfigError(f"{result.model}-model case: the cases CSV has no 'model' column (written by an "
                          "older version); write to a new file", field="csv")
    writer.writerow(case_to_row(result, setup_id, optional))
    stream.flush()
    try:
        os.fsync(stream.fileno())
    except (OSError, AttributeError, ValueError):
        pass


def optional_columns(path: Path) -> int:
    """How many of :data:`OPTIONAL_CSV_COLUMNS` the CSV's header has, in order (appended rows carry those)."""
    with path.open(newline="") as handle:
        header = next(csv.reader(handle), [])
    n = 0
    for column in OPTIONAL_CSV_COLUMNS:
        if column not in header:
            break
        n += 1
    return n


def end_partial_line(path: Path) -> None:
    """Drop a truncated last line (a sweep killed while writing) before appending."""
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        cut = data.rfind(b"\n")
        path.write_bytes(data[: cut + 1] if cut >= 0 else b"")


def open_for_append(path: Path) -> tuple[TextIO, Any, int]:
    """Open a cases CSV to add rows: ``(stream, writer, optional_columns)``.

    A missing or empty file gets the header; an existing one loses a truncated last line and
    keeps its columns (rows appended to an older file leave out the optional columns it lacks;
    ``optional_columns`` is their count, for :func:`write_csv_row`).
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.stat().st_size == 0:
        stream = path.open("w", newline="")
        return stream, write_csv_header(stream), len(OPTIONAL_CSV_COLUMNS)
    end_partial_line(path)
    optional = optional_columns(path)
    stream = path.open("a", newline="")
    return stream, csv.writer(stream), optional


def iter_csv_cases(path: Path) -> Iterator[tuple[CaseResult, str]]:
    """Every readable row of a cases CSV as ``(case, setup_id)``; unreadable rows skipped."""
    if not path.exists():
        return
    with path.open(newline="") as handle:
        reader = csv.DictReader(handle)
        if not set(CSV_COLUMNS) <= set(reader.fieldnames or ()):
            raise ConfigError(f"{path}: not an envelope cases CSV (columns {', '.join(CSV_COLUMNS)})")
        for row in reader:
            try:
                yield case_from_row(row)
            except (TypeError, ValueError, KeyError):
                continue  # e.g. a line truncated by an interrupted run


def read_cases_csv(path: str | Path, setup_id: str | Collection[str] | None = None) -> list[CaseResult]:
    """Read the cases of a CSV written by :func:`write_csv_row`.

    Parameters
    ----------
    path
        The CSV file.
    setup_id
        When given, every row must carry this setup id, or one of these ids (a resume cannot
        mix setups; a screened envelope's file holds its full and its reduced setup's rows).

    Raises
    ------
    ConfigError
        Missing columns, unreadable numbers, or rows of another setup (field ``resume``). A
        truncated last line (a sweep killed while writing) is skipped.
    """
    path = Path(path)
    allowed = None if setup_id is None else ({setup_id} if isinstance(setup_id, str) else set(setup_id))
    results: list[CaseResult] = []
    with path.open(newline="") as handle:
        lines = handle.read().splitlines()
    if not lines:
        return results
    reader = csv.DictReader(lines)
    missing = set(CSV_COLUMNS) - set(reader.fieldnames or ())
    if missing:
        raise ConfigError(f"{path}: not an envelope cases CSV (missing columns: {', '.join(sorted(missing))})")
    rows = list(reader)
    for number, row in enumerate(rows, start=2):
        try:
            result, row_setup = case_from_row(row)
        except (TypeError, ValueError, KeyError) as exc:
            if number == len(rows) + 1:
                break  # truncated last line of an interrupted sweep
            raise ConfigError(f"{path}:{number}: unreadable envelope case row "
                              f"({type(exc).__name__}: {exc}; columns {', '.join(CSV_COLUMNS)})") from None
        if allowed is not None and row_setup not in allowed:
            raise ConfigError(
                f"resume: {path} was written for another setup (setup_id {row_setup}, "
                f"this run {' or '.join(sorted(allowed))}: config, profile, gust, roll, criterion, settings, "
                "--member-model or --screen differ); write to another cases file or do not resume", field="resume")
        results.append(result)
    return results
