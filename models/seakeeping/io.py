"""Reading and writing RAO tables.

The bottom reader and writer of the package (it imports only `rao`); a Capytaine dataset in NetCDF is read
by `bem.read_capytaine_netcdf`, which solves its RAOs. The format:

* liftplan RAO CSV (`write_rao_csv` / `read_rao_csv`): one row per (frequency, heading, dof),
  columns ``omega_rad_s`` (or ``frequency_hz`` or ``period_s``), ``heading_deg``, ``dof``,
  ``amplitude``, ``phase_deg`` (or ``phase_rad``); ``# key: value`` header lines state the
  conventions, ``phase_convention`` (lead | lag) and ``heading_convention`` (mu | following | head |
  head_clockwise, see `rao.heading_to_mu`) being required, ``rotation_units`` (rad/m | deg/m)
  optional (default rad/m).
"""
from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from ..errors import LiftplanError
from ..files import read_text, write_atomic
from .rao import DOFS, ROTATIONAL, RAOTable, heading_to_mu, phase_to_lead

FREQUENCY_COLUMNS = {"omega_rad_s": "omega", "frequency_hz": "hz", "period_s": "period"}
RAO_FORMAT = "liftplan.rao/1"
MAX_TABLE_ROWS = 200_000     # data rows of a table read (the shipped RAO table has 7056)


def _to_omega(values: np.ndarray, kind: str) -> np.ndarray:
    if kind == "omega":
        return values
    if kind == "hz":
        return 2.0 * np.pi * values
    return 2.0 * np.pi / values


def _atomic_write(path: Path, text: str) -> None:
    write_atomic(path, text, newline="")


def write_rao_csv(table: RAOTable, path) -> Path:
    """Write a RAO table as liftplan CSV (written atomically). Frequencies as omega in rad/s, phases as
    leads in degrees relative to the wave elevation at G, headings mu."""
    path = Path(path)
    lines = ["# liftplan RAO table",
             f"# format: {RAO_FORMAT}",
             "# amplitude_units: m/m for surge, sway, heave; rad/m for roll, pitch, yaw (per metre wave amplitude)",
             "# rotation_units: rad/m",
             "# phase_convention: lead",
             "# phase_reference: wave elevation at G; response = amplitude * zeta_a * cos(omega_e t + phase) "
             "(Journee & Massie eqs. 6.9-6.10)",
             "# heading_convention: mu",
             "# heading_definition: mu = 0 following waves, 90 waves travelling to port (from starboard), "
             "180 head waves",
             "# frequency: omega_rad_s is the wave frequency in the earth-bound frame",
             f"# speed_m_s: {table.speed:.6g}"]
    for key, value in table.meta.items():
        lines.append(f"# {key}: {value}")
    lines.append("omega_rad_s,heading_deg,dof,amplitude,phase_deg")
    amp, ph = np.abs(table.values), np.degrees(np.angle(table.values))
    for j, dof in enumerate(DOFS):
        for h, heading in enumerate(table.heading_deg):
            for i, w in enumerate(table.omega):
                lines.append(f"{w:.8g},{heading:.6g},{dof},{amp[i, h, j]:.8e},{ph[i, h, j]:.6f}")
    _atomic_write(path, "\n".join(lines) + "\n")
    return path


def _read_header_and_rows(path: Path):
    text = read_text(path, "table")
    meta, rows, header, header_line = {}, [], None, None
    for lineno, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            body = stripped[1:].strip()
            if ":" in body:
                key, value = body.split(":", 1)
                meta[key.strip().lower()] = value.strip()
            continue
        try:
            cells = next(csv.reader([stripped]))
        except csv.Error as err:
            raise LiftplanError(f"not CSV: {err}", file=str(path), line=lineno) from None
        if header is None:
            header, header_line = [c.strip().lower() for c in cells], lineno
        else:
            rows.append((lineno, [c.strip() for c in cells]))
            if len(rows) > MAX_TABLE_ROWS:
                raise LiftplanError(f"more than {MAX_TABLE_ROWS} data rows", file=str(path), line=lineno,
                                    valid=f"at most {MAX_TABLE_ROWS} rows (frequencies x headings x dofs)")
    if header is None:
        raise LiftplanError("no column header found", file=str(path))
    return meta, header, header_line, rows


