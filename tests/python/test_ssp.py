"""The steering law of examples/python/steering_law.py as its own FMU
(gyroflex.controller_fmu, PythonFMU) and the SSP 1.0 package of the closed
loop written by `gyroflex ssp`, simulated by fmpy's SSP master
(fmpy.ssp.simulation.simulate_ssp) and compared with the direct loop
`steering_law.run(..., jacobi=True)` (docs/control.md, "The controller as an
FMU and an SSP package").

fmpy's master is a Jacobi master: it steps every FMU from the same
communication point and then copies outputs to inputs, so the controller's
commands reach the plant one step late, and its connections carry 0 before
the first exchange. `run(jacobi=True)` is the same loop with the law called
directly (steering_law.JacobiLink).

Environment: GYROFLEX_BIN and GYROFLEX_FMU_DIR as for test_fmu_fmpy.py.
About 30 s: one 60 s slew through the SSP and two direct, 20 ms steps.
"""

import ctypes
import math
import pathlib
import subprocess
import sys
import zipfile
from xml.etree import ElementTree

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.ssp.ssd import read_ssd

from gyroflex.controller_fmu import build as build_controller
from gyroflex.ssp import package_parameters, simulate, stop_time_of

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "examples" / "python"))
import steering_law as sl  # noqa: E402

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
STEP = 0.02
T_END = 60.0
MODEL = ROOT / "models" / "bus_4vscmg_servo.toml"
NEAR_SINGULAR = {f"{d}.gamma0": g for d, g in zip(sl.DEVICES, sl.NEAR_SINGULAR_GAMMA0)}
GIMBAL_RATES = [f"{d}.gamma_dot" for d in sl.DEVICES]

# The two loops do the same arithmetic on the same doubles, except for the
# communication times: fmpy's master adds the step (t += h; 3.8e-12 s off
# k h after 3000 steps) where run() computes k h. The times enter the law
# only through dt = t - t_last in the wheel-speed reference's integral
# (Omega_ref += Omega_dot dt), so the loops differ by round-off: measured
# 1.8e-12 on the wheel speeds (600 rad/s), 1e-15 on the attitude. 1e-9 (in
# the variables' units, rad/s at most) is a thousand times that and a
# millionth of a 20 ms step's change of any of them.
SAME_LOOP = 1e-9

# PythonFMU's binary resolves the Python C API (Py_Initialize, ...) in the
# process that loads it: here the interpreter running fmpy. A Python built
# statically without exporting its symbols cannot host it.
HOSTS_PYTHONFMU = hasattr(ctypes.CDLL(None), "Py_Initialize")
pytestmark = pytest.mark.skipif(
    not HOSTS_PYTHONFMU,
    reason="this Python does not export the Python C API to the libraries it loads "
    "(no Py_Initialize in dlopen(NULL)): PythonFMU's controller binary cannot resolve it",
)


def initial_outputs(fmu, md, names):
    """The outputs of `fmu` after its initialization."""
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU2Slave(
        guid=md.guid,
        unzipDirectory=extract(str(fmu)),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="controller",
    )
    s.instantiate()
    try:
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        return s.getReal([vr[n] for n in names])
    finally:
        s.terminate()
        s.freeInstance()


def ssp_trajectory(result, names, rows):
    """The first `rows` rows of fmpy's result as a trajectory of the
    plant's outputs. Each row holds the values after the step from its
    "time": the time is shifted by one step, so that row k is the state at
    (k + 1) h. (fmpy's clock adds the step, so `time < stop_time` may run
    one step more than stop_time / h: the rows beyond are dropped.)"""
    assert len(result) in (rows, rows + 1), (len(result), rows)
    result = result[:rows]
    """fmpy's result as a trajectory of the plant's outputs. Each row holds
    the values after the step from its "time": the time is shifted by one
    step, so that row k is the state at (k + 1) h."""
    traj = {"time": result["time"] + STEP}
    for n in names:
        traj[n] = result[f"plant.{n}"]
    return traj


@pytest.fixture(scope="module")
def plant_fmu(packaged_fmu):
    return packaged_fmu("bus_4vscmg_servo")


@pytest.fixture(scope="module")
def controller_fmu(plant_fmu, tmp_path_factory):
    return build_controller(plant_fmu, tmp_path_factory.mktemp("controller") / "steering_law.fmu")


def gyroflex_ssp(gyroflex_bin, controller, out, *extra):
    cmd = [gyroflex_bin, "ssp", MODEL, "--controller", controller, "-o", out, *extra]
    return subprocess.run(cmd, capture_output=True, text=True)


