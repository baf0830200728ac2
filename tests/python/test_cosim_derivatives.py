"""Directional derivatives and the declared dependencies (docs/fmu.md,
issue item 1): `fmi2GetDirectionalDerivative` of every output by every
input against central differences through fmpy (setReal, getReal,
fmi2GetFMUstate/SetFMUstate to undo each perturbation), and the
`ModelStructure/Outputs` dependencies against the same differences, for
every drive mode: torque (bus_4vscmg), servo (bus_4vscmg_servo), prescribed
(bus_4vscmg with drive = "prescribed") and a locked gimbal whose required
torque depends on every input (space_structure_control's reaction wheel).

Environment: GYROFLEX_BIN and GYROFLEX_FMU_DIR as for test_fmu_fmpy.py.
"""

import os
import pathlib
import subprocess

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

ROOT = pathlib.Path(__file__).resolve().parents[2]
MODELS = ["bus_4vscmg", "bus_4vscmg_servo", "bus_4vscmg_prescribed", "space_structure_control"]


def gyroflex_bin():
    return pathlib.Path(os.environ.get("GYROFLEX_BIN", ROOT / "target" / "release" / "gyroflex"))


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    out = tmp_path_factory.mktemp("deriv_fmus")
    given = os.environ.get("GYROFLEX_FMU_DIR")
    paths = {}
    for m in MODELS:
        if m == "bus_4vscmg_prescribed":
            toml = out / f"{m}.toml"
            text = (ROOT / "models" / "bus_4vscmg.toml").read_text()
            text = text.replace('name = "bus_4vscmg"', f'name = "{m}"').replace(
                'drive = "torque"', 'drive = "prescribed"')
            toml.write_text(text)
        elif given:
            paths[m] = pathlib.Path(given) / f"{m}.fmu"
            continue
        else:
            toml = ROOT / "models" / f"{m}.toml"
        paths[m] = out / f"{m}.fmu"
        subprocess.run([gyroflex_bin(), "build", toml, "-o", paths[m]], check=True)
    return paths


def started(fmu):
    """An instance after 0.3 s with inputs off their starts: a generic state."""
    md = read_model_description(str(fmu))
    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu)),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="d")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    inputs = [v for v in md.modelVariables if v.causality == "input"]
    rng = np.random.default_rng(7)
    start = np.array(s.getReal([v.valueReference for v in inputs]))
    kick = start + rng.uniform(-1e-2, 1e-2, len(inputs))
    s.setReal([v.valueReference for v in inputs], list(kick))
    for k in range(3):
        s.doStep(0.1 * k, 0.1)
    return md, s, inputs


def jacobians(md, s, inputs):
    """The FMU's directional derivatives and fmpy's central differences,
    both (outputs x inputs)."""
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    u0 = np.array(s.getReal([v.valueReference for v in inputs]))
    j_fmu = np.zeros((len(outputs), len(inputs)))
    j_fd = np.zeros_like(j_fmu)
    state = s.getFMUstate()
    for j, v in enumerate(inputs):
        j_fmu[:, j] = s.getDirectionalDerivative(outputs, [v.valueReference], [1.0])
        h = 1e-3 * max(1.0, abs(u0[j]))
        ys = []
        for sign in (1, -1):
            s.setReal([v.valueReference], [u0[j] + sign * h])
            ys.append(np.array(s.getReal(outputs)))
            s.setFMUstate(state)
        j_fd[:, j] = (ys[0] - ys[1]) / (2 * h)
    s.freeFMUstate(state)
    y0 = np.array(s.getReal(outputs))
    return outputs, u0, y0, j_fmu, j_fd


@pytest.mark.parametrize("model", MODELS)
def test_directional_derivatives_match_finite_differences(fmus, model):
    md, s, inputs = started(fmus[model])
    try:
        _, u0, y0, j_fmu, j_fd = jacobians(md, s, inputs)
    finally:
        s.freeInstance()
    # Both are central differences of relative step 1e-3, exact for these
    # outputs (at most quadratic in the inputs at a fixed state) up to
    # round-off, 1e-16 S / 1e-3 per unit of the input, S the size of what the
    # output is computed from: the output, but the kinetic energy system.T
    # for the energies and the motor work (a difference of kinetic energies).
    # Bound: 1e-10 S / max(1, |u|) + 1e-9 |J|, a thousand times that
    # round-off and a hundredth of the smallest derivative tested.
    names = [v.name for v in md.modelVariables if v.causality == "output"]
    t_kin = abs(y0[names.index("system.T")])
    size = np.array([t_kin if n in ("system.T", "system.E", "system.W_motor") else abs(y)
                     for n, y in zip(names, y0)])
    scale = np.maximum(1.0, size)[:, None] / np.maximum(1.0, np.abs(u0))[None, :]
    bad = np.abs(j_fmu - j_fd) > 1e-10 * scale + 1e-9 * np.abs(j_fd)
    assert not bad.any(), (np.argwhere(bad)[:5], j_fmu[bad][:5], j_fd[bad][:5])
    assert np.abs(j_fmu).max() > 0.0


