"""Quaternion-feedback attitude control with a singularity-robust VSCMG
steering law, in closed loop with a gyroflex FMU (docs/control.md).

The controller reads everything it needs from the FMU: the bus attitude and
rate, each device's wheel speed and its columns of the cluster's
angular-momentum Jacobians (`<dev>.dh_dgamma`, `<dev>.dh_dOmega`, body
frame, docs/derivation.md (5.9)), and at reset the bus inertia and the wheel
servo bandwidths (parameters). It writes the servo commands
`<dev>.gamma_dot_cmd` and `<dev>.Omega_cmd` of `models/bus_4vscmg_servo.toml`.

Protocol (shared with the campaign runner):

    c = make_controller(**params)
    fmu: instantiate, set start values, enter/exit initialization mode
    c.reset(read)                      # read(names) -> list of floats
    for each communication point t:
        y = getReal(c.outputs); u = c.step(t, y); setReal(c.inputs, u); doStep(t, h)

Control law (Wie, "Space Vehicle Dynamics and Control", §7.3): the body
torque `u = -I (2 k q_e + c ω)` with `q_e` the vector part of the attitude
error quaternion (sign so that its scalar part is >= 0), `k = ω_n²`,
`c = 2 ζ ω_n`. The cluster must then change its momentum by
`ḣ = -u - ω × (I ω + h)`, so that `I ω̇ = u`.

Steering (Schaub, Vadali & Junkins 1998, the VSCMG weighted pseudo-inverse):
`ḣ = A γ̇ + B Ω̇` with `A = [∂h/∂γ_i]`, `B = [∂h/∂Ω_i]`; the rates are
`[γ̇; Ω̇] = W Qᵀ (Q W Qᵀ)⁻¹ ḣ`, `Q = [A B]`, `W = diag(w_g 1, w_s(δ) 1)`,
with the wheel weight `w_s = w_s0 exp(-μ δ)` growing as the gimbal
singularity measure `δ = det(A Aᵀ) / h_w⁶` goes to 0: far from a singular
gimbal configuration the gimbals do the work (CMG mode), near one the wheels
take the torque the gimbals cannot give. The wheel speed command is the
integral of `Ω̇` plus the lead `Ω̇ / bw` that a first-order servo of
bandwidth `bw` needs to follow a ramp.

Run as a script (after `cargo build --release --workspace`):

    python examples/python/steering_law.py [--fmu bus_4vscmg_servo.fmu]

prints the final pointing error, the settling time and the peak gimbal rate.
"""

import argparse
import math
import pathlib
import subprocess
import sys
import tempfile

import numpy as np

DEVICES = ("cmg1", "cmg2", "cmg3", "cmg4")

# The default manoeuvre: a 30° rotation about an axis with a large component
# on the pyramid axis z (the direction in which the gimbals are singular in
# the configuration NEAR_SINGULAR_GAMMA0 below).
DEFAULT_AXIS = (0.3, -0.2, 0.93)
DEFAULT_ANGLE_DEG = 30.0

# Gimbal angles (rad) of the four VSCMGs of bus_4vscmg_servo at which every
# transverse axis t̂_i lies in the x-y plane (γ = ±90°, see docs/control.md):
# the gimbals cannot give a torque about z (det(A Aᵀ) = 0). Offset by
# 0.05 rad, a start close to that singular configuration.
SINGULAR_GAMMA = (math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2)
NEAR_SINGULAR_GAMMA0 = tuple(g + 0.05 for g in SINGULAR_GAMMA)


def quat_mul(a, b):
    """Hamilton product, scalar first (docs/derivation.md (2.1))."""
    a0, av = a[0], np.asarray(a[1:])
    b0, bv = b[0], np.asarray(b[1:])
    return np.concatenate(([a0 * b0 - av @ bv], a0 * bv + b0 * av + np.cross(av, bv)))


def quat_conj(q):
    return np.array([q[0], -q[1], -q[2], -q[3]])


def axis_angle_quat(axis, angle):
    """The unit quaternion of a rotation by `angle` (rad) about `axis`."""
    n = np.asarray(axis, dtype=float)
    n = n / np.linalg.norm(n)
    return np.concatenate(([math.cos(angle / 2)], math.sin(angle / 2) * n))