# stated ranges of the table's numbers, wide enough for any vessel (a response of 100 m or rad per metre of wave
# is a typo), so that no value overflows the spectra downstream
_COLUMN_RANGES = {"amplitude": (0.0, 100.0), "omega_rad_s": (1e-6, 100.0), "frequency_hz": (1e-6, 20.0),
                  "period_s": (0.05, 1e4), "heading_deg": (-720.0, 720.0), "phase_deg": (-1e4, 1e4),
                  "phase_rad": (-200.0, 200.0)}
# header lines read as numbers downstream, with their stated ranges (SI)
_NUMERIC_META = {"speed_m_s": (-30.0, 30.0), "zg_m": (-1000.0, 1000.0), "natural_period_*": (0.0, 1e4)}


def _float(cell: str, path, lineno: int | None, key: str) -> float:
    try:
        v = float(cell)
    except ValueError:
        raise LiftplanError(f"'{cell}' is not a number", file=str(path), line=lineno, key=key) from None
    if not math.isfinite(v):
        raise LiftplanError(f"{key} is {cell}", file=str(path), line=lineno, key=key, valid="a finite number")
    lo, hi = _COLUMN_RANGES.get(key, (-math.inf, math.inf))
    if not lo <= v <= hi:
        raise LiftplanError(f"{key} {cell} is out of range", file=str(path), line=lineno, key=key,
                            valid=f"{lo:g} .. {hi:g}")
    return v


def _require_columns(header, required, path, line):
    missing = [c for c in required if c not in header]
    if missing:
        raise LiftplanError(f"missing column(s) {', '.join(missing)}", file=str(path), line=line, key=missing[0],
                            valid="columns " + ", ".join(required))


def _frequency_column(header, path, line):
    found = [c for c in FREQUENCY_COLUMNS if c in header]
    if len(found) != 1:
        raise LiftplanError("need exactly one frequency column" + (f", found {found}" if found else ""),
                            file=str(path), line=line, key="frequency", valid=", ".join(FREQUENCY_COLUMNS))
    return found[0]


def _check_monotonic(freqs, lines, path, what):
    d = np.diff(freqs)
    if d.size and not (np.all(d > 0) or np.all(d < 0)):
        i = int(np.argmax(d <= 0)) if np.any(d > 0) and d[0] > 0 else int(np.argmax(d >= 0))
        raise LiftplanError(f"frequencies of {what} are not monotonic ({freqs[i]:g} then {freqs[i + 1]:g})",
                            file=str(path), line=lines[i + 1], key="frequency",
                            valid="strictly increasing or strictly decreasing within each heading and dof")


def _rotation_scale(units: str, path) -> float:
    if units in ("rad/m", "rad"):
        return 1.0
    if units in ("deg/m", "deg"):
        return np.pi / 180.0
    raise LiftplanError(f"unknown rotation unit '{units}'", file=str(path), key="rotation_units",
                        valid="rad/m, deg/m")


def _assemble(path, entries, speed, meta) -> RAOTable:
    """entries: dict (omega, mu, dof) -> (complex value, line)."""
    omegas = np.unique([k[0] for k in entries])
    mus = np.unique([k[1] for k in entries])
    if omegas.size * mus.size * 6 != len(entries):   # checked before the grid is allocated
        raise LiftplanError(f"{len(entries)} rows for {omegas.size} frequencies x {mus.size} headings x 6 dofs "
                            f"({omegas.size * mus.size * 6 - len(entries)} missing); the table must be a full grid",
                            file=str(path))
    values = np.zeros((omegas.size, mus.size, 6), complex)
    index_w = {w: i for i, w in enumerate(omegas)}
    index_h = {h: i for i, h in enumerate(mus)}
    seen = np.zeros(values.shape, bool)
    for (w, h, dof), (val, _line) in entries.items():
        values[index_w[w], index_h[h], DOFS.index(dof)] = val
        seen[index_w[w], index_h[h], DOFS.index(dof)] = True
    if not seen.all():
        i, h, j = np.argwhere(~seen)[0]
        raise LiftplanError(f"no row for omega = {omegas[i]:.6g} rad/s, heading mu = {mus[h]:g} deg, dof {DOFS[j]} "
                            f"({np.count_nonzero(~seen)} missing of {seen.size}); the table must be a full grid",
                            file=str(path))
    return RAOTable(omegas, mus, values, speed=speed, source=str(path), meta=meta)


