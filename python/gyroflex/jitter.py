"""Jitter analysis of a rotor imbalance (issue #18 item 5, docs/jitter.md).

Sweeps one device's wheel speed, simulates a model variant with that wheel
imbalanced (``[[vscmg]] imbalance``, docs/model-format.md) through
``gyroflex simulate``, and computes the spectrum of a response (a body's
angular rate ``bus.omega`` or a sensor node's rotation
``array_left.tip.rot``) at every speed. It draws the waterfall of those
spectra against wheel speed (a Campbell plot): the 1x rotor line
``f = Omega / 2 pi``, and the structural (flexible) modes from
``gyroflex modes`` as lines; the response grows where the rotor line
crosses a mode. It also writes the 1x amplitude against wheel speed as CSV
or JSON.

    python -m gyroflex.jitter models/bus_4vscmg_flex_arrays.toml \\
        --device cmg1 --U_s 1e-3 --speeds 2:26:49 -o docs/jitter.svg \\
        --table jitter.csv

``--study`` instead measures, at one wheel speed, the error of the 1x
amplitude for RK4 at several steps and DOPRI5/DOP853 at several tolerances
against DOP853 at rtol 1e-13 (the step guidance of docs/solvers.md).

The response amplitude at the rotor harmonic is the least-squares fit of
``a cos(Omega t) + b sin(Omega t) + c`` to each component over the window
after ``--settle`` seconds (so the start-up transient has decayed), the
components combined as the root of the sum of squares. The waterfall's
spectra are Hann-windowed FFTs of the same window, scaled so that a sine of
amplitude A reads A.
"""

import argparse
import csv
import json
import math
import pathlib
import re
import subprocess
import sys
import tempfile

import numpy as np

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

from .executable import find_executable

RPM = 2.0 * math.pi / 60.0


def parse_speeds(text, rpm=False):
    """``"a:b:n"`` -> n wheel speeds from a to b [rad/s] (``rpm``: given in rpm)."""
    parts = text.split(":")
    if len(parts) != 3:
        raise ValueError(f"--speeds: expected START:STOP:N, found {text!r}")
    a, b, n = float(parts[0]), float(parts[1]), int(parts[2])
    if n < 1 or not (a > 0 and b >= a):
        raise ValueError(f"--speeds: expected 0 < START <= STOP and N >= 1, found {text!r}")
    scale = RPM if rpm else 1.0
    return np.linspace(a, b, n) * scale


def _blocks(lines):
    """(start, end) line ranges of the ``[[vscmg]]`` tables (up to the next header)."""
    heads = [i for i, l in enumerate(lines) if l.lstrip().startswith("[")]
    out = []
    for k, i in enumerate(heads):
        if lines[i].strip() == "[[vscmg]]":
            end = heads[k + 1] if k + 1 < len(heads) else len(lines)
            out.append((i, end))
    return out


def _key(line):
    m = re.match(r"\s*([A-Za-z_][A-Za-z0-9_]*)\s*=", line)
    return m.group(1) if m else None


def _set_formulation(lines, formulation):
    """``[solver] formulation = formulation`` (the table added if missing)."""
    heads = [i for i, l in enumerate(lines) if l.lstrip().startswith("[")]
    if "[solver]" not in [lines[i].strip() for i in heads]:
        return lines + ["", "[solver]", f'formulation = "{formulation}"']
    i = next(i for i in heads if lines[i].strip() == "[solver]")
    end = next((h for h in heads if h > i), len(lines))
    body = [l for l in lines[i + 1 : end] if _key(l) != "formulation"]
    return lines[: i + 1] + [f'formulation = "{formulation}"'] + body + lines[end:]


