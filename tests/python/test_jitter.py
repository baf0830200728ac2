"""Issue #18 item 5: the jitter analysis (python -m gyroflex.jitter,
docs/jitter.md). A small wheel-speed sweep of models/bus_4vscmg_flex_arrays.toml
with cmg1 imbalanced (simple model) must have its largest 1x response where
the wheel speed is within a few % of a flexible mode, and fall off on both
sides; the solver study must see RK4 converge. The binary is $GYROFLEX_BIN (default target/release/gyroflex).
"""

import json
import math
import os
import pathlib

import numpy as np
import pytest

from gyroflex import jitter

ROOT = pathlib.Path(__file__).resolve().parents[2]
MODEL = ROOT / "models" / "bus_4vscmg_flex_arrays.toml"


@pytest.fixture(scope="module")
def exe():
    return pathlib.Path(os.environ.get("GYROFLEX_BIN", ROOT / "target" / "release" / "gyroflex"))


def test_variant_adds_the_imbalance_to_the_device_only():
    text = MODEL.read_text()
    imb = {"model": "simple", "U_s": 1e-3, "U_d": 2e-5, "wheel_mass": 4.0}
    v = jitter.tomllib.loads(jitter.variant(text, "cmg1", 12.5, imb, True, 0.02, formulation="global"))
    own = jitter.tomllib.loads(text)["solver"]
    assert v["solver"]["formulation"] == "global" and v["solver"]["method"] == own["method"]
    d = {x["name"]: x for x in v["vscmg"]}
    assert d["cmg1"]["Omega0"] == 12.5
    assert d["cmg1"]["imbalance"] == {"model": "simple", "U_s": 1e-3, "U_d": 2e-5}
    assert d["cmg1"]["wheel_mass"] == 4.0
    assert all("imbalance" not in d[n] for n in ("cmg2", "cmg3", "cmg4"))
    assert d["cmg2"]["Omega0"] == 600.0
    # Gimbals locked and wheels at constant speed, as gyroflex modes has them.
    assert all(d[n]["kind"] == "momentum_wheel" for n in d)
    bodies = {b["name"]: b for b in v["body"]}
    assert bodies["bus"]["joint"]["u0"] == [0.0] * 6
    for arr in ("array_left", "array_right"):
        assert bodies[arr]["flex"]["damping_ratio"] == [0.02]
        assert "eta0" not in bodies[arr]["flex"] and "eta_dot0" not in bodies[arr]["flex"]
    with pytest.raises(ValueError, match="no \\[\\[vscmg\\]\\] named 'cmgX'"):
        jitter.variant(text, "cmgX", 1.0)


def test_harmonic_amplitude_and_spectrum_read_a_sine_amplitude():
    # Sampled 0.01 s over 20 s: a 2.5 Hz sine of amplitude 3e-4 in one
    # component and 4e-4 in another (RSS 5e-4) plus a 0.7 Hz one. The
    # least-squares 1x fit is exact for the 2.5 Hz part up to its
    # correlation with the other over 14 periods (< 1e-3 relative); the Hann
    # FFT reads the peak on a bin within 1 %.
    t = np.arange(0, 20, 0.01)
    w = 2 * math.pi * 2.5
    y = np.column_stack([3e-4 * np.sin(w * t + 0.3) + 1e-4 * np.sin(4.4 * t), 4e-4 * np.cos(w * t)])
    assert abs(jitter.harmonic_amplitude(t, y, w) / 5e-4 - 1) < 1e-3
    f, a = jitter.spectrum(t, y)
    k = np.argmax(a)
    assert abs(f[k] - 2.5) < 1e-9
    assert abs(a[k] / 5e-4 - 1) < 1e-2