@pytest.fixture(scope="module")
def slew_ssp(gyroflex_bin, controller_fmu, tmp_path_factory):
    out = tmp_path_factory.mktemp("ssp") / "slew.ssp"
    start = [a for k, v in NEAR_SINGULAR.items() for a in ("--parameter", f"plant.{k}={v!r}")]
    done = gyroflex_ssp(gyroflex_bin, controller_fmu, out, *start)
    assert done.returncode == 0, done.stderr
    return out


@pytest.fixture(scope="module")
def ssp_slew(slew_ssp):
    names = sl.make_controller().outputs
    result = simulate(slew_ssp, STEP)  # the near-singular start and 60 s, from the package
    return ssp_trajectory(result, names, int(round(T_END / STEP)))


@pytest.fixture(scope="module")
def jacobi_slew(plant_fmu):
    return sl.run(plant_fmu, sl.make_controller(), T_END, STEP, NEAR_SINGULAR, record=GIMBAL_RATES, jacobi=True)


def test_the_ssd_validates_against_the_ssp_1_0_schema(slew_ssp):
    # read_ssd validates SystemStructure.ssd against the SSP 1.0 XSD that
    # fmpy carries (fmpy/ssp/schema/SystemStructureDescription.xsd).
    ssd = read_ssd(str(slew_ssp), validate=True)
    assert ssd.version == "1.0"
    with zipfile.ZipFile(slew_ssp) as z:
        root = ElementTree.fromstring(z.read("SystemStructure.ssd"))
        assert sorted(z.namelist()) == ["SystemStructure.ssd", "resources/controller.fmu", "resources/plant.fmu"]
    assert root.tag == f"{{{SSD}}}SystemStructureDescription"
    assert stop_time_of(slew_ssp) == 60.0  # the model's simulation.t_end
    comps = {c.name: c for c in ssd.system.elements}
    assert {n: (c.type, c.source) for n, c in comps.items()} == {
        "plant": ("application/x-fmu-sharedlibrary", "resources/plant.fmu"),
        "controller": ("application/x-fmu-sharedlibrary", "resources/controller.fmu"),
    }
    c = sl.make_controller()
    pairs = {(k.startElement, k.startConnector, k.endElement, k.endConnector) for k in ssd.system.connections}
    expected = {("plant", n, "controller", n) for n in c.outputs} | {("controller", n, "plant", n) for n in c.inputs}
    assert pairs == expected
    # The near-singular start travels in the package, to the double.
    assert package_parameters(slew_ssp) == {f"plant.{k}": v for k, v in NEAR_SINGULAR.items()}
    kinds = {(n, k.name): k.kind for n, comp in comps.items() for k in comp.connectors}
    assert all(kinds[("plant", n)] == "output" and kinds[("controller", n)] == "input" for n in c.outputs)
    assert all(kinds[("controller", n)] == "output" and kinds[("plant", n)] == "input" for n in c.inputs)


def test_the_controller_fmu_has_the_laws_interface(plant_fmu, controller_fmu):
    md = read_model_description(str(controller_fmu))
    by = {}
    for v in md.modelVariables:
        by.setdefault(v.causality, []).append(v)
    c = sl.make_controller()
    assert [v.name for v in by["input"]] == list(c.outputs)
    assert [v.name for v in by["output"]] == list(c.inputs)
    plant = {v.name: v for v in read_model_description(str(plant_fmu)).modelVariables}
    # The commands before the controller starts are the plant's initial ones.
    held = initial_outputs(controller_fmu, md, [v.name for v in by["output"]])
    assert held == [float(plant[n].start) for n in c.inputs]
    params = {v.name: float(v.start) for v in by["parameter"]}
    assert [params[f"axis[{i}]"] for i in (1, 2, 3)] == list(sl.DEFAULT_AXIS)
    assert params["angle_deg"] == sl.DEFAULT_ANGLE_DEG
    assert (params["omega_n"], params["zeta"], params["w_s0"], params["mu"], params["w_g"]) == (0.25, 0.9, 2.0, 10.0, 1.0)
    from_plant = {k: v for k, v in params.items() if k in plant}
    assert "bus.inertia[1]" in from_plant and "cmg4.servo.wheel_bandwidth" in from_plant and "cmg1.I_Ws" in from_plant
    assert all(v == float(plant[k].start) for k, v in from_plant.items())