def variant(text, device, omega, imbalance=None, quiet=True, damping=None, lock=True, formulation=None):
    """The model text with ``device``'s wheel at ``omega`` [rad/s] and, if
    given, ``imbalance = {"model", "U_s", "U_d", "wheel_mass"}`` on it.

    ``lock``: every device becomes a ``momentum_wheel`` (gimbal held at
    ``gamma0``, wheel at ``Omega0``), the system whose modes ``gyroflex
    modes`` computes (gimbals locked, wheels at constant speed); free
    gimbals under zero torque would move the resonances away from the modes
    drawn, and a free wheel would not hold the swept speed.

    ``quiet``: the initial modal coordinates and rates and the hinge speeds
    are zeroed (``eta0``, ``eta_dot0`` removed, ``u0`` set to zeros), so the
    response is the imbalance's alone. ``damping``: every ``damping_ratio``
    of a flexible body set to that one ratio (an undamped resonance has no
    steady amplitude). ``formulation``: ``[solver] formulation`` set to it.
    The result is checked to parse as TOML and to name the device.
    """
    lines = text.splitlines()
    found = None
    for start, end in _blocks(lines):
        if any(_key(l) == "name" and f'"{device}"' in l for l in lines[start:end]):
            found = (start, end)
    if found is None:
        raise ValueError(f"no [[vscmg]] named {device!r} in the model")
    start, end = found
    drop = {"Omega0", "wheel_mass", "theta0", "imbalance"}
    body = [l for l in lines[start + 1 : end] if _key(l) not in drop]
    while body and not body[-1].strip():
        body.pop()
    body.append(f"Omega0 = {omega!r}")
    if imbalance is not None:
        body.append(f"wheel_mass = {imbalance['wheel_mass']!r}")
        body.append(
            'imbalance = {{ model = "{model}", U_s = {U_s!r}, U_d = {U_d!r} }}'.format(**imbalance)
        )
    body.append("")
    lines = lines[: start + 1] + body + lines[end:]
    if formulation is not None:
        lines = _set_formulation(lines, formulation)
    if lock:
        for start, end in reversed(_blocks(lines)):
            block = [l for l in lines[start + 1 : end] if _key(l) not in ("kind", "gamma_dot0")]
            lines = lines[: start + 1] + ['kind = "momentum_wheel"'] + block + lines[end:]
    out = []
    for l in lines:
        k = _key(l)
        if quiet and k in ("eta0", "eta_dot0"):
            continue
        if quiet and k == "u0":
            n = len(tomllib.loads(l)["u0"])
            l = "u0 = [" + ", ".join(["0.0"] * n) + "]"
        if damping is not None and k == "damping_ratio":
            l = f"damping_ratio = [{damping!r}]"
        out.append(l)
    result = "\n".join(out) + "\n"
    spec = tomllib.loads(result)
    assert any(d.get("name") == device for d in spec.get("vscmg", []))
    return result


def device_mass(text, device):
    """The ``mass`` of ``device`` in the model text (0 when absent)."""
    for d in tomllib.loads(text).get("vscmg", []):
        if d.get("name") == device:
            return float(d.get("mass", 0.0))
    raise ValueError(f"no [[vscmg]] named {device!r} in the model")


def simulate(exe, model, out, t_end, dt_out, solver=(), stats=None):
    """Runs ``gyroflex simulate`` of ``model`` into ``out`` (CSV); returns
    (column names, array of rows). ``solver``: extra options such as
    ``("--method", "rk4", "--step", "1e-3")``. ``stats``: a dict that
    receives the run's cost (``gyroflex simulate --stats``: derivative
    evaluations, steps, rejected steps, CPU seconds)."""
    args = [str(exe), "simulate", str(model), "--t-end", repr(t_end), "--dt-out", repr(dt_out)]
    args += ["-q", "-o", str(out), *solver]
    stats_file = pathlib.Path(str(out) + ".stats.json")
    if stats is not None:
        args += ["--stats", str(stats_file)]
    done = subprocess.run(args, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"gyroflex simulate {model} failed: {done.stderr.strip()}")
    if stats is not None:
        stats.update(json.loads(stats_file.read_text()))
    with open(out, newline="") as f:
        names = next(csv.reader(f))
    return names, np.loadtxt(out, delimiter=",", skiprows=1, ndmin=2)


def columns(names, output):
    """Indices of ``output``: that column, or its components ``output[i]``."""
    if output in names:
        return [names.index(output)]
    cols = [i for i, n in enumerate(names) if n.startswith(output + "[")]
    if not cols:
        raise ValueError(f"no output {output!r} (nor {output}[i]) among the CSV columns")
    return cols


def harmonic_phasor(t, y, omega):
    """The complex amplitude ``a − i b`` at ``omega`` [rad/s] of each column
    of ``y``: the least-squares fit of ``a cos Ωt + b sin Ωt + c``."""
    basis = np.column_stack([np.cos(omega * t), np.sin(omega * t), np.ones_like(t)])
    coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
    return coef[0] - 1j * coef[1]


def harmonic_amplitude(t, y, omega):
    """Amplitude at ``omega`` [rad/s] of the columns ``y`` (least-squares
    ``a cos + b sin + c`` per column), combined as the root sum of squares."""
    return float(np.sqrt(np.sum(np.abs(harmonic_phasor(t, y, omega)) ** 2)))


