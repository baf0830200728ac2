#!/usr/bin/env python3
"""Vibration suppression of a hinge-connected space structure with its VSCMGs
(docs/control.md).

1. `gyroflex linearize` about the operating point (the structure at rest,
   undeformed, wheels at their nominal speeds): A, B, C, D with the FMU's
   inputs and outputs.
2. The design model: the free-floating structure conserves its linear and
   angular momentum (outputs `system.p`, `system.H`), which no internal
   actuator changes; the model is restricted to the subspace of the
   operating point's momentum by eliminating the hub's six speeds, and
   states that are constant or influence nothing are removed.
3. Discrete LQR at the controller's sampling period (zero-order hold, which
   is what a co-simulation master does between communication points), with
   Bryson weights; inputs: the gimbal-rate and wheel-speed commands.
4. Open and closed loop through the FMU in fmpy (FMU2Slave), the controller
   reading the FMU's outputs and writing its inputs every period.
5. Settling time of the members' tip deflections and damping ratios of the
   structural modes, before and after; a JSON summary and an SVG plot.

Usage:
    python3 scripts/vibration_suppression.py [--model M.toml] [--t-end 40]
        [--dt 0.02] [--out DIR] [--json out.json] [--svg out.svg] [--fmu M.fmu]
The plot goes to DIR/vibration_suppression.svg (DIR: --out, default a new
temporary folder; printed on stderr), or to --svg; the JSON summary to
--json, else to standard output. Nothing is written into the repository
unless asked (`--svg docs/vibration_suppression.svg` regenerates the
documentation's plot).
Needs numpy, scipy, fmpy; GYROFLEX_BIN names the gyroflex executable
(default target/release/gyroflex).
"""

import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile

import numpy as np
import scipy.linalg

ROOT = pathlib.Path(__file__).resolve().parents[1]
DEFAULT_MODEL = ROOT / "models" / "space_structure_control.toml"


def gyroflex_bin():
    return pathlib.Path(os.environ.get("GYROFLEX_BIN", ROOT / "target" / "release" / "gyroflex"))


def run(*args):
    subprocess.run([str(gyroflex_bin()), *map(str, args)], check=True, capture_output=True)


def load_npz(path):
    d = np.load(path)
    lab = lambda k: [str(s) for s in d[k]]
    return {
        k: {"data": d[k], "rows": lab(k + "_rows"), "cols": lab(k + "_cols")}
        for k in ["A", "B", "C", "D", "E", "x0", "w0", "y0"]
    }


def linearize(model, work, state=None):
    out = work / ("lin_op.npz" if state else "lin_init.npz")
    args = ["linearize", model, "-o", out]
    if state:
        args += ["--state", state]
    run(*args)
    return load_npz(out)


def operating_point(model, work):
    """The model's initial state with every deflection, speed and gimbal rate
    set to zero; hinge quaternions, gimbal angles and wheel speeds kept."""
    lin = linearize(model, work)
    tangent = set(lin["A"]["rows"])
    x = lin["x0"]["data"][:, 0].copy()
    for i, name in enumerate(lin["x0"]["rows"]):
        quaternion = name not in tangent  # replaced by theta in the tangent state
        if not quaternion and not name.endswith((".gamma", ".Omega")):
            x[i] = 0.0
    path = work / "operating_point.json"
    path.write_text(json.dumps({"t": 0.0, "x": list(x)}))
    return linearize(model, work, path)