def test_the_ssp_simulation_is_the_jacobi_loop_of_the_law(ssp_slew, jacobi_slew):
    c = sl.make_controller()
    direct = {n: jacobi_slew[n][1:] for n in c.outputs}
    assert len(ssp_slew["time"]) == len(jacobi_slew["time"]) - 1 == 3000
    assert np.abs(ssp_slew["time"] - jacobi_slew["time"][1:]).max() < SAME_LOOP
    worst = max(np.abs(ssp_slew[n] - direct[n]).max() for n in c.outputs)
    assert worst < SAME_LOOP, worst


def test_the_slew_settles_through_the_ssp(ssp_slew, plant_fmu):
    err = sl.pointing_error(ssp_slew)
    assert err[-1] < 1e-4, err[-1]
    settle = sl.settling_time(ssp_slew, threshold=1e-3)
    assert settle < 50.0, settle  # measured 33.9 s
    # The one-step delay costs little against the loop without it (33.1 s
    # measured, tests/python/test_steering_law.py): the attitude loop's
    # bandwidth (0.25 rad/s) is 200 times below the 20 ms step's 50 rad/s.
    direct = sl.run(plant_fmu, sl.make_controller(), T_END, STEP, NEAR_SINGULAR, record=GIMBAL_RATES)
    assert abs(settle - sl.settling_time(direct, threshold=1e-3)) < 2.0
    # The gimbal rates stay small (measured 0.11 rad/s at t = 0.04 s, the
    # start transient of the zero commands over the first step, 0.018 rad/s
    # after; the naive law needs ~3 rad/s near the singularity).
    rates = np.stack([np.abs(ssp_slew[n]) for n in GIMBAL_RATES])
    assert rates.max() < 0.2
    assert rates[:, ssp_slew["time"] > 1.0].max() < 0.03


def test_the_controllers_parameters_set_through_the_master_tune_the_law(slew_ssp, plant_fmu):
    # A 10 deg slew about x with omega_n = 0.3 rad/s from the package's
    # near-singular start: the parameters given to fmpy's master for the
    # controller component reach the law, and the result is the Jacobi loop
    # of make_controller with the same keywords.
    tuned = {"axis": (1.0, 0.0, 0.0), "angle_deg": 10.0, "omega_n": 0.3}
    values = {f"controller.axis[{i}]": a for i, a in enumerate(tuned["axis"], start=1)}
    values.update({"controller.angle_deg": 10.0, "controller.omega_n": 0.3})
    c = sl.make_controller(**tuned)
    result = simulate(slew_ssp, STEP, stop_time=20.0, parameters=values)
    traj = ssp_trajectory(result, c.outputs, int(round(20.0 / STEP)))
    direct = sl.run(plant_fmu, sl.make_controller(**tuned), 20.0, STEP, NEAR_SINGULAR, jacobi=True)
    worst = max(np.abs(traj[n] - direct[n][1:]).max() for n in c.outputs)
    assert worst < SAME_LOOP, worst
    target = sl.axis_angle_quat((1.0, 0.0, 0.0), math.radians(10.0))
    # Most of the way there at 20 s (measured 3.7e-3 rad, 2 % of the slew).
    err = sl.pointing_error(traj, target=target)
    assert err[0] == pytest.approx(math.radians(10.0), abs=0.01)
    assert err[-1] < 0.1 * math.radians(10.0), err[-1]


def test_a_bad_connection_name_fails_with_a_clear_message(gyroflex_bin, controller_fmu, tmp_path):
    done = gyroflex_ssp(gyroflex_bin, controller_fmu, tmp_path / "x.ssp", "--parameter", "controller.omega=0.3")
    assert done.returncode != 0
    assert f'the controller FMU ({controller_fmu}) has no variable "omega"' in done.stderr
    bad = tmp_path / "loop.txt"
    bad.write_text("plant.bus.quat[1] -> controller.bus.quat[1]\nplant.bus.omegaa[2] -> controller.bus.omega[2]\n")
    done = gyroflex_ssp(gyroflex_bin, controller_fmu, tmp_path / "x.ssp", "--connect", bad)
    assert done.returncode != 0
    assert f'{bad}:2: the plant FMU (bus_4vscmg_servo from {MODEL}) has no variable "bus.omegaa[2]"' in done.stderr
    assert not (tmp_path / "x.ssp").exists()


def test_a_controller_for_another_plant_is_refused_by_name(gyroflex_bin, packaged_fmu, tmp_path):
    # The law writes servo commands; the torque-driven bus has none.
    with pytest.raises(ValueError, match=r"needs the input 'cmg1.gamma_dot_cmd', which the plant FMU .*bus_4vscmg.fmu"):
        build_controller(packaged_fmu("bus_4vscmg"), tmp_path / "c.fmu")