def error_quaternion(q, target):
    """The body's attitude relative to the target, scalar part >= 0."""
    qe = quat_mul(quat_conj(target), q)
    return qe if qe[0] >= 0 else -qe


def singularity_measure(a, h_w):
    """`det(A Aᵀ) / h_w⁶`: 0 at a singular gimbal configuration, of order 1
    far from one (`h_w` the nominal wheel momentum of one device)."""
    return float(np.linalg.det(a @ a.T) / h_w**6)


class Controller:
    """Quaternion feedback and a singularity-robust weighted pseudo-inverse
    (module docstring). Build with `make_controller`."""

    def __init__(self, target, devices, body, omega_n, zeta, w_s0, mu, w_g):
        self.target = np.asarray(target, dtype=float)
        self.devices = tuple(devices)
        self.body = body
        self.omega_n, self.zeta = omega_n, zeta
        self.w_s0, self.mu, self.w_g = w_s0, mu, w_g
        d = self.devices
        self.outputs = (
            [f"{body}.quat[{i}]" for i in range(1, 5)]
            + [f"{body}.omega[{i}]" for i in range(1, 4)]
            + [f"{n}.Omega" for n in d]
            + [f"{n}.gamma_dot" for n in d]
            + [f"{n}.spin_axis_now[{i}]" for n in d for i in range(1, 4)]
            + [f"{n}.transverse_axis_now[{i}]" for n in d for i in range(1, 4)]
            + [f"{n}.dh_dgamma[{i}]" for n in d for i in range(1, 4)]
            + [f"{n}.dh_dOmega[{i}]" for n in d for i in range(1, 4)]
        )
        self.inputs = [f"{n}.gamma_dot_cmd" for n in d] + [f"{n}.Omega_cmd" for n in d]
        self.last_delta = float("nan")

    def reset(self, read):
        """Reads the bus inertia, the wheel inertias, speeds and servo
        bandwidths; starts the wheel speed references at the speeds."""
        n = len(self.devices)
        inertia = read([f"{self.body}.inertia[{i}]" for i in range(1, 4)])
        products = read([f"{self.body}.inertia_products[{i}]" for i in range(1, 4)])
        ixy, ixz, iyz = products
        self.inertia = np.array(
            [
                [inertia[0], ixy, ixz],
                [ixy, inertia[1], iyz],
                [ixz, iyz, inertia[2]],
            ]
        )
        self.bandwidth = np.array(read([f"{d}.servo.wheel_bandwidth" for d in self.devices]))
        self.gimbal_bandwidth = np.array(read([f"{d}.servo.gimbal_bandwidth" for d in self.devices]))
        per_device = {
            k: np.array(read([f"{d}.{k}" for d in self.devices]))
            for k in ("I_Gs", "I_Gt", "I_Gg", "I_Ws", "I_Wt")
        }
        self.i_ws = per_device["I_Ws"]
        # J_s, J_t, J_g of eq. (5.2).
        self.j_s = per_device["I_Gs"] + per_device["I_Ws"]
        self.j_t = per_device["I_Gt"] + per_device["I_Wt"]
        self.j_g = per_device["I_Gg"] + per_device["I_Wt"]
        self.omega_ref = np.array(read([f"{d}.Omega" for d in self.devices]))
        self.h_w = float(np.mean(self.i_ws * np.abs(self.omega_ref)))
        self.t_last = None
        assert self.omega_ref.shape == (n,)

    def _unpack(self, y):
        """The outputs by meaning: attitude, rate, per-device wheel speeds
        and gimbal rates, axes now and Jacobian columns (3 x n each)."""
        n = len(self.devices)
        y = np.asarray(y, dtype=float)
        q, w = y[0:4], y[4:7]
        wheel, gamma_dot = y[7 : 7 + n], y[7 + n : 7 + 2 * n]
        cols = [y[7 + (2 + 3 * m) * n : 7 + (5 + 3 * m) * n].reshape(n, 3).T for m in range(4)]
        return q, w, wheel, gamma_dot, cols

    def steer(self, a, b, hdot):
        """Gimbal rates and wheel accelerations giving `hdot` (weighted
        pseudo-inverse, module docstring)."""
        n = a.shape[1]
        self.last_delta = singularity_measure(a, self.h_w)
        w_s = self.w_s0 * math.exp(-self.mu * self.last_delta)
        # Columns scaled to torque per unit of the scaled rates h_w γ̇ and
        # I_Ws Ω̇ (both N m), so that the weights compare like with like.
        scale = np.concatenate((np.full(n, self.h_w), self.i_ws))
        q = np.hstack((a, b)) / scale
        weights = np.concatenate((np.full(n, self.w_g), np.full(n, w_s)))
        qw = q * weights
        rates = weights * (q.T @ np.linalg.solve(qw @ q.T, hdot)) / scale
        return rates[:n], rates[n:]

    def servo_commands(self, w, wheel, gamma_dot, s, t_axis, gamma_dot_des, omega_dot_des, dt):
        """The servo commands that give the desired rates. The rate loops
        (5.8) are proportional, so each needs the torque the motor must
        supply at the desired rate in feed-forward: the gimbal's gyroscopic
        torque `(J_s - J_t) ω_s ω_t + I_Ws Ω ω_t` of (5.6), and the wheel's
        `I_Ws γ̇ ω_t` of (5.7); the wheel's speed reference integrates Ω̇."""
        w_s, w_t = s.T @ w, t_axis.T @ w
        gyro = (self.j_s - self.j_t) * w_s * w_t + self.i_ws * wheel * w_t
        gamma_dot_cmd = gamma_dot_des - gyro / (self.j_g * self.gimbal_bandwidth)
        self.omega_ref = self.omega_ref + omega_dot_des * dt
        omega_cmd = self.omega_ref + (omega_dot_des + gamma_dot * w_t) / self.bandwidth
        return gamma_dot_cmd, omega_cmd

    def step(self, t, y):
        q, w, wheel, gamma_dot, (s, t_axis, a, b) = self._unpack(y)
        qe = error_quaternion(q, self.target)
        k, c = self.omega_n**2, 2 * self.zeta * self.omega_n
        torque = -self.inertia @ (2 * k * qe[1:] + c * w)
        h = b @ wheel  # wheel momentum Σ I_Ws Ω ŝ (eq. (5.9): ∂h/∂Ω = I_Ws ŝ)
        hdot = -torque - np.cross(w, self.inertia @ w + h)
        gamma_dot_des, omega_dot_des = self.steer(a, b, hdot)
        dt = 0.0 if self.t_last is None else t - self.t_last
        self.t_last = t
        gamma_dot_cmd, omega_cmd = self.servo_commands(
            w, wheel, gamma_dot, s, t_axis, gamma_dot_des, omega_dot_des, dt
        )
        return list(gamma_dot_cmd) + list(omega_cmd)