def design_model(lin, input_names):
    """Restricts (A, B) to the momentum of the operating point and removes
    constant and passive states; returns (A_r, B_r, kept labels, T) with
    δx = T δx_r."""
    A, B, C = lin["A"]["data"], lin["B"]["data"], lin["C"]["data"]
    rows = lin["A"]["rows"]
    n = len(rows)
    inputs = [lin["B"]["cols"].index(u) for u in input_names]
    B = B[:, inputs]
    cons = [lin["C"]["rows"].index(f"system.{q}[{k}]") for q in "pH" for k in (1, 2, 3)]
    c = C[cons, :]
    # Conservation: c A = 0 and c B = 0 (internal actuators); a check of
    # the linear model, to round-off of the scale of the entries.
    scale = np.abs(c).max() * max(np.abs(A).max(), 1.0)
    assert np.abs(c @ A).max() < 1e-6 * scale, "momentum is not conserved by A"
    assert np.abs(c @ B).max() < 1e-6 * scale, "the actuators change the momentum"
    # Eliminate the free root's six speeds (its 6x6 block of c is the
    # locked structure's inertia, invertible).
    root = rows[[i for i, r in enumerate(rows) if ".joint.theta[" in r][0]].split(".")[0]
    elim = [rows.index(f"{root}.joint.u[{k}]") for k in range(1, 7)]
    keep = [i for i in range(n) if i not in elim]
    T = np.zeros((n, len(keep)))
    T[keep, range(len(keep))] = 1.0
    T[elim, :] = -np.linalg.solve(c[:, elim], c[:, keep])
    Ar, Br, labels = A[keep] @ T, B[keep], [rows[i] for i in keep]
    # Remove constants (zero rows of A and B) and states that influence
    # nothing (zero columns of A), until none is left.
    while True:
        tol = 1e-12 * max(np.abs(Ar).max(), 1.0)
        const = [i for i in range(len(labels))
                 if np.abs(Ar[i]).max() <= tol and np.abs(Br[i]).max() <= tol]
        passive = [i for i in range(len(labels)) if np.abs(Ar[:, i]).max() <= tol]
        drop = sorted(set(const) | set(passive))
        if not drop:
            break
        k = [i for i in range(len(labels)) if i not in drop]
        Ar, Br, T = Ar[np.ix_(k, k)], Br[k], T[:, k]
        labels = [labels[i] for i in k]
    return Ar, Br, labels, T


def bryson_scale(label):
    """Largest acceptable deviation of a state (Bryson's rule)."""
    for suffix, s in [(".eta_dot[", 0.02), (".eta[", 0.002), (".joint.theta[", 0.05),
                      (".joint.q[", 0.005), (".joint.u[", 0.005), (".gamma_dot", 0.5),
                      (".gamma", 1.0), (".Omega", 50.0)]:
        if suffix in label:
            return s
    raise ValueError(label)


def input_scale(name):
    return 0.3 if name.endswith(".gamma_dot_cmd") else 50.0


def lqr_discrete(Ar, Br, labels, input_names, dt):
    """Zero-order-hold discretization and the discrete LQR gain."""
    n, m = Br.shape
    big = np.zeros((n + m, n + m))
    big[:n, :n], big[:n, n:] = Ar, Br
    phi = scipy.linalg.expm(big * dt)
    Ad, Bd = phi[:n, :n], phi[:n, n:]
    Q = np.diag([1.0 / bryson_scale(s) ** 2 for s in labels])
    R = np.diag([1.0 / input_scale(u) ** 2 for u in input_names])
    P = scipy.linalg.solve_discrete_are(Ad, Bd, Q, R)
    K = np.linalg.solve(R + Bd.T @ P @ Bd, Bd.T @ P @ Ad)
    return Ad, Bd, K


def oscillatory_modes(s):
    """(frequency Hz, damping ratio) of the eigenvalues s with Im s > 0."""
    out = [(abs(z.imag) / (2 * np.pi), -z.real / abs(z)) for z in s if z.imag > 1e-9]
    return sorted(out)


def quat_log(q0, q):
    """Rotation vector of q0⁻¹ ⊗ q (scalar-first quaternions), eq. (12.1)."""
    w0, v0 = q0[0], np.asarray(q0[1:])
    w1, v1 = q[0], np.asarray(q[1:])
    w = w0 * w1 + v0 @ v1
    v = w0 * v1 - w1 * v0 - np.cross(v0, v1)
    if w < 0:
        w, v = -w, -v
    s = np.linalg.norm(v)
    return v * (2.0 * np.arctan2(s, w) / s) if s > 1e-12 else 2.0 * v


