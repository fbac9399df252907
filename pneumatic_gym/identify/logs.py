"""Measurement logs of the rig: reading, writing and validating them (SI units throughout).

A log is one row per sample at a fixed rate. CSV (header row, comma separated, UTF-8 with or
without the byte-order mark a spreadsheet export writes) or NPZ (one array per column) with the columns

| column   | unit | required | meaning |
|----------|------|----------|---------|
| `t_s`    | s    | yes      | sample time, strictly increasing, uniform |
| `i1_a`   | A    | yes      | solenoid current of valve 1 (cap side), held until the next sample |
| `i2_a`   | A    | yes      | solenoid current of valve 2 (rod side) |
| `x_m`    | m    | yes      | rod position, 0 = mid-stroke, + extends the rod |
| `p1_pa`  | Pa   | no       | absolute pressure of chamber 1 |
| `p2_pa`  | Pa   | no       | absolute pressure of chamber 2 |
| `f_ext_n`| N    | no       | external force on the rod, + opposes + motion |

The checks catch the usual mistakes (mm instead of m, bar or gauge instead of absolute Pa,
mA instead of A, ms instead of s, a column given twice, a file that is not a log) with an error
that names the column, the row and the valid range.
"""

from __future__ import annotations

import csv
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..atomic import atomic_path
from ..envs.task import MAX_CURRENT_A
from ..params import ActuatorParams

REQUIRED = ("t_s", "i1_a", "i2_a", "x_m")
OPTIONAL = ("p1_pa", "p2_pa", "f_ext_n")
COLUMNS = REQUIRED + OPTIONAL
# MAX_CURRENT_A: the default valve current limit [A], the env's ``max_current_a``; a log beyond it is rejected
TIME_JITTER = 0.01
"""Largest allowed relative deviation of a sample interval from the mean interval."""
MAX_SAMPLE_DT_S = 0.1
"""Largest plausible sample interval [s]: 20x the ~5 ms spool time constant, so a slower log shows
no valve dynamics; a 1 kHz log with its time in ms reads 1 s per sample and fails this."""
MAX_DURATION_S = 3600.0
"""Longest plausible log [s]: one replay costs ~6 ms per candidate and simulated second (sim.py),
so a fit's ~3000 candidates over an hour take days; a 20 s log with its time in ms reads 5.6 h."""


class LogError(ValueError):
    """A log is malformed; the message names the file, the column and the row."""


@dataclass
class Log:
    """A validated log: equally spaced samples, SI units; absent optional columns are None."""

    t_s: np.ndarray
    i1_a: np.ndarray
    i2_a: np.ndarray
    x_m: np.ndarray
    p1_pa: np.ndarray | None = None
    p2_pa: np.ndarray | None = None
    f_ext_n: np.ndarray | None = None
    name: str = "log"

    @property
    def sample_dt_s(self) -> float:
        return float((self.t_s[-1] - self.t_s[0]) / (len(self.t_s) - 1))

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0])

    @property
    def has_pressures(self) -> bool:
        return self.p1_pa is not None and self.p2_pa is not None

    @property
    def currents(self) -> np.ndarray:
        return np.column_stack([self.i1_a, self.i2_a])

    def head(self, duration_s: float) -> Log:
        """The first ``duration_s`` seconds (for a cheap global search stage)."""
        n = min(len(self.t_s), int(round(duration_s / self.sample_dt_s)) + 1)
        cut = {c: (None if getattr(self, c) is None else getattr(self, c)[:n]) for c in COLUMNS}
        return Log(**cut, name=self.name)  # type: ignore[arg-type]  # optional columns stay None

    def columns(self) -> dict[str, np.ndarray]:
        return {c: getattr(self, c) for c in COLUMNS if getattr(self, c) is not None}