def test_sweep_peaks_where_the_wheel_speed_crosses_a_flexible_mode(exe, tmp_path):
    """Nine speeds 17.6 ... 21.6 rad/s (2.80 ... 3.44 Hz, steps of 2.5 %)
    across the 3.16 Hz flexible mode of the arrays, whose neighbours (2.02,
    3.54 Hz) lie outside; the response is the left array's tip displacement
    (elastic, so the bus's rigid response does not mask it). Modal damping
    2 % (half-power width 4 %), 30 s per speed, analysed after 15 s (6
    decay times of the start-up transient at 3.16 Hz). The largest 1x
    amplitude must be inside the sweep, within 3 % of a flexible mode from
    `gyroflex modes`, and at least 3x the amplitude at both ends (a flat,
    monotonic or misplaced response fails)."""
    table = tmp_path / "sweep.json"
    plot = tmp_path / "sweep.svg"
    args = [str(MODEL), "--device", "cmg1", "--U_s", "1e-3", "--speeds", "17.6:21.6:9",
            "--output", "array_left.tip.disp", "--t-end", "30", "--settle", "15",
            "--damping", "0.02", "--executable", str(exe), "--table", str(table), "-o", str(plot), "-q"]
    assert jitter.main(args) == 0
    rows = json.loads(table.read_text())
    amp = [r["amplitude_1x"] for r in rows]
    k = int(np.argmax(amp))
    best = rows[k]
    near = min(best["modes_hz"], key=lambda m: abs(m - best["wheel_hz"]))
    assert 0 < k < len(rows) - 1, amp
    assert abs(best["wheel_hz"] - near) / near < 0.03, (best["wheel_hz"], near)
    assert max(amp) > 3 * amp[0] and max(amp) > 3 * amp[-1], amp
    assert plot.read_text().lstrip().startswith("<?xml")


def test_study_measures_solver_errors_against_dop853(exe, tmp_path, monkeypatch):
    """The step study on a short run: the converged reference and every
    setting give an amplitude; RK4's error falls as its step shrinks (4th
    order: 1e-3 s -> 2.5e-4 s at least 100x), measured at 3000 rpm."""
    monkeypatch.setattr(jitter, "STUDY_SOLVERS", [("rk4", "step", "1e-3"), ("rk4", "step", "2.5e-4"), ("dop853", "rtol", "1e-10")])
    out = tmp_path / "study.json"
    args = [str(MODEL), "--device", "cmg1", "--U_s", "1e-4", "--U_d", "1e-5", "--speeds", "314.16",
            "--t-end", "1.0", "--settle", "0.5", "--dt-out", "0.001", "--damping", "0.02",
            "--executable", str(exe), "--study", "--table", str(out), "-q"]
    assert jitter.main(args) == 0
    s = json.loads(out.read_text())
    assert s["reference_amplitude_1x"] > 0
    e = {(r["method"], r.get("step", r.get("rtol"))): r["relative_error"] for r in s["rows"]}
    assert e[("rk4", 2.5e-4)] * 100 < e[("rk4", 1e-3)], e
    # The cost of each run (gyroflex simulate --stats): RK4 takes
    # t_end / step steps of 4 evaluations, none rejected; DOP853 at least
    # 12 evaluations per attempted step; the rate is the count over 1 s.
    c = {(r["method"], r.get("step", r.get("rtol"))): r for r in s["rows"]}
    for step, n in ((1e-3, 1000), (2.5e-4, 4000)):
        r = c[("rk4", step)]
        assert (r["steps"], r["rejected_steps"], r["derivative_evaluations"]) == (n, 0, 4 * n), r
        assert r["evaluations_per_simulated_s"] == 4 * n and r["cpu_s"] > 0, r
    r = c[("dop853", 1e-10)]
    assert r["derivative_evaluations"] >= 12 * (r["steps"] + r["rejected_steps"]) > 0, r


@pytest.mark.parametrize("formulation", ["global", "recursive"])
def test_fully_coupled_and_simple_jitter_agree_at_3000_rpm(exe, tmp_path, formulation):
    """At 3000 rpm, far above the arrays' modes, the carrier barely moves,
    and the fully coupled wheel's reaction is the simple model's load
    (contract: equal at constant speed with the carrier at rest): their 1x
    bus-rate phasors must agree to 1e-4 (measured 1.25e-7; a
    sign or phase error of either model's load would differ by O(1)). In
    both formulations (cmg1 sits on the rigid bus)."""
    text = MODEL.read_text()
    phasors = {}
    for model in ("simple", "fully_coupled"):
        args = jitter.parser().parse_args(
            [str(MODEL), "--device", "cmg1", "--speeds", "314.16", "--U_s", "1e-4", "--U_d", "1e-5",
             "--imbalance", model, "--formulation", formulation, "--output", "bus.omega",
             "--t-end", "1", "--settle", "0.5", "--dt-out", "0.002"])
        args.wheel_mass = 4.0
        work = tmp_path / model
        work.mkdir()
        t, y = jitter.response(exe, text, args, 314.16, work)
        phasors[model] = jitter.harmonic_phasor(t, y, 314.16)
    p, q = phasors["simple"], phasors["fully_coupled"]
    assert np.linalg.norm(p) > 1e-5
    print("phasor difference", np.linalg.norm(p - q) / np.linalg.norm(p))
    assert np.linalg.norm(p - q) / np.linalg.norm(p) < 1e-4, (p, q)