@pytest.mark.parametrize("model", MODELS)
def test_declared_dependencies_are_the_true_ones(fmus, model):
    md, s, inputs = started(fmus[model])
    try:
        outputs, u0, y0, j_fmu, j_fd = jacobians(md, s, inputs)
    finally:
        s.freeInstance()
    declared = {u.variable.valueReference: {d.valueReference for d in (u.dependencies or [])}
                for u in md.outputs}
    assert set(declared) == set(outputs)
    # Undeclared: the output does not move beyond round-off (the packager's
    # threshold is 1e-9 max(1, |y|) / max(1, |u|); here 1e-8, the state being
    # another one; the energies' scale is system.T's, as above). Declared:
    # it moves.
    names = [v.name for v in md.modelVariables if v.causality == "output"]
    t_kin = abs(y0[names.index("system.T")])
    size = np.array([t_kin if n in ("system.T", "system.E", "system.W_motor") else abs(y)
                     for n, y in zip(names, y0)])
    noise = 1e-8 * np.maximum(1.0, size)[:, None] / np.maximum(1.0, np.abs(u0))[None, :]
    n_direct = 0
    for i, vr in enumerate(outputs):
        for j, v in enumerate(inputs):
            if v.valueReference not in declared[vr]:
                assert abs(j_fd[i, j]) <= noise[i, j], (names[i], v.name, j_fd[i, j])
                assert abs(j_fmu[i, j]) <= noise[i, j], (names[i], v.name, j_fmu[i, j])
            else:
                # (some true dependencies are tiny: the (J_s - J_t) term of
                # dh_dgamma on a gimbal's impulse is ~1e-8 here)
                assert j_fmu[i, j] != 0.0, (names[i], v.name)
                n_direct += 1
    assert n_direct > 0
    by_name = {v.valueReference: v.name for v in md.modelVariables}
    if model == "bus_4vscmg":
        # Torque drive: each motor torque output is its command, nothing else.
        for u in md.outputs:
            deps = [by_name[d.valueReference] for d in (u.dependencies or [])]
            name = u.variable.name
            assert deps == ([name + "_cmd"] if name.endswith((".u_g", ".u_s")) else []), name
    if model == "space_structure_control":
        rw = next(u for u in md.outputs if u.variable.name == "m3_rw.u_g")
        assert len(rw.dependencies) == len(inputs)


def test_directional_derivative_of_a_torque_command_is_exact(fmus):
    md, s, inputs = started(fmus["bus_4vscmg"])
    try:
        vr = {v.name: v.valueReference for v in md.modelVariables}
        d = s.getDirectionalDerivative([vr["cmg1.u_g"], vr["cmg2.u_g"]],
                                       [vr["cmg1.u_g_cmd"], vr["cmg2.u_g_cmd"], vr["cmg1.u_g_cmd"]],
                                       [0.25, -2.0, 0.5])
        # Linear outputs: the central difference is exact to round-off.
        assert abs(d[0] - 0.75) < 1e-12 and abs(d[1] + 2.0) < 1e-12, d
    finally:
        s.freeInstance()


def test_derivative_calls_leave_the_simulation_unchanged(fmus):
    runs = []
    for call in (False, True):
        md, s, inputs = started(fmus["bus_4vscmg_prescribed"])
        try:
            outputs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
            for k in range(3, 8):
                if call:
                    s.getDirectionalDerivative(outputs, [inputs[0].valueReference], [1.0])
                s.doStep(0.1 * k, 0.1)
            runs.append(s.getReal(outputs))
        finally:
            s.freeInstance()
    assert runs[0] == runs[1]


@pytest.mark.parametrize("unknown, known, why", [
    ("cmg1.u_g_cmd", "cmg1.u_g_cmd", "unknown is an input"),
    ("cmg1.u_g", "cmg1.gamma", "known is an output"),
    ("cmg1.u_g", "cmg1.mass", "known is a parameter"),
])
def test_refused_directional_derivatives(fmus, unknown, known, why):
    md, s, _ = started(fmus["bus_4vscmg"])
    try:
        vr = {v.name: v.valueReference for v in md.modelVariables}
        with pytest.raises(FMICallException):
            s.getDirectionalDerivative([vr[unknown]], [vr[known]], [1.0])
    finally:
        s.freeInstance()
