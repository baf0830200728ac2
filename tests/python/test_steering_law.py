"""The CMG steering law of examples/python/steering_law.py in closed loop
with the servo bus FMU (models/bus_4vscmg_servo.toml) in fmpy at a 20 ms
communication step (docs/control.md).

Environment: GYROFLEX_BIN and GYROFLEX_FMU_DIR as for test_fmu_fmpy.py.
"""

import math
import pathlib
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "examples" / "python"))
import steering_law as sl  # noqa: E402

STEP = 0.02
T_END = 60.0
NEAR_SINGULAR = {f"{d}.gamma0": g for d, g in zip(sl.DEVICES, sl.NEAR_SINGULAR_GAMMA0)}
RECORD = [f"{d}.{x}" for d in sl.DEVICES for x in ("gamma", "gamma_dot", "u_g", "u_s")]


@pytest.fixture(scope="module")
def servo_fmu(packaged_fmu):
    return packaged_fmu("bus_4vscmg_servo")


@pytest.fixture(scope="module")
def near_singular_run(servo_fmu):
    c = sl.make_controller()
    return sl.run(servo_fmu, c, T_END, STEP, NEAR_SINGULAR, record=RECORD)


def test_the_start_is_close_to_a_singular_gimbal_configuration():
    # At SINGULAR_GAMMA every transverse axis lies in the x-y plane, so
    # det(A Aᵀ) = 0 (to round-off); 0.05 rad away it is ~2 % of its value
    # at gamma = 0 (1.18).
    g = [np.array(v) for v in ([0.8165408118857462, 0, 0.5772877120855479],
                                [0, 0.8165408118857462, 0.5772877120855479],
                                [-0.8165408118857462, 0, 0.5772877120855479],
                                [0, -0.8165408118857462, 0.5772877120855479])]
    s0 = [np.array(v, dtype=float) for v in ([0, 1, 0], [-1, 0, 0], [0, -1, 0], [1, 0, 0])]

    def a(gammas):
        cols = []
        for gi, si, ga in zip(g, s0, gammas):
            t0 = np.cross(gi, si)
            cols.append(math.cos(ga) * t0 - math.sin(ga) * si)
        return np.array(cols).T

    assert sl.singularity_measure(a(sl.SINGULAR_GAMMA), 1.0) < 1e-12
    assert 0.01 < sl.singularity_measure(a(sl.NEAR_SINGULAR_GAMMA0), 1.0) < 0.05
    assert sl.singularity_measure(a([0, 0, 0, 0]), 1.0) > 1.0


def test_30_degree_slew_settles_and_points_to_1e_4(near_singular_run):
    traj = near_singular_run
    err = sl.pointing_error(traj)
    assert err[0] == pytest.approx(math.radians(30.0), rel=1e-9)
    assert err[-1] < 1e-4, err[-1]
    # Settled (1 mrad, and staying there) well before the end of the 60 s.
    assert sl.settling_time(traj, threshold=1e-3) < 50.0
    assert sl.settling_time(traj, threshold=1e-4) < T_END


def test_the_slew_passes_close_to_the_singularity_without_blowing_up(near_singular_run):
    traj = near_singular_run
    # Passes within 1e-3 of the measure's value far from it (1.18 at gamma = 0) ...
    assert np.nanmin(traj["singularity_measure"]) < 1e-3
    # ... with gimbal rates of a few hundredths of rad/s (the naive law below
    # needs ~3 rad/s there) and motor torques inside the servo limits (2 N m,
    # 2 N m). The wheels take the torque the gimbals cannot give, and the
    # gyroscopic torque of the ~50 N m s the cluster holds there: their
    # speeds change by up to a quarter (144 rad/s of 600), bounded by 30 %.
    assert sl.peak_gimbal_rate(traj) < 0.2
    for d in sl.DEVICES:
        assert np.abs(traj[f"{d}.u_g"]).max() <= 2.0 + 1e-12
        assert np.abs(traj[f"{d}.u_s"]).max() <= 2.0 + 1e-12
        assert np.abs(traj[f"{d}.Omega"] - 600.0).max() < 180.0
    assert all(np.isfinite(v).all() for v in traj.values())


def test_without_the_wheels_the_gimbal_rates_blow_up_near_the_singularity(servo_fmu):
    # The same slew with the wheels' weight 1e-8 (a plain pseudo-inverse of
    # A): the scenario does pass the singularity, and only the wheels keep
    # the gimbal rates small.
    c = sl.make_controller(w_s0=1e-8)
    traj = sl.run(servo_fmu, c, 10.0, STEP, NEAR_SINGULAR, record=RECORD)
    assert sl.peak_gimbal_rate(traj) > 1.0


def test_slew_from_zero_gimbal_angles(servo_fmu):
    traj = sl.run(servo_fmu, sl.make_controller(), T_END, STEP, {}, record=RECORD)
    assert sl.pointing_error(traj)[-1] < 1e-4
    assert sl.settling_time(traj, threshold=1e-3) < 50.0


def test_the_controller_follows_the_protocol(servo_fmu):
    c = sl.make_controller(axis=(1.0, 0.0, 0.0), angle_deg=10.0, omega_n=0.3)
    assert len(c.inputs) == 8 and all(n.endswith(("gamma_dot_cmd", "Omega_cmd")) for n in c.inputs)
    traj = sl.run(servo_fmu, c, 40.0, STEP, {}, record=RECORD)
    target = sl.axis_angle_quat((1.0, 0.0, 0.0), math.radians(10.0))
    assert sl.pointing_error(traj, target=target)[-1] < 1e-4
    assert sl.pointing_error(traj)[-1] == sl.pointing_error(traj, target=target)[-1]
    assert sl.pointing_error(traj)[0] == pytest.approx(math.radians(10.0), rel=1e-9)


def test_input_extrapolation_makes_the_20_ms_loop_more_accurate(servo_fmu):
    # Deviation over 10 s from the same loop at a 2 ms step, with the
    # commands held over each 20 ms step and with them ramped by their last
    # slope (fmi2SetRealInputDerivatives). Measured: attitude 5.0e-3 rad held,
    # 5.6e-4 rad ramped; gimbal rates 2.9e-3 and 8.5e-4 rad/s.
    rows = sl.extrapolation_gain(servo_fmu, t_end=10.0, h=STEP, h_ref=0.002)
    (att_held, rate_held), (att_ramp, rate_ramp) = rows[False], rows[True]
    assert att_ramp < 0.5 * att_held, rows
    assert rate_ramp < 0.5 * rate_held, rows
