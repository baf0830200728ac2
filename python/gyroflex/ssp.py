"""Simulating a package of `gyroflex ssp` with fmpy's SSP master, with the
parameter values it carries (docs/control.md, "The controller as an FMU
and an SSP package").

fmpy's `read_ssd` reads each component's ParameterBinding, but its
`simulate_ssp` applies only the `parameter_set` it is given and takes
neither the stop time nor a step from the package: `simulate` hands it
the package's own values and its DefaultExperiment's stop time.
"""

import zipfile
from xml.etree import ElementTree

SSD = "{http://ssp-standard.org/SSP1/SystemStructureDescription}"


def package_parameters(ssp):
    """The parameter values the package carries (each component's inline
    ParameterSet) as {"<component>.<variable>": value}."""
    from fmpy.ssp.ssd import read_ssd

    values = {}
    for c in read_ssd(str(ssp)).system.elements:
        for binding in c.parameterBindings:
            for ps in binding.parameterValues:
                values.update({f"{c.name}.{p.name}": float(p.value) for p in ps.parameters})
    return values


def stop_time_of(ssp):
    """The DefaultExperiment's stop time (fmpy's read_ssd drops it)."""
    with zipfile.ZipFile(ssp) as z:
        root = ElementTree.fromstring(z.read("SystemStructure.ssd"))
    experiment = root.find(f"{SSD}DefaultExperiment")
    return float(experiment.get("stopTime"))


def simulate(ssp, step_size, stop_time=None, parameters=None):
    """fmpy's `simulate_ssp` of the package at `step_size` up to
    `stop_time` (default: the package's), with the package's parameter
    values updated by `parameters` ({"<component>.<variable>": value}).
    Each result row holds the values after the step from its "time"."""
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet

    values = package_parameters(ssp)
    values.update(parameters or {})
    ps = ParameterSet()
    ps.parameters = []
    for name, value in values.items():
        p = Parameter()
        p.name, p.value = name, value
        ps.parameters.append(p)
    stop = stop_time_of(ssp) if stop_time is None else stop_time
    return simulate_ssp(str(ssp), stop_time=stop, step_size=step_size, parameter_set=ps)
