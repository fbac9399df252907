"""Log files that are not what the reader expects: each gets a LogError naming what is wrong.

The cases are the mistakes of a real export: a spreadsheet's byte-order mark, a column given
twice, the time in milliseconds, a binary or damaged file under a log's name.
"""

import numpy as np
import pytest

from pneumatic_gym.identify import LogError, read_log, synth_log, validate, write_log
from pneumatic_gym.identify.logs import MAX_DURATION_S, MAX_SAMPLE_DT_S

HEADER = "t_s,i1_a,i2_a,x_m"
ROWS = "".join(f"{k * 1e-3:.3f},0.1,-0.1,0\n" for k in range(5))  # 1 kHz, 5 samples


def test_a_byte_order_mark_is_accepted(tmp_path):
    """Spreadsheets write UTF-8 with a BOM; it must not glue itself to the first column name."""
    path = tmp_path / "export.csv"
    path.write_text(HEADER + "\n" + ROWS, encoding="utf-8-sig")
    assert path.read_bytes().startswith(b"\xef\xbb\xbf")
    log = read_log(path)
    assert log.sample_dt_s == pytest.approx(1e-3) and len(log.t_s) == 5


def test_a_column_given_twice_is_named(tmp_path):
    path = tmp_path / "twice.csv"
    rows = "".join(f"{k * 1e-3:.3f},0.1,-0.1,0,0.002\n" for k in range(5))
    path.write_text(HEADER + ",x_m\n" + rows)
    with pytest.raises(LogError, match=r"column\(s\) \['x_m'\] appear more than once"):
        read_log(path)


def _raw(t):
    n = len(t)
    return {"t_s": t, "i1_a": np.zeros(n), "i2_a": np.zeros(n), "x_m": np.zeros(n)}


def test_time_in_milliseconds_is_refused_with_the_measured_interval():
    """A 3 s log at 1 kHz with its time in ms reads as 1 s per sample and 3000 s long."""
    t_ms = np.arange(3001) * 1.0  # 1 kHz: 1 ms apart, written as milliseconds
    with pytest.raises(LogError, match=r"median sample interval of 1 s.*must be in seconds"):
        validate(_raw(t_ms))
    assert 1.0 > MAX_SAMPLE_DT_S


def test_a_long_log_in_milliseconds_is_refused():
    """20 s at 20 kHz in ms: 0.05 ms reads as 0.05 s (within the interval limit), 20000 s long."""
    t_ms = np.arange(400_001) * 0.05
    assert 0.05 < MAX_SAMPLE_DT_S
    assert 20_000 > MAX_DURATION_S
    with pytest.raises(LogError, match=r"t_s spans 20000 s .*must be in seconds"):
        validate(_raw(t_ms))


def test_a_binary_file_is_not_a_csv(tmp_path):
    path = tmp_path / "rig.csv"
    path.write_bytes(bytes(range(256)) * 8)
    with pytest.raises(LogError, match="not a CSV text file"):
        read_log(path)


@pytest.mark.parametrize("damage", ["garbage", "truncated", "npy"])
def test_a_damaged_npz_is_named(tmp_path, damage):
    path = tmp_path / "rig.npz"
    if damage == "garbage":
        path.write_bytes(b"PK\x03\x04" + bytes(200))
    elif damage == "truncated":
        write_log(synth_log(duration_s=0.05, seed=0), path)
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    else:  # one array saved with np.save, renamed
        with open(path, "wb") as fh:
            np.save(fh, np.zeros(10))
    with pytest.raises(LogError, match="not a readable NPZ log"):
        read_log(path)


def test_a_folder_is_not_a_log(tmp_path):
    with pytest.raises(LogError, match="not a file"):
        read_log(tmp_path)


def test_written_logs_leave_no_temporary_file(tmp_path):
    for name in ("a.csv", "b.npz"):
        write_log(synth_log(duration_s=0.05, seed=0), tmp_path / name)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv", "b.npz"]
