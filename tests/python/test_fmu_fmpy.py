"""The packaged FMUs in a real importer: fmpy (validation, simulation,
FMU state through FMU2Slave, two instances side by side).

Environment: GYROFLEX_BIN (the gyroflex executable, default
target/release/gyroflex) and GYROFLEX_FMU_DIR (a folder with <model>.fmu for
every model; default: packaged here with GYROFLEX_BIN).
"""

import csv
import io
import os
import pathlib
import shutil
import subprocess

import numpy as np
import pytest
from fmpy import dump, extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

ROOT = pathlib.Path(__file__).resolve().parents[2]
MODELS = sorted((ROOT / "models").glob("*.toml"))
REL_TOL = 1e-12


def gyroflex_bin():
    b = pathlib.Path(os.environ.get("GYROFLEX_BIN", ROOT / "target" / "release" / "gyroflex"))
    assert b.is_file(), f"{b}: build it first (cargo build --release --workspace)"
    return b


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    d = os.environ.get("GYROFLEX_FMU_DIR")
    if d:
        return pathlib.Path(d)
    out = tmp_path_factory.mktemp("fmus")
    for m in MODELS:
        subprocess.run([gyroflex_bin(), "build", m, "-o", out / f"{m.stem}.fmu"], check=True)
    return out


def cli_csv(model, t_end=None):
    # Every row ending a step, as the FMU steps to each communication point
    # (an adaptive method's default rows are dense output between its own
    # steps; RK4's end steps either way).
    args = [gyroflex_bin(), "simulate", model, "--rows", "steps"]
    if t_end is not None:
        args += ["--t-end", str(t_end)]
    text = subprocess.run(args, check=True, capture_output=True, text=True).stdout
    rows = list(csv.reader(io.StringIO(text)))
    return rows[0], np.array(rows[1:], dtype=float)


def assert_close(a, b, what):
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    scale = np.maximum(np.abs(a), np.abs(b))
    bad = np.abs(a - b) > REL_TOL * scale
    assert not bad.any(), f"{what}: {a[bad][:5]} vs {b[bad][:5]}"


def output_names(md):
    return [v.name for v in md.modelVariables if v.causality == "output"]


@pytest.mark.parametrize("model", MODELS, ids=lambda p: p.stem)
def test_fmpy_validates_the_fmu(model, fmu_dir):
    fmu = fmu_dir / f"{model.stem}.fmu"
    problems = validate_fmu(str(fmu))
    assert problems == [], problems
    dump(str(fmu))  # must not raise
    md = read_model_description(str(fmu))
    assert md.guid.startswith("{")
    assert md.coSimulation.modelIdentifier == model.stem
    assert md.coSimulation.canGetAndSetFMUstate
    assert md.coSimulation.canSerializeFMUstate
    assert len(md.outputs) == len(output_names(md)) > 0


@pytest.mark.parametrize("model", MODELS, ids=lambda p: p.stem)
def test_simulate_fmu_equals_the_cli(model, fmu_dir):
    fmu = fmu_dir / f"{model.stem}.fmu"
    md = read_model_description(str(fmu))
    de = md.defaultExperiment
    header, expected = cli_csv(model)
    res = simulate_fmu(
        str(fmu),
        start_time=float(de.startTime),
        stop_time=float(de.stopTime),
        output_interval=float(de.stepSize),
        output=header[1:],
    )
    # Compare at the common times.
    t_cli = expected[:, 0]
    t_fmu = res["time"]
    common = [(i, j) for i, t in enumerate(t_cli) for j in np.nonzero(np.abs(t_fmu - t) <= 1e-9 * max(1.0, abs(t)))[0][:1]]
    assert len(common) == len(t_cli), f"{len(common)} of {len(t_cli)} CLI times found in fmpy's result"
    ci = [i for i, _ in common]
    fj = [j for _, j in common]
    for k, name in enumerate(header[1:], start=1):
        assert_close(res[name][fj], expected[ci, k], f"{model.stem}: {name}")


def instantiate(fmu, unzipdir, name):
    md = read_model_description(str(fmu))
    s = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzipdir,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name,
    )
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    return md, s


def steps(s, vrs, t0, h, n):
    out = []
    for k in range(n):
        s.doStep(currentCommunicationPoint=t0 + k * h, communicationStepSize=h)
        out.append(s.getReal(vrs))
    return np.array(out)


@pytest.mark.parametrize("model", MODELS, ids=lambda p: p.stem)
def test_fmu_state_save_restore_and_serialize_through_fmpy(model, fmu_dir, tmp_path):
    fmu = fmu_dir / f"{model.stem}.fmu"
    unzipdir = extract(str(fmu), unzipdir=str(tmp_path / "u"))
    md, s = instantiate(fmu, unzipdir, "a")
    vrs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    h = 0.05
    steps(s, vrs, 0.0, h, 3)
    state = s.getFMUstate()
    first = steps(s, vrs, 3 * h, h, 4)
    s.setFMUstate(state)
    again = steps(s, vrs, 3 * h, h, 4)
    assert np.array_equal(first, again)
    blob = s.serializeFMUstate(state)
    s.freeFMUstate(state)
    # Deserialize into a second instance and continue there.
    _, s2 = instantiate(fmu, unzipdir, "b")
    st2 = s2.deSerializeFMUstate(blob)
    s2.setFMUstate(st2)
    from_bytes = steps(s2, vrs, 3 * h, h, 4)
    assert np.array_equal(first, from_bytes)
    s2.freeFMUstate(st2)
    for x in (s, s2):
        x.terminate()
        x.freeInstance()


@pytest.mark.parametrize("model", MODELS, ids=lambda p: p.stem)
def test_two_instances_side_by_side_match_the_cli(model, fmu_dir, tmp_path):
    fmu = fmu_dir / f"{model.stem}.fmu"
    unzipdir = extract(str(fmu), unzipdir=str(tmp_path / "u"))
    header, expected = cli_csv(model, t_end=1.0)
    md, a = instantiate(fmu, unzipdir, "a")
    _, b = instantiate(fmu, unzipdir, "b")
    by_name = {v.name: v.valueReference for v in md.modelVariables}
    vrs = [by_name[n] for n in header[1:]]
    dt = float(md.defaultExperiment.stepSize)
    t = expected[:, 0]
    rows_a, rows_b = [a.getReal(vrs)], [b.getReal(vrs)]
    for k in range(1, len(t)):
        # Interleaved: a step of a, then a step of b.
        for s, rows in ((a, rows_a), (b, rows_b)):
            s.doStep(currentCommunicationPoint=t[k - 1], communicationStepSize=t[k] - t[k - 1])
            rows.append(s.getReal(vrs))
    assert dt > 0
    for rows in (rows_a, rows_b):
        assert_close(np.array(rows), expected[:, 1:], model.stem)
    for s in (a, b):
        s.terminate()
        s.freeInstance()
    shutil.rmtree(unzipdir, ignore_errors=True)
