"""``python -m pneumatic_gym.identify {fit,design,synth}``: help, usage errors, output folder, outputs.

A bad option or input file is a usage error (exit 2, one line naming it, no traceback) before the
fit; a failed run leaves no params.json that ``ActuatorParams.load`` would take for a result.
"""

import os
import re

import numpy as np
import pytest

import pneumatic_gym as pg
from pneumatic_gym.identify import __main__ as cli_main
from pneumatic_gym.identify import fit_report, synth_log, validation, write_log
from pneumatic_gym.identify.__main__ import main

CHEAP = ["--fit", "load_mass_kg", "--maxiter", "0", "--polish-nfev", "1", "--no-figures"]


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    """A 0.3 s synthetic log with pressures (enough for a one-field, one-evaluation fit)."""
    return str(write_log(synth_log(duration_s=0.3, seed=1), tmp_path_factory.mktemp("logs") / "rig.csv"))


def _no_fit(monkeypatch):
    """Make the fit itself fail the test: every refusal below must come before it."""
    monkeypatch.setattr(cli_main, "fit", lambda *a, **k: pytest.fail("the fit ran"))


# ---------------------------------------------------------------------------------- help
def _entries(text: str) -> list[str]:
    """The help text's option entries (a line starting '  -' or '  NAME' and its continuation)."""
    out: list[str] = []
    for line in text.splitlines():
        if re.match(r"^  \S", line):
            out.append(line)
        elif out and line.startswith("    "):
            out[-1] += " " + line.strip()
    return out


@pytest.mark.parametrize("argv", [["--help"], ["fit", "--help"], ["design", "--help"], ["synth", "--help"]])
def test_help_shows_each_default_once_and_no_machine_path(argv, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 0
    text = capsys.readouterr().out
    assert text.startswith("usage: python -m pneumatic_gym.identify")
    for entry in _entries(text):
        assert len(re.findall(r"\bdefault\b", entry.lower())) <= 1, entry  # not DEFAULT_FIT, a name
    assert os.getcwd() not in text and os.path.expanduser("~") + "/" not in text
    if argv[0] == "fit":
        for flag in ("--out", "--fit", "--holdout", "--bounds", "--parallel", "--no-figures", "LOGS"):
            assert flag in text


def test_validation_help(capsys):
    with pytest.raises(SystemExit) as e:
        validation.main(["--help"])
    assert e.value.code == 0
    for entry in _entries(capsys.readouterr().out):
        assert len(re.findall(r"\bdefault\b", entry.lower())) <= 1, entry


# ------------------------------------------------------------------------- usage errors
def _refused(argv, capsys) -> str:
    with pytest.raises(SystemExit) as e:
        main(argv)
    err = capsys.readouterr().err
    assert e.value.code == 2, err
    assert "Traceback" not in err
    return err


@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--bounds", "coulomb_frictoin=1:2"], "'coulomb_frictoin' is not a fitted field; valid: load_mass_kg"),
        (["--bounds", "coulomb_friction_n=1:2"], "'coulomb_friction_n' is not a fitted field"),  # not in --fit
        (["--bounds", "load_mass_kg=1"], "expected FIELD=LO:HI"),
        (["--bounds", "load_mass_kg=2:1"], "need finite LO < HI"),
        (["--max-current-a", "nan"], "--max-current-a = nan"),
        (["--max-current-a", "inf"], "--max-current-a = inf"),
        (["--max-current-a", "0"], "--max-current-a = 0.0"),
        (["--max-current-a", "-0.5"], "--max-current-a = -0.5"),
        (["--fit", ","], "--fit ',': names nothing"),
        (["--fit", "load_mass_kg,load_mass_kg"], "'load_mass_kg' is given twice"),
        (["--fit", "tube_model"], "a model switch"),
        (["--holdout", ","], "--holdout ',': names nothing"),
        (["--seed", "-1"], "--seed = -1"),
        (["--global-seconds", "nan"], "--global-seconds = nan"),
        (["--delay-samples", "1000"], "delay_samples = 1000: valid [0, 149] samples"),  # 301 samples // 2 - 1
    ],
)
def test_bad_fit_options_are_usage_errors(rig, tmp_path, capsys, monkeypatch, extra, needle):
    if "--delay-samples" not in extra:  # the one check that needs the logs runs in the fit
        _no_fit(monkeypatch)
    err = _refused(["fit", rig, "--out", str(tmp_path / "o"), *CHEAP, *extra], capsys)
    assert needle in err


def test_fit_needs_out(rig, capsys):
    assert "--out DIR is required" in _refused(["fit", rig], capsys)


@pytest.mark.parametrize(
    "content, needle",
    [
        ("not json", "not a parameter file as ActuatorParams.save writes it"),
        ('{"coulomb_frictoin": 1}', "unknown ActuatorParams field(s): ['coulomb_frictoin']"),
        ("[1, 2]", "expected a JSON object"),
        (None, "neither the preset 'paper' nor an existing JSON file"),
    ],
)
def test_a_bad_base_file_is_named(rig, tmp_path, capsys, monkeypatch, content, needle):
    _no_fit(monkeypatch)
    base = tmp_path / "base.json"
    if content is not None:
        base.write_text(content)
    err = _refused(["fit", rig, "--out", str(tmp_path / "o"), "--base", str(base), *CHEAP], capsys)
    assert "--base" in err and needle in err


