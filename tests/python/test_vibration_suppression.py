"""Issue #5 item 5: the vibration-suppression example (scripts/
vibration_suppression.py) designs an LQR from `gyroflex linearize` and runs
it against the FMU in fmpy; the closed loop must damp the structure's
modes faster than the open loop.

Environment as for test_fmu_fmpy.py (GYROFLEX_BIN, GYROFLEX_FMU_DIR).
"""

import importlib.util
import os
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[2]


def load_script():
    spec = importlib.util.spec_from_file_location(
        "vibration_suppression", ROOT / "scripts" / "vibration_suppression.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_lqr_damps_the_space_structure_faster_than_the_open_loop():
    vs = load_script()
    args = ["--t-end", "20"]
    fmu_dir = os.environ.get("GYROFLEX_FMU_DIR")
    if fmu_dir:
        args += ["--fmu", str(pathlib.Path(fmu_dir) / "space_structure_control.fmu")]
    s = vs.main(args + ["--json", os.devnull])
    # Stable sampled closed loop (conserved momenta are outside the design model).
    assert s["closed_loop_spectral_radius"] < 1.0
    # Every structural mode above 0.5 Hz at least ten times better damped
    # than the least damped one of the open loop (0.4 % there).
    d = s["min_damping_above_0.5Hz"]
    assert d["open"] < 0.01
    assert d["closed"] > 10 * d["open"], d
    # In the co-simulation: settled to 2 % within the run, the open loop not,
    # and at the end below 2 % of the peak against more than 10 % open.
    st = s["settling_time_2pct_s"]
    assert st["closed"] is not None and st["closed"] < 20.0, st
    assert st["open"] is None, st
    f = s["final_over_peak"]
    assert f["closed"] < 0.02 and f["open"] > 0.1, f
