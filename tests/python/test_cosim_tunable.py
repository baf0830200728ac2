"""Tunable parameters (docs/fmu.md, issue item 3): a servo's bandwidths and
torque limits, modal damping ratios and hinge spring and damper constants
are declared variability="tunable" and can be set between steps; the
simulation continues from the same state with the new constants.

Environment: GYROFLEX_BIN and GYROFLEX_FMU_DIR as for test_fmu_fmpy.py.
"""

import re

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

MODELS = ["bus_4vscmg", "bus_4vscmg_servo", "bus_4vscmg_flex_arrays", "space_structure_control"]
TUNABLE = re.compile(r"\.servo\.(gimbal|wheel)_(bandwidth|torque_limit)$"
                     r"|\.flex\.damping_ratio\[\d+\]$|\.joint\.(stiffness|damping)\[\d+\]$")


@pytest.fixture(scope="module")
def fmus(packaged_fmu):
    return {m: packaged_fmu(m) for m in MODELS}


class Plant:
    def __init__(self, fmu, name="p"):
        self.md = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.s = FMU2Slave(guid=self.md.guid, unzipDirectory=extract(str(fmu)),
                           modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.s.instantiate()
        self.s.setupExperiment(startTime=0.0)
        self.s.enterInitializationMode()
        self.s.exitInitializationMode()
        self.t = 0.0

    def get(self, *names):
        return self.s.getReal([self.vr[n] for n in names])

    def set(self, **values):
        self.s.setReal([self.vr[n.replace("__", ".")] for n in values], list(values.values()))

    def set_named(self, values):
        self.s.setReal([self.vr[n] for n in values], list(values.values()))

    def steps(self, n, h=0.05):
        for _ in range(n):
            self.s.doStep(self.t, h)
            self.t += h

    def outputs(self):
        return self.s.getReal([v.valueReference for v in self.md.modelVariables if v.causality == "output"])

    def free(self):
        self.s.freeInstance()


@pytest.mark.parametrize("model", MODELS)
def test_exactly_the_physical_constants_are_tunable(fmus, model):
    md = read_model_description(str(fmus[model]))
    params = [v for v in md.modelVariables if v.causality == "parameter"]
    tunable = {v.name for v in params if v.variability == "tunable"}
    assert tunable == {v.name for v in params if TUNABLE.search(v.name)}
    assert all(v.variability in ("fixed", "tunable") for v in params)
    assert tunable, model


def test_servo_bandwidth_and_limit_act_from_the_next_evaluation(fmus):
    p = Plant(fmus["bus_4vscmg_servo"])
    try:
        p.set_named({"cmg1.gamma_dot_cmd": 0.05})
        p.steps(2, 0.001)  # the rate has not caught up: u_g = J_g bw (cmd - rate)
        state = p.get("cmg1.gamma", "cmg1.gamma_dot", "bus.omega[1]")
        (u_g,) = p.get("cmg1.u_g")
        (bw,) = p.get("cmg1.servo.gimbal_bandwidth")
        assert 0.0 < abs(u_g) < 2.0
        p.set_named({"cmg1.servo.gimbal_bandwidth": 2 * bw})
        # Same state, the servo law (5.8) with the new bandwidth: exactly twice.
        assert p.get("cmg1.gamma", "cmg1.gamma_dot", "bus.omega[1]") == state
        assert p.get("cmg1.u_g")[0] == pytest.approx(2 * u_g, rel=1e-12)
        assert p.get("cmg1.servo.gimbal_bandwidth") == [2 * bw]
        limit = 0.5 * abs(2 * u_g)
        p.set_named({"cmg1.servo.gimbal_torque_limit": limit})
        assert p.get("cmg1.u_g")[0] == pytest.approx(np.sign(u_g) * limit, rel=1e-15)
        p.steps(5)
        assert np.isfinite(p.outputs()).all()
    finally:
        p.free()


def test_setting_a_tunable_parameter_to_its_value_changes_nothing(fmus):
    runs = []
    for retune in (False, True):
        p = Plant(fmus["bus_4vscmg_servo"], f"r{retune}")
        try:
            p.set_named({"cmg2.gamma_dot_cmd": 0.02, "cmg3.Omega_cmd": 590.0})
            p.steps(4)
            if retune:
                (bw,) = p.get("cmg2.servo.wheel_bandwidth")
                p.set_named({"cmg2.servo.wheel_bandwidth": bw})
            p.steps(6)
            runs.append(p.outputs())
        finally:
            p.free()
    assert runs[0] == runs[1]


def test_hinge_spring_changes_the_potential_energy_by_half_dk_q2(fmus):
    p = Plant(fmus["space_structure_control"])
    try:
        p.steps(4)
        name = "member2.joint.stiffness[1]"
        (k,) = p.get(name)
        (q,) = p.get("member2.joint.q[1]")
        (v0,) = p.get("system.V")
        p.set_named({name: 3 * k})
        (v1,) = p.get("system.V")
        assert q != 0.0 and k > 0.0
        # V = ½ k q² per spring: the change is ½ (3k - k) q² (to round-off of V).
        assert v1 - v0 == pytest.approx(k * q * q, rel=1e-9, abs=1e-12 * abs(v0))
        p.set_named({"member2.joint.damping[1]": 10.0})
        p.steps(4)
        assert np.isfinite(p.outputs()).all()
    finally:
        p.free()


def test_a_higher_modal_damping_ratio_damps_the_modes_faster(fmus):
    amplitudes = []
    for zeta in (None, 0.3):
        p = Plant(fmus["bus_4vscmg_flex_arrays"], f"z{zeta}")
        try:
            modes = [v.name for v in p.md.modelVariables if re.search(r"array_left\.eta_dot\[\d+\]$", v.name)]
            ratios = [v.name for v in p.md.modelVariables if re.search(r"array_left\.flex\.damping_ratio", v.name)]
            p.steps(2)
            if zeta is not None:
                p.set_named({r: zeta for r in ratios})
            p.steps(40)
            amplitudes.append(np.abs(p.get(*modes)).max())
        finally:
            p.free()
    assert amplitudes[1] < 0.5 * amplitudes[0], amplitudes


def test_fixed_parameters_and_invalid_values_are_refused_between_steps(fmus):
    p = Plant(fmus["bus_4vscmg_servo"])
    try:
        p.steps(1)
        with pytest.raises(FMICallException):
            p.set_named({"cmg1.mass": 9.0})
    finally:
        p.free()
    p = Plant(fmus["bus_4vscmg_servo"])
    try:
        p.steps(1)
        (bw,) = p.get("cmg1.servo.gimbal_bandwidth")
        with pytest.raises(FMICallException):
            p.set_named({"cmg1.servo.gimbal_bandwidth": -1.0})
        # The failed call changed nothing (the instance is in the error state,
        # where getters remain).
        assert p.get("cmg1.servo.gimbal_bandwidth") == [bw]
    finally:
        p.free()
