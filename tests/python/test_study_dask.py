"""`deltafmu study` on Dask (a LocalCluster of 2 worker processes, scripts/study_dask.py) gives
the same table, byte for byte, as the local threaded run of the same 50-case study."""

import os
import pathlib
import re
import subprocess
import sys
import tempfile

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]

STUDY = """
name = "dask50"
design = "monte_carlo"
samples = 25
seed = 5
metrics = ["cycle_time", "deviation", "torque", "preload_margin", "max:tilt"]
[[factor]]
name = "profile"
values = ["sine", "quintic"]
[[factor]]
name = "zero_offset[1]"
normal = { mean = 0.0, sd = 1e-3 }
[[factor]]
name = "rod_length_error[2]"
uniform = { low = -1e-4, high = 1e-4 }
"""


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    pytest.importorskip("distributed")
    out = tmp_path_factory.mktemp("study")
    fmu = os.environ.get("DELTAFMU_FMU")
    cargo = os.environ.get("CARGO", "cargo")
    if not fmu:
        fmu = out / "DeltaRobot.fmu"
        subprocess.run([cargo, "run", "--release", "--quiet", "--", "build-fmu", "-o", str(fmu)], cwd=ROOT, check=True)
    else:
        subprocess.run([cargo, "build", "--release", "--quiet", "--bin", "deltafmu"], cwd=ROOT, check=True)
    return out, pathlib.Path(fmu), ROOT / "target" / "release" / "deltafmu"


def test_study_local_and_dask_tables_are_identical(built):
    out, fmu, binary = built
    study = out / "dask50.toml"
    study.write_text(STUDY)
    local = subprocess.run(
        [str(binary), "study", str(study), "--fmu", str(fmu), "--out", str(out / "local"), "--jobs", "2", "--no-report"],
        capture_output=True, text=True,
    )
    assert local.returncode == 0, local.stderr
    before = set(pathlib.Path(tempfile.gettempdir()).glob("deltafmu-study-*"))
    dask = subprocess.run(
        [str(binary), "study", str(study), "--fmu", str(fmu), "--out", str(out / "dask"),
         "--dask", "local", "--dask-workers", "2", "--python", sys.executable],
        capture_output=True, text=True,
    )
    assert dask.returncode == 0, dask.stderr
    # The workers removed their copies of the shipped files (the binary and the FMU, 11 MB).
    left = set(pathlib.Path(tempfile.gettempdir()).glob("deltafmu-study-*")) - before
    assert not left, f"left behind: {sorted(map(str, left))}"
    # Once per worker, not once per task (5 batches of 10 cases on 2 workers).
    removed = re.search(r"removed the workers' (\d+) copies", dask.stderr)
    assert removed and 1 <= int(removed.group(1)) <= 2, dask.stderr
    a = (out / "local" / "dask50" / "cases.csv").read_bytes()
    b = (out / "dask" / "dask50" / "cases.csv").read_bytes()
    lines = a.decode().splitlines()
    assert len(lines) == 51 and lines[0].startswith("case,profile,zero_offset[1],rod_length_error[2],status")
    assert all(line.split(",")[4] == "ok" for line in lines[1:])
    assert a == b
    # The Dask run wrote the report from the gathered table.
    assert (out / "dask" / "dask50" / "report.md").is_file()
    assert (out / "dask" / "dask50" / "tornado.png").is_file()


def test_study_dask_resumes_only_missing_cases(built):
    out, fmu, binary = built
    study = out / "dask50.toml"
    study.write_text(STUDY)
    table = out / "resume" / "cases.csv"
    sys.path.insert(0, str(ROOT / "scripts"))
    import study_dask

    args = [str(study), "--fmu", str(fmu), "--binary", str(binary), "--table", str(table), "--workers", "2"]
    assert study_dask.main(args) == 0
    full = table.read_bytes()
    lines = full.decode().splitlines()
    # Keep the header and 20 cases, cut the 21st in half, and run again.
    kept = "\n".join(lines[:21]) + "\n" + lines[21][:10]
    table.write_text(kept)
    assert study_dask.main(args) == 0
    assert table.read_bytes() == full
    assert study_dask.batches([0, 1, 2, 5, 6, 9], 2) == [(0, 2), (2, 3), (5, 7), (9, 10)]
