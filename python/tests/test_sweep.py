"""rdaa.sweep against `rdaa sweep --out`: the same files and tables; Ctrl-C stops it cleanly."""

import csv
import os
import signal
import subprocess
import sys
import time

import pytest

import rdaa

from conftest import REPO

STUDY = "studies/thesis_sweep.rdaa"


def test_sweep_writes_the_cli_bytes_and_reads_them_back(cli, tmp_path):
    cli("sweep", STUDY, "--out", tmp_path / "cli", "--limit", 120, "-q")
    got = rdaa.sweep(STUDY, out=tmp_path / "py", limit=120, threads=2)
    for name in ("points.csv", "ranking.csv"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    assert got.evaluated == 120 and got.points_total == 1_400_000
    with open(tmp_path / "cli" / "points.csv", newline="") as f:
        rows = list(csv.reader(f))
    assert list(got.points.columns) == rows[0] and len(got.points) == 120
    for i, row in enumerate(rows[1:]):
        for name, cell in zip(rows[0], row):
            v = got.points[name].iloc[i]
            if cell == "":
                assert v != v  # NaN
            elif name not in ("violated",):
                assert float(cell) == float(v), (i, name)
    assert got.units["mass"] == "kg" and got.units["cost"] == "kg"


def test_sweep_refuses_an_existing_result_unless_forced(tmp_path):
    rdaa.sweep(STUDY, out=tmp_path, limit=8)
    with pytest.raises(OSError, match="points.csv"):
        rdaa.sweep(STUDY, out=tmp_path, limit=8)
    assert rdaa.sweep(STUDY, out=tmp_path, limit=8, force=True).evaluated == 8


def test_sweep_of_a_file_with_errors_raises_study_error():
    with pytest.raises(rdaa.StudyError) as info:
        rdaa.sweep("tests/fixtures/errors/001_missing_closing_brace.rdaa", limit=1)
    assert info.value.diagnostics[0].code == "E0100"


def test_ctrl_c_stops_the_sweep_with_a_valid_prefix(tmp_path):
    """SIGINT (Ctrl-C, Jupyter's interrupt) during a long sweep: KeyboardInterrupt, and the
    points.csv left is a prefix of the full result, which `rdaa sweep --resume` finishes."""
    out = tmp_path / "py"
    limit = 400_000
    code = f"import rdaa\nrdaa.sweep({STUDY!r}, out={str(out)!r}, limit={limit})\n"
    proc = subprocess.Popen([sys.executable, "-c", code], cwd=REPO, stderr=subprocess.PIPE, text=True)
    points = out / "points.csv"
    deadline = time.time() + 120
    # Interrupt once the first rows are on disk (the header alone is one line).
    while time.time() < deadline and proc.poll() is None:
        if points.exists() and points.read_bytes().count(b"\n") > 1:
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the sweep ended before it could be interrupted"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode != 0 and "KeyboardInterrupt" in err, err
    partial = points.read_bytes()
    rows = partial.count(b"\n") - 1
    assert 0 < rows < limit and partial.endswith(b"\n")
    # The rows left are exactly the first rows of the sweep (rdaa.sweep gives the CLI's
    # bytes, as tested above, and is the faster of the two here: the wheel is a release build).
    assert rdaa.sweep(STUDY, out=tmp_path / "whole", limit=rows).evaluated == rows
    assert (tmp_path / "whole" / "points.csv").read_bytes() == partial
    assert not os.path.exists(out / "ranking.csv") or rows == limit


def test_sweep_names_one_of_several(cli, tmp_path):
    several = "tests/fixtures/optimize/quadratic.rdaa"
    with pytest.raises(rdaa.StudyError) as info:
        rdaa.sweep(several, out=tmp_path / "none", limit=4)
    assert [d.code for d in info.value.diagnostics] == ["E0603"]
    cli("sweep", several, "--sweep", "constrained", "--out", tmp_path / "cli", "--limit", 30, "-q")
    got = rdaa.sweep(several, out=tmp_path / "py", limit=30, sweep="constrained")
    assert got.evaluated == 30 and got.units["cost"] == "m^2"
    for name in ("points.csv", "ranking.csv"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name


VARIANTS = "tests/fixtures/sweeps/variants/variants.rdaa"


def test_a_sweep_over_tables_and_counts_gives_a_text_column(cli, tmp_path):
    """A table input varied by path is a text column of the frame (the path as written), a
    rotor count a column of whole numbers; the files are the CLI's bytes."""
    cli("sweep", VARIANTS, "--sweep", "grid", "--out", tmp_path / "cli", "-q")
    got = rdaa.sweep(VARIANTS, out=tmp_path / "py", sweep="grid")
    for name in ("points.csv", "ranking.csv"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    blades = [str(b) for b in got.points["rotors.blade"]]
    assert blades == ["blades/short.csv"] * 6 + ["blades/long.csv"] * 6
    assert [int(c) for c in got.points["rotors.count"]] == [4, 6, 8] * 4
    assert [float(m) for m in got.points["mass"]] == [1.5, 1.5, 1.5, 2.5, 2.5, 2.5] * 2
    assert got.units["rotors.blade"] == "" and got.units["rotors.count"] == "1"
