"""Builds the steering-law controller FMU (a PythonFMU co-simulation slave,
`slave.py`) for a plant FMU (docs/control.md):

    python -m gyroflex.controller_fmu build --plant bus_4vscmg_servo.fmu -o steering_law.fmu

The law is not copied: the FMU bundles `examples/python/steering_law.py`
(or `--law FILE`), the file the campaigns upload to their workers.
"""

import argparse
import inspect
import json
import pathlib
import shutil
import sys
import tempfile
import zipfile

# The source tree's copy of the law (python/gyroflex/controller_fmu/ -> root).
TREE_LAW = pathlib.Path(__file__).resolve().parents[3] / "examples" / "python" / "steering_law.py"
SLAVE = pathlib.Path(__file__).resolve().with_name("slave.py")
# The module names inside the FMU (resources/): distinct from the example's
# `steering_law`, so that a host process that imported that one (the
# campaigns, the tests) does not hand it to the FMU in place of its copy.
LAW_MODULE = "gyroflex_steering_law"
SLAVE_MODULE = "gyroflex_steering_law_slave"


def _load_law(path):
    import importlib.util

    spec = importlib.util.spec_from_file_location("steering_law", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _plant_starts(plant_fmu):
    from fmpy import read_model_description

    try:
        md = read_model_description(str(plant_fmu))
    except zipfile.BadZipFile as e:
        raise ValueError(f"the plant FMU {plant_fmu} is not an FMU (zip archive): {e}") from e
    return {v.name: v for v in md.modelVariables}


def controller_config(plant_fmu, law, body="bus", devices=None):
    """The slave's `controller_config.json`: the interface of the law for
    `body` and `devices`, the plant's input start values (the commands
    before the controller starts) and the values of the plant parameters
    `Controller.reset` reads (found by recording its reads, so the list
    lives in the law only). Unknown names raise ValueError naming the
    variable and the plant FMU."""
    devices = tuple(devices or law.DEVICES)
    plant = _plant_starts(plant_fmu)
    probe = law.make_controller(devices=devices, body=body)

    def start_of(name, causality):
        v = plant.get(name)
        if v is None or v.causality != causality:
            raise ValueError(f"the controller needs the {causality} {name!r}, which the plant FMU {plant_fmu} does not have")
        return float(v.start)

    for name in probe.outputs:
        if name not in plant or plant[name].causality != "output":
            raise ValueError(f"the controller reads the output {name!r}, which the plant FMU {plant_fmu} does not have")
    plant_inputs = {name: start_of(name, "input") for name in probe.inputs}
    parameters = {}

    def record(names):
        values = []
        for name in names:
            if name in probe.outputs:
                values.append(1.0)  # an input of the controller, read at its start
            else:
                parameters[name] = start_of(name, "parameter")
                values.append(parameters[name])
        return values

    probe.reset(record)
    defaults = {
        k: p.default
        for k, p in inspect.signature(law.make_controller).parameters.items()
        if k not in ("target", "devices", "body")
    }
    defaults["axis"] = [float(a) for a in defaults["axis"]]
    return {
        "body": body,
        "devices": list(devices),
        "plant_inputs": plant_inputs,
        "plant_parameters": parameters,
        "tunables": defaults,
    }


def build(plant_fmu, output, law_path=None):
    """Writes the controller FMU for `plant_fmu` at `output`; returns it."""
    from pythonfmu.builder import FmuBuilder

    law_path = pathlib.Path(law_path or TREE_LAW)
    if not law_path.is_file():
        raise FileNotFoundError(f"the steering law {law_path} is missing (give --law examples/python/steering_law.py)")
    config = controller_config(plant_fmu, _load_law(law_path))
    output = pathlib.Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="gyroflex-controller-") as tmp:
        tmp = pathlib.Path(tmp)
        law = tmp / f"{LAW_MODULE}.py"
        shutil.copy2(law_path, law)
        (tmp / "controller_config.json").write_text(json.dumps(config, indent=1))
        script = tmp / f"{SLAVE_MODULE}.py"
        shutil.copy2(SLAVE, script)
        loaded = set(sys.modules)
        sys.path.insert(0, str(tmp))
        try:
            built = FmuBuilder.build_FMU(
                script,
                dest=tmp / "out",
                project_files=[law, tmp / "controller_config.json"],
                canHandleVariableCommunicationStepSize="true",
            )
        finally:
            sys.path.remove(str(tmp))
            for name in (LAW_MODULE, SLAVE_MODULE):
                if name not in loaded:
                    sys.modules.pop(name, None)
        shutil.move(str(built), output)
    return output


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m gyroflex.controller_fmu", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    b = sub.add_parser("build", help="build the steering-law controller FMU for a plant FMU")
    b.add_argument("--plant", required=True, help="the plant FMU (gyroflex build models/bus_4vscmg_servo.toml)")
    b.add_argument("-o", "--output", default="steering_law.fmu", help="the FMU to write (default: steering_law.fmu)")
    b.add_argument("--law", help=f"the steering law module (default: {TREE_LAW})")
    a = p.parse_args(argv)
    try:
        out = build(a.plant, a.output, a.law)
    except (ValueError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    print(f"wrote {out}")
    return 0
