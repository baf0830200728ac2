"""The steering-law controller of examples/python/steering_law.py as a
PythonFMU co-simulation slave (docs/control.md, "The controller as an FMU
and an SSP package").

This file is the FMU's slave script: `gyroflex.controller_fmu.build`
bundles it (as `gyroflex_steering_law_slave.py`) with the law itself,
unchanged, as `gyroflex_steering_law.py`, and `controller_config.json` (the
interface and the plant's parameter values, read from the plant FMU at
build time) into `resources/`.

Variables (names as the plant's, so that an SSP connects them by name):
- inputs: the plant outputs `Controller.outputs` reads (`bus.quat[1]`, ...);
- outputs: the plant inputs `Controller.inputs` writes
  (`<dev>.gamma_dot_cmd`, `<dev>.Omega_cmd`), start values the plant's;
- parameters: the law's tunables (`axis[1..3]`, `angle_deg`, `omega_n`,
  `zeta`, `w_s0`, `mu`, `w_g`) and the plant parameters `Controller.reset`
  reads (`bus.inertia[i]`, `<dev>.I_Ws`, `<dev>.servo.wheel_bandwidth`, ...),
  start values the plant's.

Each `fmi2DoStep(t, h)` computes the commands from the inputs at `t`
(`Controller.step(t, y)`); a master connecting them to the plant applies
them over the plant's next step (the one-step delay of a co-simulation
connection). The controller starts (`Controller.reset`) at the first step
whose inputs carry a unit attitude quaternion: a master whose connections
carry 0 before the first exchange (fmpy's SSP master) gets the plant's
initial commands (the outputs' start values) until then.
"""

import json
import math
import pathlib

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

import gyroflex_steering_law as steering_law

CONFIG = "controller_config.json"

# The law's tunable parameters (make_controller's keywords) and their units.
TUNABLES = {
    "angle_deg": ("deg", "Slew angle from the identity attitude about axis"),
    "omega_n": ("rad/s", "Natural frequency of the attitude loop"),
    "zeta": ("1", "Damping ratio of the attitude loop"),
    "w_s0": ("1", "Wheels' steering weight far from a singularity (w_s0 exp(-mu delta))"),
    "mu": ("1", "Growth rate of the wheels' weight near a singularity"),
    "w_g": ("1", "Gimbals' steering weight"),
}

# |q| of a plant's attitude output is 1 to round-off; a connection that has
# carried nothing yet reads 0. Anything within 1e-3 of 1 is a real attitude.
UNIT_QUATERNION_TOLERANCE = 1e-3


class SteeringLawController(Fmi2Slave):
    author = "gyroflex"
    description = "Quaternion feedback with a singularity-robust VSCMG steering law (docs/control.md)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        config = json.loads((pathlib.Path(self.resources) / CONFIG).read_text())
        self.body = config["body"]
        self.devices = tuple(config["devices"])
        probe = steering_law.make_controller(devices=self.devices, body=self.body)
        self.input_names = list(probe.outputs)
        self.output_names = list(probe.inputs)
        self.values = {}
        for name in self.input_names:
            self._register(name, 0.0, Fmi2Causality.input, Fmi2Variability.continuous)
        for name in self.output_names:
            self._register(name, config["plant_inputs"][name], Fmi2Causality.output, Fmi2Variability.continuous)
        self.tunables = dict(config["tunables"])
        for i, a in enumerate(self.tunables.pop("axis"), start=1):
            self._register(f"axis[{i}]", a, Fmi2Causality.parameter, Fmi2Variability.fixed, "1", "Slew axis (body frame, normalised by the law)")
        for name, value in self.tunables.items():
            unit, text = TUNABLES[name]
            self._register(name, value, Fmi2Causality.parameter, Fmi2Variability.fixed, unit, text)
        self.plant_parameters = dict(config["plant_parameters"])
        for name, value in self.plant_parameters.items():
            self._register(name, value, Fmi2Causality.parameter, Fmi2Variability.fixed, None, f"The plant's {name} (read at the controller's start)")
        self.controller = None

    def _register(self, name, start, causality, variability, unit=None, description=None):
        self.values[name] = float(start)
        kwargs = {"description": description} if description else {}
        if causality != Fmi2Causality.output:
            kwargs["setter"] = lambda v, n=name: self.values.__setitem__(n, float(v))
        self.register_variable(
            Real(name, causality=causality, variability=variability, getter=lambda n=name: self.values[n], **kwargs),
            nested=False,
        )

    def _make_controller(self):
        axis = [self.values[f"axis[{i}]"] for i in range(1, 4)]
        params = {name: self.values[name] for name in TUNABLES}
        return steering_law.make_controller(axis=axis, devices=self.devices, body=self.body, **params)

    def _inputs_connected(self, y):
        q = y[:4]  # Controller.outputs starts with <body>.quat[1..4]
        return abs(math.sqrt(sum(v * v for v in q)) - 1.0) < UNIT_QUATERNION_TOLERANCE

    def do_step(self, current_time, step_size):
        y = [self.values[n] for n in self.input_names]
        if self.controller is None:
            if not self._inputs_connected(y):
                return True
            self.controller = self._make_controller()
            # Plant parameters from ours, the wheel speeds from the inputs.
            self.controller.reset(lambda names: [self.values[n] for n in names])
        u = self.controller.step(current_time, y)
        for name, value in zip(self.output_names, u):
            self.values[name] = float(value)
        return True