class Plant:
    """The FMU in fmpy, stepped by the controller."""

    def __init__(self, fmu):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        self.md = read_model_description(fmu)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.dir = extract(fmu)
        self.slave = FMU2Slave(
            guid=self.md.guid, unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName="plant")
        self.slave.instantiate()
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()
        self.t = 0.0

    def get(self, names):
        return np.array(self.slave.getReal([self.vr[n] for n in names]))

    def set(self, names, values):
        self.slave.setReal([self.vr[n] for n in names], list(map(float, values)))

    def step(self, dt):
        self.slave.doStep(currentCommunicationPoint=self.t, communicationStepSize=dt)
        self.t += dt

    def close(self):
        import shutil

        self.slave.terminate()
        self.slave.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def simulate(fmu, lin, labels, input_names, K, t_end, dt):
    """Co-simulation; K = None is the open loop. Returns times, tip
    deflection norms per member, and the gimbal-rate commands."""
    x0 = dict(zip(lin["x0"]["rows"], lin["x0"]["data"][:, 0]))
    w0 = dict(zip(lin["w0"]["rows"], lin["w0"]["data"][:, 0]))
    plant = Plant(fmu)
    tips = sorted({n.rsplit(".disp", 1)[0] for n in plant.vr if n.endswith(".tip.disp[1]")})
    rot = {}  # theta label -> (quaternion output names, operating quaternion)
    for s in labels:
        if ".joint.theta[" in s:
            body = s.split(".")[0]
            qn = [f"{body}.joint.q[{k}]" for k in range(4, 8) if f"{body}.joint.q[{k}]" in x0]
            if not qn:  # spherical joint: q[1..4]
                qn = [f"{body}.joint.q[{k}]" for k in range(1, 5)]
            rot[s] = (qn, np.array([x0[q] for q in qn]))
    direct = [s for s in labels if s not in rot]
    ts, defl, cmds = [], [], []
    steps = int(round(t_end / dt))
    for k in range(steps + 1):
        vals = dict(zip(direct, plant.get(direct)))
        dx = np.empty(len(labels))
        for i, s in enumerate(labels):
            if s in rot:
                qn, q0 = rot[s]
                dx[i] = quat_log(q0, plant.get(qn))[int(s[-2]) - 1]
            else:
                dx[i] = vals[s] - x0[s]
        dw = -K @ dx if K is not None else np.zeros(len(input_names))
        w = [w0[u] + dw[j] for j, u in enumerate(input_names)]
        ts.append(plant.t)
        defl.append([np.linalg.norm(plant.get([f"{t}.disp[{i}]" for i in (1, 2, 3)])) for t in tips])
        cmds.append([dw[j] for j, u in enumerate(input_names) if u.endswith("gamma_dot_cmd")])
        if k == steps:
            break
        plant.set(input_names, w)
        plant.step(dt)
    plant.close()
    return np.array(ts), np.array(defl), np.array(cmds), tips


def settling_time(t, y, fraction=0.02):
    """Time after which y stays below `fraction` of its peak (None: never
    within the run)."""
    above = np.nonzero(y > fraction * y.max())[0]
    if len(above) == 0 or above[-1] == len(y) - 1:
        return None
    return float(t[above[-1] + 1])


