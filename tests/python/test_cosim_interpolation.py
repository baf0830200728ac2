"""Input ramps and output derivatives (docs/fmu.md, issue item 2):
`canInterpolateInputs` with `fmi2SetRealInputDerivatives` (order 1: the
input ramps across the step) and `maxOutputDerivativeOrder = 1` with
`fmi2GetRealOutputDerivatives`.

Environment: GYROFLEX_BIN and GYROFLEX_FMU_DIR as for test_fmu_fmpy.py.
"""

import csv
import io
import os
import pathlib
import subprocess

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

ROOT = pathlib.Path(__file__).resolve().parents[2]
MODEL = ROOT / "models" / "bus_4vscmg.toml"


def gyroflex_bin():
    return pathlib.Path(os.environ.get("GYROFLEX_BIN", ROOT / "target" / "release" / "gyroflex"))


@pytest.fixture(scope="module")
def fmu(packaged_fmu):
    return packaged_fmu("bus_4vscmg")


def slave(fmu, name="i"):
    md = read_model_description(str(fmu))
    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu)),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    return md, s, {v.name: v.valueReference for v in md.modelVariables}


def test_capabilities_are_declared(fmu):
    cs = read_model_description(str(fmu)).coSimulation
    assert cs.canInterpolateInputs
    assert cs.maxOutputDerivativeOrder == 1
    assert cs.providesDirectionalDerivative


SLOPE = 0.5  # N m / s on cmg1.u_g_cmd and -0.3 on cmg2.u_s_cmd
T = 0.2


def test_a_ramped_input_gives_what_the_cli_gives_for_the_same_ramp(fmu, tmp_path):
    md, s, vr = slave(fmu)
    names = ["bus.omega[1]", "bus.omega[2]", "bus.omega[3]", "cmg1.gamma_dot", "cmg2.Omega", "system.W_motor"]
    try:
        y0 = np.array(s.getReal([vr[n] for n in names]))
        s.setRealInputDerivatives([vr["cmg1.u_g_cmd"], vr["cmg2.u_s_cmd"]], [1, 1], [SLOPE, -0.3])
        s.doStep(0.0, T)  # one communication step: the inputs ramp across it
        y_fmu = np.array(s.getReal([vr[n] for n in names]))
        # The ramp's end values are the inputs now.
        assert s.getReal([vr["cmg1.u_g_cmd"]])[0] == pytest.approx(SLOPE * T, rel=1e-12)
    finally:
        s.freeInstance()
    # The CLI holds each row of an inputs file until the next one (tests/cli.rs):
    # the same ramp as a table of 2000 rows, each holding the ramp's value at
    # the middle of its 1e-4 s (the integrator stops at every row). That
    # differs from the linear ramp by O(Δ²) = 1e-8 of the response.
    dt = 1e-4
    rows = ["time,cmg1.u_g_cmd,cmg2.u_s_cmd"]
    for k in range(int(round(T / dt))):
        tm = (k + 0.5) * dt
        rows.append(f"{k * dt!r},{SLOPE * tm!r},{-0.3 * tm!r}")
    (tmp_path / "ramp.csv").write_text("\n".join(rows) + "\n")
    text = subprocess.run([gyroflex_bin(), "simulate", MODEL, "--t-end", str(T), "--dt-out", str(T),
                           "--input", tmp_path / "ramp.csv", "--quiet"],
                          check=True, capture_output=True, text=True).stdout
    table = list(csv.reader(io.StringIO(text)))
    header, last = table[0], np.array(table[-1], dtype=float)
    y_cli = np.array([last[header.index(n)] for n in names])
    response = np.abs(y_cli - y0)
    assert (response > 0).all()
    # Bound: 1e-5 of each response (the table's O(Δ²) and both RK4 errors are
    # far below); holding the inputs at their start instead (no ramp) would
    # miss the whole response of the torques, and holding them at their mean
    # misses it by ~1e-3 of it.
    assert np.all(np.abs(y_fmu - y_cli) <= 1e-5 * response + 1e-14), (y_fmu, y_cli, y0)


def test_output_derivatives_are_the_time_derivatives(fmu):
    md, s, vr = slave(fmu)
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    refs = [v.valueReference for v in outputs]
    try:
        s.doStep(0.0, 0.3)
        s.setRealInputDerivatives([vr["cmg1.u_g_cmd"]], [1], [SLOPE])
        d = np.array(s.getRealOutputDerivatives(refs, [1] * len(refs)))
        # Second-order forward difference over two RK4 steps of h = 5e-5:
        # error h^2 y'''/3 (it falls as h^2, measured: 5.7e-4, 5.1e-5, 5.7e-6
        # on cmg1.gamma_dot for h = 1e-3, 3e-4, 1e-4), ~1.4e-6 here, below
        # 1e-6 of max(1, |y|, |dy/dt|).
        h = 5e-5
        ys = [np.array(s.getReal(refs))]
        for k in range(2):
            s.doStep(0.3 + k * h, h)
            ys.append(np.array(s.getReal(refs)))
        fd = (-3 * ys[0] + 4 * ys[1] - ys[2]) / (2 * h)
        names = [v.name for v in outputs]
        scale = np.maximum(1.0, np.maximum(np.abs(ys[0]), np.abs(d)))
        t_kin = abs(ys[0][names.index("system.T")])
        for n in ("system.T", "system.E", "system.W_motor"):
            scale[names.index(n)] = t_kin
        skip = {"system.quat_norm_drift"}  # a running maximum, not a smooth signal
        bad = [(n, a, b) for n, a, b, sc in zip(names, d, fd, scale)
               if n not in skip and abs(a - b) > 1e-6 * sc]
        assert not bad, bad[:5]
        # The ramp shows: cmg1's gimbal torque output changes at the slope.
        assert d[names.index("cmg1.u_g")] == pytest.approx(SLOPE, rel=1e-6)
    finally:
        s.freeInstance()


def test_refused_orders_and_variables(fmu):
    for call in ("order 2", "output", "order 0 get"):
        md, s, vr = slave(fmu, call)
        try:
            with pytest.raises(FMICallException):
                if call == "order 2":
                    s.setRealInputDerivatives([vr["cmg1.u_g_cmd"]], [2], [1.0])
                elif call == "output":
                    s.setRealInputDerivatives([vr["cmg1.gamma"]], [1], [1.0])
                else:
                    s.getRealOutputDerivatives([vr["cmg1.gamma"]], [2])
        finally:
            s.freeInstance()