def spectrum(t, y):
    """(frequencies [Hz], amplitude) of the columns ``y``: Hann-windowed FFT,
    mean removed, a sine of amplitude A reading A, components combined as
    the root sum of squares."""
    dt = t[1] - t[0]
    w = np.hanning(len(t))
    y = (y - y.mean(axis=0)) * w[:, None]
    amp = 2.0 * np.abs(np.fft.rfft(y, axis=0)) / w.sum()
    return np.fft.rfftfreq(len(t), dt), np.sqrt(np.sum(amp**2, axis=1))


def structural_modes(exe, model):
    """Frequencies [Hz] of the flexible modes of ``model`` (``gyroflex
    modes``: gimbals locked, wheels at constant speed), those whose dominant
    coordinate is modal (``.eta[``), sorted."""
    with tempfile.TemporaryDirectory() as d:
        out = pathlib.Path(d) / "modes.json"
        done = subprocess.run([str(exe), "modes", str(model), "-o", str(out)], capture_output=True, text=True)
        if done.returncode != 0:
            raise RuntimeError(f"gyroflex modes {model} failed: {done.stderr.strip()}")
        modes = json.loads(out.read_text())["modes"]
    flex = [m["frequency_hz"] for m in modes if any(".eta[" in c["coordinate"] for c in m["dominant"][:1])]
    return sorted(flex)


def response(exe, text, args, omega, work, solver=(), stats=None):
    """One run at wheel speed ``omega``: (t, response columns) after the
    settling time, from the imbalanced variant of ``text``; ``stats`` as
    for :func:`simulate`."""
    imb = {"model": args.imbalance, "U_s": args.U_s, "U_d": args.U_d, "wheel_mass": args.wheel_mass}
    model = pathlib.Path(work) / "variant.toml"
    model.write_text(variant(text, args.device, float(omega), imb, not args.keep_initial, args.damping,
                             formulation=args.formulation))
    names, data = simulate(exe, model, pathlib.Path(work) / "out.csv", args.t_end, args.dt_out, solver, stats)
    t = data[:, names.index("time")]
    keep = t >= args.settle - 1e-12
    return t[keep], data[keep][:, columns(names, args.output)]


def sweep(args, exe):
    """The sweep: per speed its 1x amplitude, spectrum peak and structural modes."""
    text = pathlib.Path(args.model).read_text()
    rows = []
    with tempfile.TemporaryDirectory() as work:
        for omega in args.speeds:
            t, y = response(exe, text, args, omega, work)
            f, a = spectrum(t, y)
            balanced = pathlib.Path(work) / "balanced.toml"
            balanced.write_text(variant(text, args.device, float(omega), None, True, args.damping,
                                        formulation=args.formulation))
            k = int(np.argmax(a[1:])) + 1
            rows.append(
                {
                    "Omega_rad_s": float(omega),
                    "wheel_hz": float(omega) / (2 * math.pi),
                    "amplitude_1x": harmonic_amplitude(t, y, omega),
                    "peak_hz": float(f[k]),
                    "peak_amplitude": float(a[k]),
                    "modes_hz": structural_modes(exe, balanced),
                    "freq_hz": f,
                    "spectrum": a,
                }
            )
            if not args.quiet:
                print(f"Omega {omega:9.4f} rad/s: 1x amplitude {rows[-1]['amplitude_1x']:.4e}", file=sys.stderr)
    return rows


def resonance(rows):
    """The sweep's largest 1x amplitude and the flexible mode nearest its
    wheel frequency: (row, mode frequency [Hz], relative distance)."""
    best = max(rows, key=lambda r: r["amplitude_1x"])
    modes = best["modes_hz"]
    near = min(modes, key=lambda m: abs(m - best["wheel_hz"])) if modes else float("nan")
    return best, near, abs(best["wheel_hz"] - near) / near


def write_table(rows, path):
    """The 1x amplitude against wheel speed, as CSV or JSON by extension."""
    path = pathlib.Path(path)
    keys = ["Omega_rad_s", "wheel_hz", "amplitude_1x", "peak_hz", "peak_amplitude"]
    if path.suffix == ".json":
        out = [{k: r[k] for k in keys} | {"modes_hz": r["modes_hz"]} for r in rows]
        path.write_text(json.dumps(out, indent=2) + "\n")
        return
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(keys)
        for r in rows:
            w.writerow([repr(r[k]) for k in keys])