def svg_plot(t, open_y, closed_y, cmds, names, path):
    """Two panels: tip deflection (open, closed) and gimbal-rate commands."""
    W, H, pad = 760, 520, 60
    ph = (H - 3 * pad) / 2

    def panel(y0, series, ylabel, title):
        ymax = max(max(np.abs(s).max() for s, _, _ in series), 1e-12)
        lo = -ymax if any(s.min() < 0 for s, _, _ in series) else 0.0
        X = lambda v: pad + (W - 2 * pad) * v / t[-1]
        Y = lambda v: y0 + ph * (1 - (v - lo) / (ymax - lo))
        out = [f'<rect x="{pad}" y="{y0}" width="{W - 2 * pad}" height="{ph}" fill="none" stroke="#888"/>',
               f'<text x="{pad}" y="{y0 - 8}" font-size="13">{title}</text>',
               f'<text x="12" y="{y0 + ph / 2}" font-size="11" transform="rotate(-90 12 {y0 + ph / 2})">{ylabel}</text>',
               f'<text x="{pad - 4}" y="{Y(ymax) + 4}" font-size="10" text-anchor="end">{ymax:.3g}</text>',
               f'<text x="{pad - 4}" y="{Y(lo) + 4}" font-size="10" text-anchor="end">{lo:.3g}</text>']
        for k, (s, color, label) in enumerate(series):
            pts = " ".join(f"{X(a):.1f},{Y(b):.1f}" for a, b in zip(t, s))
            out.append(f'<polyline points="{pts}" fill="none" stroke="{color}" stroke-width="1.2"/>')
            out.append(f'<text x="{W - pad - 6}" y="{y0 + 16 + 14 * k}" font-size="11" fill="{color}" text-anchor="end">{label}</text>')
        return out

    colors = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"]
    body = panel(pad, [(open_y, "#999999", "open loop"), (closed_y, colors[0], "LQR (gimbal rates, wheel speeds)")],
                 "max tip deflection [m]", "Largest elastic tip deflection of the members")
    body += panel(2 * pad + ph, [(cmds[:, k], colors[k % 4], names[k]) for k in range(cmds.shape[1])],
                  "command [rad/s]", "Gimbal-rate commands of the LQR (deviation from the operating point)")
    for v in np.linspace(0, t[-1], 5):
        x = pad + (W - 2 * pad) * v / t[-1]
        body.append(f'<text x="{x:.1f}" y="{H - pad + 18}" font-size="10" text-anchor="middle">{v:.0f}</text>')
    body.append(f'<text x="{W / 2}" y="{H - 16}" font-size="11" text-anchor="middle">time [s]</text>')
    path.write_text(f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif">\n'
                    + "\n".join(body) + "\n</svg>\n")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--model", type=pathlib.Path, default=DEFAULT_MODEL)
    ap.add_argument("--fmu", type=pathlib.Path, help="the model's FMU (default: built here)")
    ap.add_argument("--t-end", type=float, default=40.0)
    ap.add_argument("--dt", type=float, default=0.02, help="controller period [s]")
    ap.add_argument("--json", type=pathlib.Path)
    ap.add_argument("--svg", type=pathlib.Path,
                    help="the plot (default: DIR/vibration_suppression.svg)")
    ap.add_argument("--out", type=pathlib.Path,
                    help="folder of the plot (default: a new temporary folder)")
    a = ap.parse_args(argv)
    if a.svg is None:
        out = a.out if a.out is not None else pathlib.Path(
            tempfile.mkdtemp(prefix="vibration_suppression-"))
        out.mkdir(parents=True, exist_ok=True)
        a.svg = out / "vibration_suppression.svg"
    with tempfile.TemporaryDirectory() as tmp:
        work = pathlib.Path(tmp)
        lin = operating_point(a.model, work)
        input_names = [u for u in lin["B"]["cols"] if u.endswith((".gamma_dot_cmd", ".Omega_cmd"))]
        Ar, Br, labels, _ = design_model(lin, input_names)
        Ad, Bd, K = lqr_discrete(Ar, Br, labels, input_names, a.dt)
        s_open = np.linalg.eigvals(Ar)
        z_closed = np.linalg.eigvals(Ad - Bd @ K)
        s_closed = np.log(z_closed.astype(complex)) / a.dt
        fmu = a.fmu
        if fmu is None:
            fmu = work / "plant.fmu"
            run("build", a.model, "-o", fmu)
        t, d_open, _, tips = simulate(fmu, lin, labels, input_names, None, a.t_end, a.dt)
        _, d_closed, cmds, _ = simulate(fmu, lin, labels, input_names, K, a.t_end, a.dt)
    y_open, y_closed = d_open.max(axis=1), d_closed.max(axis=1)
    gimbal_names = [u.replace("_cmd", "") for u in input_names if u.endswith("gamma_dot_cmd")]
    summary = {
        "model": str(a.model.name),
        "design_states": labels,
        "inputs": input_names,
        "controller_period_s": a.dt,
        "t_end_s": a.t_end,
        "closed_loop_spectral_radius": float(np.abs(z_closed).max()),
        "open_loop_modes": [{"f_hz": f, "zeta": z} for f, z in oscillatory_modes(s_open)],
        "closed_loop_modes": [{"f_hz": f, "zeta": z} for f, z in oscillatory_modes(s_closed)],
        "min_damping_above_0.5Hz": {
            "open": min(z for f, z in oscillatory_modes(s_open) if f > 0.5),
            "closed": min(z for f, z in oscillatory_modes(s_closed) if f > 0.5),
        },
        "peak_tip_deflection_m": float(y_open.max()),
        "settling_time_2pct_s": {"open": settling_time(t, y_open), "closed": settling_time(t, y_closed)},
        "final_over_peak": {"open": float(y_open[-1] / y_open.max()),
                            "closed": float(y_closed[-1] / y_closed.max())},
        "max_gimbal_rate_command": float(np.abs(cmds).max()),
        "tips": tips,
    }
    svg_plot(t, y_open, y_closed, cmds, gimbal_names, a.svg)
    print(f"wrote {a.svg}", file=sys.stderr)
    text = json.dumps(summary, indent=2)
    if a.json:
        a.json.write_text(text + "\n")
    else:
        print(text)
    return summary


if __name__ == "__main__":
    main(sys.argv[1:])