def _wrap_mu(mu: float) -> float:
    m = float(np.mod(mu, 360.0))
    return 0.0 if abs(m - 360.0) < 1e-9 else round(m, 9)


def read_rao_csv(path) -> RAOTable:
    """Read a liftplan RAO CSV (see the module docstring); every problem is a `LiftplanError` naming
    the file, the line and what would be valid."""
    path = Path(path)
    meta, header, hline, rows = _read_header_and_rows(path)
    for key, valid in (("phase_convention", "lead, lag"), ("heading_convention", "mu, following, head, head_clockwise")):
        if key not in meta:
            raise LiftplanError(f"header line '# {key}: ...' is missing", file=str(path), key=key, valid=valid)
    fcol = _frequency_column(header, path, hline)
    pcol = [c for c in ("phase_deg", "phase_rad") if c in header]
    _require_columns(header, [fcol, "heading_deg", "dof", "amplitude"], path, hline)
    if len(pcol) != 1:
        raise LiftplanError("need exactly one phase column", file=str(path), line=hline, key="phase",
                            valid="phase_deg, phase_rad")
    rot = _rotation_scale(meta.get("rotation_units", "rad/m"), path)
    col = {c: header.index(c) for c in header}
    heading_to_mu(0.0, meta["heading_convention"], str(path))
    phase_to_lead(0.0, meta["phase_convention"], "deg", str(path))
    entries, blocks = {}, {}
    for lineno, cells in rows:
        if len(cells) != len(header):
            raise LiftplanError(f"{len(cells)} cells, the header has {len(header)}", file=str(path), line=lineno)
        dof = cells[col["dof"]].lower()
        if dof not in DOFS:
            raise LiftplanError(f"unknown dof '{cells[col['dof']]}'", file=str(path), line=lineno, key="dof",
                                valid=", ".join(DOFS))
        f = _float(cells[col[fcol]], path, lineno, fcol)
        if f <= 0:
            raise LiftplanError(f"{fcol} = {f:g} must be positive", file=str(path), line=lineno, key=fcol)
        heading = _float(cells[col["heading_deg"]], path, lineno, "heading_deg")
        amp = _float(cells[col["amplitude"]], path, lineno, "amplitude")
        if amp < 0:
            raise LiftplanError(f"amplitude {amp:g} is negative", file=str(path), line=lineno, key="amplitude")
        ph = _float(cells[col[pcol[0]]], path, lineno, pcol[0])
        lead = float(phase_to_lead(ph, meta["phase_convention"], pcol[0][6:], str(path)))
        mu = _wrap_mu(float(heading_to_mu(heading, meta["heading_convention"], str(path))))
        w = float(_to_omega(np.array(f), FREQUENCY_COLUMNS[fcol]))
        if ROTATIONAL[DOFS.index(dof)]:
            amp *= rot
        key = (w, mu, dof)
        if key in entries:
            raise LiftplanError(f"duplicate row for {fcol} {f:g}, heading {heading:g}, dof {dof} "
                                f"(first on line {entries[key][1]})", file=str(path), line=lineno)
        entries[key] = (amp * np.exp(1j * lead), lineno)
        blocks.setdefault((heading, dof), []).append((f, lineno))
    if not entries:
        raise LiftplanError("no data rows", file=str(path))
    for (heading, dof), lst in blocks.items():
        _check_monotonic(np.array([x[0] for x in lst]), [x[1] for x in lst], path, f"heading {heading:g} {dof}")
    speed = _float(meta.get("speed_m_s", "0"), path, None, "speed_m_s")
    for key, (lo, hi) in _NUMERIC_META.items():
        for name in [k for k in meta if k == key or (key.endswith("*") and k.startswith(key[:-1]))]:
            x = _float(meta[name], path, None, name)
            if not lo <= x <= hi:
                raise LiftplanError(f"header '# {name}: {meta[name]}' is out of range", file=str(path), key=name,
                                    valid=f"{lo:g} .. {hi:g}")
    keep = {k: v for k, v in meta.items() if k.startswith(("natural_period", "vessel", "method", "mesh", "computed", "zg_m"))}
    return _assemble(path, entries, speed, keep)