def make_controller(
    target=None,
    axis=DEFAULT_AXIS,
    angle_deg=DEFAULT_ANGLE_DEG,
    devices=DEVICES,
    body="bus",
    omega_n=0.25,
    zeta=0.9,
    w_s0=2.0,
    mu=10.0,
    w_g=1.0,
):
    """A controller slewing `body` to `target` (a unit quaternion, scalar
    first, body to inertial; default: `angle_deg` about `axis` from the
    identity). Natural frequency `omega_n` (rad/s) and damping ratio `zeta`
    of the attitude loop; steering weights `w_g` (gimbals), `w_s0` and `mu`
    (wheels: `w_s0 exp(-mu δ)`)."""
    if target is None:
        target = axis_angle_quat(axis, math.radians(angle_deg))
    return Controller(target, devices, body, omega_n, zeta, w_s0, mu, w_g)


# Metric helpers over a trajectory: a dict of numpy arrays keyed by FMU
# variable name, plus "time" (and optionally "target.quat[1..4]").


def _target_of(traj, target):
    if target is not None:
        return np.asarray(target, dtype=float)
    if "target.quat[1]" in traj:
        return np.array([traj[f"target.quat[{i}]"][0] for i in range(1, 5)])
    return axis_angle_quat(DEFAULT_AXIS, math.radians(DEFAULT_ANGLE_DEG))