def read_log(path: str | Path, params: ActuatorParams | None = None, max_current_a: float = MAX_CURRENT_A) -> Log:
    """Read and validate a CSV or NPZ log (see the module doc for the columns)."""
    path = Path(path)
    if not path.is_file():
        raise LogError(f"{path}: no such file" if not path.exists() else f"{path}: not a file")
    raw = _read_npz(path) if path.suffix.lower() == ".npz" else _read_csv(path)
    return validate(raw, params, max_current_a, name=path.name)


def _read_npz(path: Path) -> dict[str, np.ndarray]:
    # np.load raises a zoo of errors on a damaged archive (zip, pickle, header, dtype): one message
    try:
        z = np.load(path, allow_pickle=False)
        if not isinstance(z, np.lib.npyio.NpzFile):  # a .npy file renamed: one array, no column names
            raise ValueError("one array, not an archive of named columns")
        with z:
            return {k: np.asarray(z[k], dtype=np.float64).ravel() for k in z.files}
    except (OSError, ValueError, TypeError, EOFError, zipfile.BadZipFile) as exc:
        raise LogError(
            f"{path}: not a readable NPZ log ({type(exc).__name__}: {exc}); expected an archive of one "
            f"numeric array per column, as np.savez(path, t_s=..., i1_a=..., ...) writes"
        ) from None


def _read_csv(path: Path) -> dict[str, np.ndarray]:
    try:  # utf-8-sig: a spreadsheet's byte-order mark would otherwise glue itself to the first name
        with open(path, newline="", encoding="utf-8-sig") as fh:
            rows = [r for r in csv.reader(fh) if r and not r[0].lstrip().startswith("#")]
    except (UnicodeDecodeError, csv.Error) as exc:
        raise LogError(
            f"{path}: not a CSV text file ({exc}); expected UTF-8 text with a header row of column names "
            f"(an NPZ log needs the .npz suffix)"
        ) from None
    if not rows:
        raise LogError(f"{path}: empty file")
    header = [h.strip() for h in rows[0]]
    twice = sorted({h for h in header if header.count(h) > 1})
    if twice:  # a dict would silently keep the last of them
        raise LogError(f"{path}: column(s) {twice} appear more than once in the header; give each column once")
    data = {h: np.empty(len(rows) - 1) for h in header}
    for k, r in enumerate(rows[1:]):
        if len(r) != len(header):
            raise LogError(f"{path}: data row {k} has {len(r)} fields, the header has {len(header)}")
        for h, v in zip(header, r):
            try:
                data[h][k] = float(v) if v.strip() else np.nan
            except ValueError:
                raise LogError(f"{path}: column {h!r}, data row {k}: {v!r} is not a number") from None
    return data