def plot(rows, path, args):
    """Campbell plot (the spectra as a waterfall against wheel speed, the 1x
    rotor line and the structural modes) over the 1x amplitude curve."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    wheel = np.array([r["wheel_hz"] for r in rows])
    fmax = args.fmax or 1.3 * wheel.max()
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(7.5, 8), sharex=True, gridspec_kw={"height_ratios": [3, 1.4]})
    f0 = rows[0]["freq_hz"]
    sel = f0 <= fmax
    z = np.array([r["spectrum"][: len(f0)][sel] for r in rows]).T
    floor = z.max() * 1e-5
    if len(wheel) > 1:
        mesh = ax.pcolormesh(wheel, f0[sel], np.log10(np.maximum(z, floor)), shading="nearest", cmap="viridis", rasterized=True)
        fig.colorbar(mesh, ax=ax, label=f"log10 amplitude of {args.output}")
    # Each mode as a line through the speeds that found as many modes as
    # the first (a mode lost at some speed breaks no line's order).
    same = [r for r in rows if len(r["modes_hz"]) == len(rows[0]["modes_hz"])]
    modes = np.array([r["modes_hz"] for r in same])
    at = np.array([r["wheel_hz"] for r in same])
    for k in range(modes.shape[1] if modes.size else 0):
        if modes[:, k].max() <= fmax:
            ax.plot(at, modes[:, k], "w--", lw=0.8)
    ax.plot(wheel, wheel, "r-", lw=1.2, label="1x rotor line f = Omega / 2 pi")
    ax.plot([], [], "w--", lw=0.8, label="flexible modes (gyroflex modes)")
    ax.set_ylim(0, fmax)
    ax.set_ylabel("response frequency [Hz]")
    ax.set_title(f"{pathlib.Path(args.model).name}: {args.device} imbalance ({args.imbalance})\n"
                 f"U_s = {args.U_s:g} kg m, U_d = {args.U_d:g} kg m2, modal damping {args.damping:g}", fontsize=10)
    ax.legend(loc="upper left", fontsize=8, facecolor="0.3", labelcolor="w")
    ax2.semilogy(wheel, [r["amplitude_1x"] for r in rows], "k.-")
    for m in rows[0]["modes_hz"]:
        if m <= wheel.max():
            ax2.axvline(m, color="0.6", ls="--", lw=0.8)
    ax2.set_xlabel("wheel speed [Hz] (Omega / 2 pi)")
    ax2.set_ylabel(f"1x amplitude of {args.output}")
    ax2.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


STUDY_SOLVERS = [
    ("rk4", "step", v) for v in ("4e-3", "2e-3", "1e-3", "5e-4", "2.5e-4", "1e-4")
] + [(m, "rtol", v) for m in ("dopri5", "dop853") for v in ("1e-4", "1e-6", "1e-8", "1e-10", "1e-12")]


def study(args, exe):
    """The 1x response at one wheel speed per solver setting, against DOP853
    at rtol = atol = 1e-13: rows of method, setting (RK4 ``step``, or
    ``rtol`` with atol = rtol / 100), 1x amplitude, its relative error, and
    the relative error of the 1x phasors (amplitude and phase, all
    components: ``|P − P_ref| / |P_ref|``), and the run's cost: derivative
    evaluations, accepted and rejected steps, evaluations per simulated
    second (load-independent) and CPU seconds (``gyroflex simulate
    --stats``; the CPU time depends on the machine's load)."""
    text = pathlib.Path(args.model).read_text()
    omega = float(args.speeds[0])
    rows = []
    with tempfile.TemporaryDirectory() as work:
        ref_t, ref_y = response(exe, text, args, omega, work, ("--method", "dop853", "--rtol", "1e-13", "--atol", "1e-13"))
        ref_p = harmonic_phasor(ref_t, ref_y, omega)
        ref = float(np.linalg.norm(ref_p))
        for method, what, value in STUDY_SOLVERS:
            if what == "step":
                solver = ("--method", method, "--step", value)
            else:
                atol = f"{float(value) * 1e-2:g}"
                solver = ("--method", method, "--rtol", value, "--atol", atol)
            cost = {}
            t, y = response(exe, text, args, omega, work, solver, cost)
            p = harmonic_phasor(t, y, omega)
            a = float(np.linalg.norm(p))
            rows.append(
                {
                    "method": method,
                    what: float(value),
                    "amplitude_1x": a,
                    "relative_error": abs(a - ref) / ref,
                    "phasor_error": float(np.linalg.norm(p - ref_p)) / ref,
                    "derivative_evaluations": cost["derivative_evaluations"],
                    "steps": cost["steps"],
                    "rejected_steps": cost["rejected_steps"],
                    "evaluations_per_simulated_s": cost["evaluations_per_simulated_s"],
                    "cpu_s": cost["cpu_s"],
                }
            )
            if not args.quiet:
                r = rows[-1]
                print(f"{method:7s} {what} {value:>7s}: 1x amplitude {a:.6e}, error {r['relative_error']:.2e}, "
                      f"phasor error {r['phasor_error']:.2e}, {r['derivative_evaluations']} evaluations, "
                      f"CPU {r['cpu_s']:.3f} s", file=sys.stderr)
    return {"Omega_rad_s": omega, "output": args.output, "reference_amplitude_1x": ref, "rows": rows}


def parser():
    p = argparse.ArgumentParser(prog="python -m gyroflex.jitter", description=__doc__.split("\n\n")[0])
    p.add_argument("model", help="model file (TOML)")
    p.add_argument("--device", required=True, help="the [[vscmg]] given the imbalance")
    p.add_argument("--U_s", type=float, default=1e-4, help="static imbalance [kg m] (default 1e-4)")
    p.add_argument("--U_d", type=float, default=0.0, help="dynamic imbalance [kg m2] (default 0)")
    p.add_argument("--wheel-mass", dest="wheel_mass", type=float, help="wheel mass [kg] (default half the device mass)")
    p.add_argument("--imbalance", choices=["simple", "fully_coupled"], default="simple", help="imbalance model (default simple)")
    p.add_argument("--formulation", choices=["global", "recursive", "auto"],
                   help="[solver] formulation of the variant (default: the model's)")
    p.add_argument("--speeds", required=True, help="wheel speeds START:STOP:N [rad/s], or one speed for --study")
    p.add_argument("--rpm", action="store_true", help="--speeds in rpm")
    p.add_argument("--output", help="response: an output or its components, e.g. array_left.tip.disp (default: the first body's omega)")
    p.add_argument("--t-end", dest="t_end", type=float, default=60.0, help="simulated time per speed [s] (default 60)")
    p.add_argument("--settle", type=float, default=30.0, help="start of the analysed window [s] (default 30)")
    p.add_argument("--dt-out", dest="dt_out", type=float,
                   help="sampling interval [s] (default 0.02; with --study 0.004, which every RK4 step of the study divides)")
    p.add_argument("--damping", type=float, default=0.02, help="modal damping ratio of every flexible body (default 0.02)")
    p.add_argument("--keep-initial", action="store_true", help="keep the model's initial rates and modal state")
    p.add_argument("--fmax", type=float, help="highest frequency drawn [Hz]")
    p.add_argument("-o", "--plot", action="append", default=[], help="Campbell/waterfall plot (.svg, .png); repeat for several")
    p.add_argument("--table", help="1x amplitude against wheel speed (.csv or .json); with --study, the study (.json)")
    p.add_argument("--study", action="store_true", help="solver study at the first speed of --speeds")
    p.add_argument("--executable", help="the gyroflex executable (default: $GYROFLEX_BIN, PATH, ...)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    return p


def main(argv=None):
    args = parser().parse_args(argv)
    if ":" not in args.speeds:
        args.speeds = f"{args.speeds}:{args.speeds}:1"
    args.speeds = parse_speeds(args.speeds, args.rpm)
    text = pathlib.Path(args.model).read_text()
    if args.output is None:
        args.output = tomllib.loads(text)["body"][0]["name"] + ".omega"
    if args.wheel_mass is None:
        args.wheel_mass = 0.5 * device_mass(text, args.device)
    exe = pathlib.Path(args.executable) if args.executable else find_executable()
    if args.dt_out is None:
        args.dt_out = 0.004 if args.study else 0.02
    if args.study:
        result = study(args, exe)
        if args.table:
            pathlib.Path(args.table).write_text(json.dumps(result, indent=2) + "\n")
        return 0
    rows = sweep(args, exe)
    best, mode, dist = resonance(rows)
    print(
        f"largest 1x response {best['amplitude_1x']:.4e} at wheel speed {best['wheel_hz']:.4f} Hz; "
        f"nearest flexible mode {mode:.4f} Hz ({100 * dist:.1f} %)"
    )
    if args.table:
        write_table(rows, args.table)
    for path in args.plot:
        plot(rows, path, args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