def pointing_error(traj, target=None, body="bus"):
    """The rotation angle (rad) between the body's attitude and the target
    at every sample: `target` if given, else the trajectory's
    `target.quat[1..4]` (as `run` records them), else the default manoeuvre."""
    tq = _target_of(traj, target)
    q = np.stack([traj[f"{body}.quat[{i}]"] for i in range(1, 5)], axis=1)
    qe0 = np.abs(q @ tq)  # scalar part of conj(target) ⊗ q
    return 2.0 * np.arccos(np.clip(qe0 / np.linalg.norm(q, axis=1), -1.0, 1.0))


def settling_time(traj, threshold=1e-3, target=None, body="bus"):
    """The first time after which the pointing error stays below
    `threshold` (rad); inf if it never does."""
    err = pointing_error(traj, target, body)
    above = np.nonzero(err >= threshold)[0]
    if len(above) == 0:
        return float(traj["time"][0])
    if above[-1] == len(err) - 1:
        return float("inf")
    return float(traj["time"][above[-1] + 1])


def peak_gimbal_rate(traj):
    """The largest |gimbal rate| (rad/s) of any device (`<dev>.gamma_dot`)."""
    rates = [np.abs(v) for k, v in traj.items() if k.endswith(".gamma_dot")]
    return float(max(r.max() for r in rates))


class JacobiLink:
    """The controller seen through the connections of a co-simulation
    master that steps every FMU from the same communication point and then
    exchanges their values (a Jacobi master: fmpy's SSP master, the
    controller FMU of gyroflex.controller_fmu; docs/control.md):

    - the commands the controller computes at t_k drive the plant over
      [t_k+1, t_k+2] (the one-step delay of a connection);
    - the connections carry 0 before the first exchange: the plant steps
      over [0, h] with zero commands, the controller sees zero inputs at
      t = 0 and so holds its outputs at their start values (`initial`, the
      plant's initial commands), which drive the plant over [h, 2h]; the
      controller starts (`reset`) at t = h."""

    def __init__(self, controller, read, initial):
        self.controller, self.read = controller, read
        self.initial = list(initial)
        self.carried = [0.0] * len(self.initial)

    def commands(self, k, t, y):
        """The controller FMU's outputs after its step at t = k h."""
        if k == 0:
            return self.initial
        if k == 1:
            self.controller.reset(self.read)
        return self.controller.step(t, y)

    def exchange(self, computed):
        """What drives the plant over this step; `computed` the next."""
        applied, self.carried = self.carried, list(computed)
        return applied


def run(fmu_path, controller, t_end=60.0, h=0.02, start_values=None, record=(), extrapolate=False, jacobi=False):
    """The closed loop of the protocol in fmpy; returns the trajectory (the
    controller's outputs, `record`'s names, the commands, "time",
    "target.quat[1..4]" and "singularity_measure"). With `extrapolate`, the
    commands ramp across each step with the slope of their last change
    (`fmi2SetRealInputDerivatives`, first-order extrapolation) instead of
    being held. With `jacobi`, the loop is that of the SSP package under a
    Jacobi master (`JacobiLink`: the commands one step late); the recorded
    commands are the controller's outputs at each point, not the ones
    driving the plant."""
    if extrapolate and jacobi:
        raise ValueError("extrapolate and jacobi do not combine")
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu_path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipdir = extract(str(fmu_path))
    s = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzipdir,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="plant",
    )
    s.instantiate()
    try:
        s.setupExperiment(startTime=0.0)
        for name, value in (start_values or {}).items():
            s.setReal([vr[name]], [value])
        s.enterInitializationMode()
        s.exitInitializationMode()
        read = lambda names: s.getReal([vr[n] for n in names])  # noqa: E731
        us = [vr[n] for n in controller.inputs]
        link = JacobiLink(controller, read, s.getReal(us)) if jacobi else None
        if link is None:
            controller.reset(read)
        names = list(dict.fromkeys(list(controller.outputs) + list(record)))
        ys = [vr[n] for n in controller.outputs]
        rec = [vr[n] for n in names]
        rows, cmds, deltas, times = [], [], [], []
        steps = int(round(t_end / h))
        for k in range(steps + 1):
            t = k * h
            y = s.getReal(ys)
            u = controller.step(t, y) if link is None else link.commands(k, t, y)
            rows.append(s.getReal(rec))
            cmds.append(u)
            deltas.append(controller.last_delta)
            times.append(t)
            if k == steps:
                break
            s.setReal(us, u if link is None else link.exchange(u))
            if extrapolate and len(cmds) > 1:
                slope = [(a - b) / h for a, b in zip(cmds[-1], cmds[-2])]
                s.setRealInputDerivatives(us, [1] * len(us), slope)
            s.doStep(t, h)
        s.terminate()
    finally:
        s.freeInstance()
    traj = {"time": np.array(times), "singularity_measure": np.array(deltas)}
    rows, cmds = np.array(rows), np.array(cmds)
    for j, n in enumerate(names):
        traj[n] = rows[:, j]
    for j, n in enumerate(controller.inputs):
        traj[n] = cmds[:, j]
    for i in range(4):
        traj[f"target.quat[{i + 1}]"] = np.full(len(times), controller.target[i])
    return traj