def validate(
    raw: dict[str, np.ndarray],
    params: ActuatorParams | None = None,
    max_current_a: float = MAX_CURRENT_A,
    name: str = "log",
) -> Log:
    """A :class:`Log` from ``{column: array}``; :class:`LogError` names what is wrong."""
    params = ActuatorParams.paper() if params is None else params
    missing = [c for c in REQUIRED if c not in raw]
    if missing:
        raise LogError(
            f"{name}: missing required column(s) {missing}; required {list(REQUIRED)}, "
            f"optional {list(OPTIONAL)}; got {sorted(raw)}"
        )
    unknown = sorted(set(raw) - set(COLUMNS))
    if unknown:
        raise LogError(f"{name}: unknown column(s) {unknown}; valid {list(COLUMNS)} (SI units in the name)")
    cols = {c: np.asarray(raw[c], dtype=np.float64).ravel() for c in COLUMNS if c in raw}
    n = len(cols["t_s"])
    if n < 3:
        raise LogError(f"{name}: {n} rows; need at least 3 samples")
    for c, v in cols.items():
        if len(v) != n:
            raise LogError(f"{name}: column {c!r} has {len(v)} rows, t_s has {n}")
        bad = np.flatnonzero(~np.isfinite(v))
        if bad.size:
            raise LogError(
                f"{name}: column {c!r} has a NaN/inf (or empty field) in data row {bad[0]} ({bad.size} in all)"
            )
    dt = np.diff(cols["t_s"])
    if np.any(dt <= 0):
        k = int(np.flatnonzero(dt <= 0)[0])
        raise LogError(
            f"{name}: t_s is not strictly increasing at data row {k + 1} "
            f"({cols['t_s'][k]:.9g} s -> {cols['t_s'][k + 1]:.9g} s)"
        )
    _check_seconds(name, cols["t_s"], dt)
    mean = (cols["t_s"][-1] - cols["t_s"][0]) / (n - 1)
    dev = np.abs(dt - mean) / mean
    if np.any(dev > TIME_JITTER):
        k = int(np.argmax(dev))
        raise LogError(
            f"{name}: uneven sampling: interval after data row {k} is {dt[k]:.6g} s, the mean is "
            f"{mean:.6g} s (allowed deviation {TIME_JITTER:.0%}); resample to a fixed rate"
        )
    half = 0.5 * params.stroke_m
    _range(
        name,
        "x_m",
        cols["x_m"],
        -half - 1e-3,
        half + 1e-3,
        "m",
        "x = 0 is mid-stroke in metres; a position in mm, or one measured from a stroke end, fails this",
    )
    for c in ("i1_a", "i2_a"):
        _range(
            name,
            c,
            cols[c],
            -max_current_a,
            max_current_a,
            "A",
            "currents in A (mA fails this); pass a larger max_current_a if your valve allows more",
        )
    for c in ("p1_pa", "p2_pa"):
        if c in cols:
            _range(
                name,
                c,
                cols[c],
                1e4,
                2.0 * params.supply_pressure_pa,
                "Pa",
                "absolute pressure in Pa; bar, kPa or gauge pressure fail this",
            )
    if ("p1_pa" in cols) != ("p2_pa" in cols):
        raise LogError(f"{name}: log both p1_pa and p2_pa, or neither")
    if "f_ext_n" in cols:
        _range(name, "f_ext_n", cols["f_ext_n"], -1e5, 1e5, "N", "force in N")
    return Log(**cols, name=name)


def _check_seconds(name: str, t: np.ndarray, dt: np.ndarray) -> None:
    """LogError unless t_s looks like seconds: a plausible sample interval and length."""
    med, span = float(np.median(dt)), float(t[-1] - t[0])
    if med > MAX_SAMPLE_DT_S:
        raise LogError(
            f"{name}: t_s has a median sample interval of {med:.6g} s, more than {MAX_SAMPLE_DT_S:g} s; the time "
            f"column must be in seconds (a 1 kHz log in ms reads 1 s per sample): divide it by 1000"
        )
    if span > MAX_DURATION_S:
        raise LogError(
            f"{name}: t_s spans {span:.6g} s ({span / 3600:.3g} h), more than {MAX_DURATION_S:g} s; the time "
            f"column must be in seconds (a log in ms reads 1000x too long; sample interval {med:.6g} s)"
        )


def _range(name, col, v, lo, hi, unit, hint):
    bad = np.flatnonzero((v < lo) | (v > hi))
    if bad.size:
        k = int(bad[0])
        raise LogError(
            f"{name}: column {col!r}, data row {k}: {v[k]:.6g} is outside the valid range "
            f"[{lo:.6g}, {hi:.6g}] {unit} ({bad.size} rows in all); {hint}"
        )


def write_log(log: Log, path: str | Path) -> Path:
    """Write ``log`` as CSV (or NPZ if the suffix is .npz), atomically; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    cols = log.columns()
    with atomic_path(path) as tmp:  # the temporary name keeps the suffix: np.savez adds none
        if path.suffix.lower() == ".npz":
            np.savez(tmp, **cols)  # type: ignore[arg-type]  # numpy's stub types the first keyword
        else:
            with open(tmp, "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(list(cols))
                for row in zip(*cols.values()):
                    w.writerow([f"{v:.9g}" for v in row])
    return path