@pytest.mark.parametrize("kind", ["binary", "npz"])
def test_a_file_that_is_not_a_log_is_a_usage_error(tmp_path, capsys, monkeypatch, kind):
    _no_fit(monkeypatch)
    path = tmp_path / ("rig.csv" if kind == "binary" else "rig.npz")
    path.write_bytes(bytes(range(256)) * 4 if kind == "binary" else b"PK\x03\x04" + bytes(64))
    err = _refused(["fit", str(path), "--out", str(tmp_path / "o"), *CHEAP], capsys)
    assert ("not a CSV text file" if kind == "binary" else "not a readable NPZ log") in err


@pytest.mark.parametrize("cmd", ["design", "synth"])
@pytest.mark.parametrize("value", ["-1", "nan", "inf", "0"])
def test_a_bad_duration_is_a_usage_error(tmp_path, capsys, cmd, value):
    assert f"--duration-s = {float(value)}" in _refused([cmd, str(tmp_path / "x.csv"), "--duration-s", value], capsys)
    assert not (tmp_path / "x.csv").exists()


def test_design_refuses_a_current_inside_the_valve_dead_band(tmp_path, capsys):
    """The spool opens past the overlap p_w - R_h: at x_s = K_sol i / (2 k_s), i.e. above
    2 k_s (p_w - R_h) / K_sol of the paper preset; the loop uses 90 % of the limit."""
    p = pg.ActuatorParams.paper()
    dead_band = 2 * p.spool_spring_n_per_m * (p.spool_half_width_m - p.port_radius_m) / p.solenoid_gain_n_per_a
    from pneumatic_gym.identify import design

    still = design(1.0, params=p, max_current_a=0.99 * dead_band / 0.9)  # the premise: it never moves
    assert np.ptp(still.x_nominal_m) < 1e-9
    err = _refused(["design", str(tmp_path / "d.csv"), "--max-current-a", "0.01"], capsys)
    assert f"below {dead_band / 0.9:.4g} A" in err and f"{dead_band:.4g} A dead band" in err
    assert not (tmp_path / "d.csv").exists()


# -------------------------------------------------------------------------- output folder
@pytest.mark.parametrize("case", ["file in place", "parent is a file", "read-only"])
def test_an_unwritable_output_folder_is_refused_before_the_fit(rig, tmp_path, capsys, monkeypatch, case):
    _no_fit(monkeypatch)
    out = tmp_path / "out"
    if case == "file in place":
        out.write_text("x")
        needle = "exists and is not a folder"
    elif case == "parent is a file":
        (tmp_path / "file").write_text("x")
        out = tmp_path / "file" / "out"
        needle = "cannot create the output folder"
    else:
        out.mkdir()
        out.chmod(0o555)
        needle = "not writable"
        if os.geteuid() == 0:  # root writes through the mode bits: give it a read-only folder's answer

            def denied(*_a, **_k):
                raise PermissionError(13, "Permission denied")

            monkeypatch.setattr(fit_report.tempfile, "TemporaryFile", denied)
    err = _refused(["fit", rig, "--out", str(out), *CHEAP], capsys)
    assert f"--out {out}: " in err and needle in err


# ------------------------------------------------------------------------------- outputs
def test_a_failed_write_leaves_no_params_json(rig, tmp_path, capsys, monkeypatch):
    """The report writer fails after the fit: no params.json, not even the previous run's."""
    out = tmp_path / "out"
    out.mkdir()
    pg.ActuatorParams.paper().save(out / "params.json")  # a previous run's result

    def no_space(*_a, **_k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(fit_report, "markdown", no_space)
    with pytest.raises(SystemExit) as e:
        main(["fit", rig, "--out", str(out), *CHEAP])
    assert e.value.code == 1
    assert "no params.json was written" in capsys.readouterr().err
    assert not (out / "params.json").exists()
    assert not [p.name for p in out.iterdir() if p.name.startswith(".tmp-")]


def test_outputs_are_atomic_and_params_json_comes_last(rig, tmp_path, monkeypatch):
    """Every output is renamed into place (atomic.atomic_path), params.json after all the others."""
    from pneumatic_gym import atomic

    out = tmp_path / "out"
    placed: list[str] = []
    real = os.replace

    def spy(src, dst):
        if os.path.dirname(os.fspath(dst)) == str(out):
            placed.append(os.path.basename(dst))
        real(src, dst)

    monkeypatch.setattr(atomic.os, "replace", spy)
    assert main(["fit", rig, "--out", str(out), *CHEAP, "--figures"]) == 0
    assert sorted(placed) == sorted(["fit_rig.png", "fit.json", "report.md", "randomization.json", "params.json"])
    assert placed[-1] == "params.json"
    assert sorted(p.name for p in out.iterdir()) == sorted(placed)  # no temporary file left
    pg.ActuatorParams.load(out / "params.json")