def extrapolation_gain(fmu_path, t_end=10.0, h=0.02, h_ref=0.002, start_values=None):
    """The accuracy gain of input extrapolation on the closed loop: the
    largest deviation of the attitude (rad) and of the gimbal rates (rad/s)
    from a reference loop at `h_ref`, at the communication step `h` with the
    commands held and with them ramped (first-order extrapolation)."""
    names = [f"{d}.gamma_dot" for d in DEVICES]
    ref = run(fmu_path, make_controller(), t_end, h_ref, start_values, record=names)
    every = int(round(h / h_ref))
    rows = {}
    for extrapolate in (False, True):
        tr = run(fmu_path, make_controller(), t_end, h, start_values, record=names, extrapolate=extrapolate)
        q_ref = np.stack([ref[f"bus.quat[{i}]"][::every] for i in range(1, 5)], axis=1)
        err = []
        for k in range(len(tr["time"])):
            q = np.array([tr[f"bus.quat[{i}]"][k] for i in range(1, 5)])
            qe = error_quaternion(q, q_ref[k])
            err.append(2 * math.atan2(np.linalg.norm(qe[1:]), qe[0]))
        rates = max(np.abs(tr[n] - ref[n][::every]).max() for n in names)
        rows[extrapolate] = (max(err), rates)
    return rows


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--fmu", help="the plant FMU (default: build models/bus_4vscmg_servo.toml)")
    p.add_argument("--t-end", type=float, default=60.0)
    p.add_argument("--step", type=float, default=0.02)
    p.add_argument("--from-zero", action="store_true", help="start at gamma = 0, not near the singular configuration")
    p.add_argument("--jacobi", action="store_true", help="the commands one step late, as through an SSP master (JacobiLink)")
    a = p.parse_args()
    root = pathlib.Path(__file__).resolve().parents[2]
    fmu = a.fmu
    if fmu is None:
        fmu = pathlib.Path(tempfile.mkdtemp()) / "bus_4vscmg_servo.fmu"
        gyroflex = root / "target" / "release" / "gyroflex"
        subprocess.run([gyroflex, "build", root / "models" / "bus_4vscmg_servo.toml", "-o", fmu], check=True)
    start = {} if a.from_zero else {f"{d}.gamma0": g for d, g in zip(DEVICES, NEAR_SINGULAR_GAMMA0)}
    c = make_controller()
    traj = run(fmu, c, a.t_end, a.step, start, record=[f"{d}.gamma_dot" for d in DEVICES], jacobi=a.jacobi)
    err = pointing_error(traj)
    print(f"final pointing error  {err[-1]:.3e} rad")
    print(f"settling time (1e-3)  {settling_time(traj):.2f} s")
    print(f"peak gimbal rate      {peak_gimbal_rate(traj):.4f} rad/s")
    print(f"min singularity meas. {np.nanmin(traj['singularity_measure']):.3e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
