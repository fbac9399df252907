"""Writing the calibrated ``paper`` preset: values, per-field provenance and the report."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pneumatic_gym as pg
from pneumatic_gym.atomic import atomic_write_text

from . import space as S

PRESET_PATH = Path(pg.__file__).parent / "data" / "paper_preset.json"

FIXED_NOTES = {  # (source, note) of the fields the calibration sets but does not search
    "spool_spring_n_per_m": ("assumed", "docs/model.md#parameter-ranges: k_s ~ 4e3 N/m per spring (R&H-scale valve)"),
    "spool_mass_kg": ("assumed", "docs/model.md#parameter-ranges: M_s ~ 0.01 kg"),
    "spool_travel_m": ("assumed", "p_w + R_h: the spool's travel ends where the ports are fully open"),
    "port_count": (
        "sourced",
        "R&H valve, third-party transcription; the effective area is carried by the calibrated discharge coefficients",
    ),
    "port_radius_m": ("sourced", "R&H valve, third-party transcription"),
    "spool_half_width_m": ("sourced", "R&H valve, third-party transcription (0.1 mm overlap)"),
    "leak_discharge_coeff": ("assumed", "1: folded into the calibrated leak areas"),
    "heat_transfer_diameter_m": (
        "assumed",
        "bore: the gas exchanges heat with the inner wall; the "
        "difference to the paper's external diameter is absorbed by lambda0",
    ),
    "tube_volume_in_chamber": (
        "derived",
        "0: a 0.2-1 m x 2.5-6 mm tube adds 1-28 cm3 per side, which caps "
        "the 250 N hit far below the paper's ~6 MPa (see calibration.pipe_evidence)",
    ),
}


def _fmt(x: float) -> str:
    return f"{x:.3g}"


def _tube_note(report: dict) -> tuple[str, str]:
    ev = report.get("pipe_evidence")
    if not ev:
        return "assumed", "R&H pipe model carries no volume"
    w = ev["with_tube_volume"]
    return "derived", (
        f"0 (R&H: the pipe carries no volume): adding the calibrated tube's "
        f"{ev['tube_volume_m3'] * 1e6:.2f} cm3 to each dead volume gives a (h) peak of "
        f"{w['figures']['p2_peak_h'] / 1e6:.2f} MPa (paper ~6) and {w['passed']} figures passed "
        f"instead of {report['passed']} (calibration.pipe_evidence)"
    )


def provenance(params: pg.ActuatorParams, old: dict, report: dict | None = None) -> dict:
    """{field: {value, source, note}} for every field: calibrated, fixed, or kept from ``old``."""
    searched = {name: (lo, hi, why) for name, lo, hi, _, why in S.SPACE}
    out = {}
    for name, val in params.to_dict().items():
        if name == "load_mass_kg":
            val = 0.0  # the scenarios set the 5 kg of (b), (d)
        if name in searched:
            lo, hi, why = searched[name]
            entry = dict(
                source="calibrated",
                note=f"calibrated by studies/calibrate.py, range [{_fmt(lo)}, {_fmt(hi)}]; {why}",
            )
        elif name == "static_friction_n":
            lo, hi, _ = searched["static_ratio"]
            entry = dict(
                source="calibrated",
                note=f"calibrated by studies/calibrate.py as F_s/F_c in "
                f"[{_fmt(lo)}, {_fmt(hi)}] (ratio {params.static_friction_n / params.coulomb_friction_n:.3f})",
            )
        elif name == "tube_volume_in_chamber":
            src, note = _tube_note(report or {})
            entry = dict(source=src, note=note)
        elif name in FIXED_NOTES:
            src, note = FIXED_NOTES[name]
            entry = dict(source=src, note=note)
        else:
            entry = {k: old[name][k] for k in ("source", "note")}
        out[name] = dict(value=float(val), **entry)
    return out


def calibration_report(rows: list[dict], meta: dict, trade: dict, extra: dict | None = None) -> dict:
    """The "calibration" entry: method, per-figure simulated vs target and distance, trade-offs."""

    def num(x):
        return None if not math.isfinite(x) else float(x)

    figs = {
        r["key"]: dict(
            what=r["what"],
            unit=r["unit"],
            simulated=num(r["simulated"]),
            target=num(r["target"]),
            lo=num(r["lo"]),
            hi=num(r["hi"]),
            distance=round(r["distance"], 4),
            passed=r["passed"],
        )
        for r in rows
    }
    return dict(
        meta,
        figures=figs,
        passed=sum(r["passed"] for r in rows),
        total=len(rows),
        tradeoff=dict(
            alone=trade["alone"],
            all_at_once=trade["all_at_once"],
            worst_pair=trade["worst_pair"],
            worst_front=trade["worst_front"],
            joint=trade["joint"],
        ),
        **(extra or {}),
    )


def write_preset(params: pg.ActuatorParams, report: dict, path: Path = PRESET_PATH) -> Path:
    old = json.loads(path.read_text())
    doc = dict(
        description="paper preset: reproduces the paper's simulations (a)-(l); calibrated by "
        "studies/calibrate.py (see 'calibration' for each figure's distance from its target)",
        parameters=provenance(params, old["parameters"], report),
        calibration=report,
    )
    atomic_write_text(path, json.dumps(doc, indent=1) + "\n")
    return path
