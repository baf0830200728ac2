"""Device geometry as FMU variables (docs/fmu.md): the parameters
`<dev>.gimbal_axis`, `.spin_axis`, `.position` re-define the device, checked
at fmi2ExitInitializationMode; the outputs `<dev>.spin_axis_now`,
`.transverse_axis_now`, `.dh_dgamma`, `.dh_dOmega` follow them.

Environment: GYROFLEX_BIN and GYROFLEX_FMU_DIR as for test_fmu_fmpy.py.
"""

import math

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave



@pytest.fixture(scope="module")
def servo_fmu(packaged_fmu):
    return packaged_fmu("bus_4vscmg_servo")


@pytest.fixture(scope="module")
def unzipped(servo_fmu):
    md = read_model_description(str(servo_fmu))
    return md, extract(str(servo_fmu))


def slave(unzipped):
    md, d = unzipped
    s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="geometry")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    return s, vr


def vec(s, vr, name):
    return np.array(s.getReal([vr[f"{name}[{i}]"] for i in range(1, 4)]))


def set_vec(s, vr, name, v):
    s.setReal([vr[f"{name}[{i}]"] for i in range(1, 4)], list(v))


def test_geometry_parameters_are_declared_and_read_the_model(unzipped):
    md, _ = unzipped
    by_name = {v.name: v for v in md.modelVariables}
    for d in ("cmg1", "cmg2", "cmg3", "cmg4"):
        for field in ("gimbal_axis", "spin_axis", "position"):
            for i in range(1, 4):
                v = by_name[f"{d}.{field}[{i}]"]
                assert (v.causality, v.variability) == ("parameter", "fixed")
        for field in ("spin_axis_now", "transverse_axis_now", "dh_dgamma", "dh_dOmega"):
            for i in range(1, 4):
                v = by_name[f"{d}.{field}[{i}]"]
                assert (v.causality, v.variability) == ("output", "continuous")
    s, vr = slave(unzipped)
    try:
        # FMI 2.0 allows getters from initialization mode on.
        s.enterInitializationMode()
        assert np.allclose(vec(s, vr, "cmg1.gimbal_axis"), [0.8165408118857462, 0, 0.5772877120855479], 0, 0)
        assert np.allclose(vec(s, vr, "cmg2.spin_axis"), [-1, 0, 0], 0, 0)
        assert np.allclose(vec(s, vr, "cmg4.position"), [0, -0.5, 0.3], 0, 0)
    finally:
        s.freeInstance()


def rotated_device(unzipped, gimbal, spin, gamma0=0.0):
    """cmg1 re-defined; returns its outputs after initialization."""
    s, vr = slave(unzipped)
    try:
        set_vec(s, vr, "cmg1.gimbal_axis", gimbal)
        set_vec(s, vr, "cmg1.spin_axis", spin)
        s.setReal([vr["cmg1.gamma0"]], [gamma0])
        s.enterInitializationMode()
        s.exitInitializationMode()
        out = {k: vec(s, vr, f"cmg1.{k}") for k in
               ("gimbal_axis", "spin_axis_now", "transverse_axis_now", "dh_dgamma", "dh_dOmega")}
        out["Omega"] = s.getReal([vr["cmg1.Omega"]])[0]
        out["I_Ws"] = s.getReal([vr["cmg1.I_Ws"]])[0]
        s.doStep(0.0, 0.1)  # the re-defined device simulates
        s.terminate()
        return out
    finally:
        s.freeInstance()


def test_setting_the_axes_redefines_the_device(unzipped):
    g = np.array([0.0, 0.0, 1.0])
    s0 = np.array([1.0, 0.0, 0.0])
    gamma = 0.4
    out = rotated_device(unzipped, g, s0, gamma)
    t0 = np.cross(g, s0)
    # Eq. (5.1) at gamma0, exactly the axes set (the bus starts unrotated and
    # the servo bus has no elastic rotation), to round-off.
    s_now = math.cos(gamma) * s0 + math.sin(gamma) * t0
    t_now = math.cos(gamma) * t0 - math.sin(gamma) * s0
    assert np.abs(out["spin_axis_now"] - s_now).max() < 1e-15
    assert np.abs(out["transverse_axis_now"] - t_now).max() < 1e-15
    # (5.9): ∂h/∂Ω = I_Ws ŝ exactly; ∂h/∂γ = I_Ws Ω t̂ plus a term of order
    # (J_s - J_t)|ω| = 0.02 · 0.015 = 3e-4 N m s (the initial bus rate).
    assert np.abs(out["dh_dOmega"] - out["I_Ws"] * s_now).max() < 1e-15
    assert np.abs(out["dh_dgamma"] - out["I_Ws"] * out["Omega"] * t_now).max() < 5e-4


def test_round_off_in_the_axes_is_accepted_and_removed(unzipped):
    # A host's edit with 1e-9 round-off: norm and orthogonality within 1e-6.
    g = np.array([0.0, 0.0, 1.0 + 1e-9])
    s0 = np.array([1.0, 1e-9, 1e-9])
    out = rotated_device(unzipped, g, s0)
    assert abs(np.linalg.norm(out["spin_axis_now"]) - 1.0) < 1e-15
    assert abs(out["spin_axis_now"] @ np.array([0.0, 0.0, 1.0])) < 1e-15
    # The parameter reads back as set (the model holds the normalized axis).
    assert out["gimbal_axis"][2] == 1.0 + 1e-9


@pytest.mark.parametrize(
    "gimbal, spin, message",
    [
        ([0.0, 0.0, 1.1], [1.0, 0.0, 0.0], "unit vector"),
        ([0.0, 0.0, 1.0], [1.0, 0.0, 0.01], "perpendicular"),
        ([0.0, 0.0, 1.0], [0.0, 0.0, 0.0], "zero vector"),
    ],
)
def test_bad_axes_are_an_error_at_exit_initialization_mode(unzipped, gimbal, spin, message):
    s, vr = slave(unzipped)
    try:
        set_vec(s, vr, "cmg1.gimbal_axis", gimbal)
        set_vec(s, vr, "cmg1.spin_axis", spin)
        s.enterInitializationMode()
        with pytest.raises(FMICallException) as e:
            s.exitInitializationMode()
        assert e.value.status == 3  # fmi2Error
    finally:
        s.freeInstance()
