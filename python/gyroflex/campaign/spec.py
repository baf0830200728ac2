"""The campaign specification (a TOML file), parsed and checked.

    [campaign]
    fmu = "bus.fmu"            # or model = "bus.toml" (packaged with `gyroflex build`)
    stop_time = 20.0           # s
    step = 0.1                 # communication step, s
    runs = 1000
    seed = 2026
    python_path = ["../examples/python"]   # where controller and metric modules live

    [parameters]               # fixed values for every run
    "solver.step" = 0.002

    [[dispersion]]             # see gyroflex.campaign.dispersions
    parameter = "bus.mass"
    distribution = "normal"
    sigma = 5.0

    [inputs]
    csv = "inputs.csv"         # time column + input columns, held over each step
    controller = "steering_law:make_controller"
    [inputs.controller_params]
    gain = 1.0

    [[metric]]
    name = "peak_rate"
    expr = "norm(bus.omega[1], bus.omega[2], bus.omega[3])"
    reduce = "max"             # final, max, min, mean, rms, maxabs
    [[metric]]
    name = "settling_time"
    function = "steering_law:settling_time"   # traj -> float
    params = { threshold = 0.01 }
    [[metric]]
    name = "final_pointing_error"
    function = "steering_law:pointing_error"  # traj -> array, reduced
    reduce = "final"

    [trajectories]
    variables = ["bus.omega[1]"]
    runs = 10                  # keep the trajectories of runs 0..9 ("all": every run)

Paths are relative to the spec file's folder.
"""

import dataclasses
import hashlib
import json
import pathlib

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

from .dispersions import parse_dispersion
from .metrics import REDUCTIONS

CAMPAIGN_KEYS = {"fmu", "model", "stop_time", "step", "runs", "seed", "start_time", "python_path"}
TOP_KEYS = {"campaign", "parameters", "dispersion", "inputs", "metric", "trajectories"}


class SpecError(ValueError):
    """A campaign specification that cannot be run; the message names the field."""


@dataclasses.dataclass(frozen=True)
class Metric:
    name: str
    expr: str = None
    reduce: str = None
    function: str = None
    params: dict = dataclasses.field(default_factory=dict)


@dataclasses.dataclass
class Spec:
    path: pathlib.Path
    fmu: pathlib.Path
    model: pathlib.Path
    start_time: float
    stop_time: float
    step: float
    runs: int
    seed: int
    python_path: list
    parameters: dict
    dispersions: list
    input_csv: pathlib.Path
    controller: str
    controller_params: dict
    metrics: list
    keep_variables: list
    keep_runs: object  # int (runs 0..n-1) or "all"
    raw: dict

    def identity(self):
        """A hash of everything that decides run i's result except the
        number of runs: a campaign may be resumed or extended under it."""
        raw = json.loads(json.dumps(self.raw, default=str))
        raw.get("campaign", {}).pop("runs", None)
        return hashlib.sha256(json.dumps(raw, sort_keys=True).encode()).hexdigest()

    def keeps_trajectory(self, run_id):
        if not self.keep_variables:
            return False
        return self.keep_runs == "all" or run_id < self.keep_runs


def _require(table, key, kind, where):
    if key not in table:
        raise SpecError(f"{where}.{key}: required")
    value = table[key]
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if not isinstance(value, kind) or isinstance(value, bool):
        raise SpecError(f"{where}.{key}: expected {kind.__name__}, found {value!r}")
    return value


def _unknown(table, allowed, where):
    extra = sorted(set(table) - set(allowed))
    if extra:
        raise SpecError(f"{where}: unknown field {extra[0]!r} (allowed: {', '.join(sorted(allowed))})")


def _metric(table, k):
    where = f"metric[{k}]"
    _unknown(table, {"name", "expr", "output", "reduce", "function", "params"}, where)
    name = _require(table, "name", str, where)
    expr = table.get("expr", table.get("output"))
    function = table.get("function")
    if (expr is None) == (function is None):
        raise SpecError(f"{where}: give exactly one of expr (or output) and function")
    reduce = table.get("reduce")
    if (expr is not None or reduce is not None) and reduce not in REDUCTIONS:
        raise SpecError(f"{where}.reduce: expected one of {', '.join(REDUCTIONS)}, found {reduce!r}")
    return Metric(name=name, expr=expr, reduce=reduce, function=function, params=dict(table.get("params", {})))


def _trajectories(table):
    _unknown(table, {"variables", "runs"}, "trajectories")
    variables = list(table.get("variables", []))
    runs = table.get("runs", "all" if variables else 0)
    if runs != "all" and not (isinstance(runs, int) and runs >= 0):
        raise SpecError(f'trajectories.runs: expected a count or "all", found {runs!r}')
    return variables, runs


def parse(raw, path, runs=None):
    """The `Spec` of a parsed TOML table `raw` read from `path`."""
    path = pathlib.Path(path).resolve()
    base = path.parent
    _unknown(raw, TOP_KEYS, "spec")
    c = raw.get("campaign")
    if not isinstance(c, dict):
        raise SpecError("campaign: required table")
    _unknown(c, CAMPAIGN_KEYS, "campaign")
    if ("fmu" in c) == ("model" in c):
        raise SpecError("campaign: give exactly one of fmu and model")
    stop, step = _require(c, "stop_time", float, "campaign"), _require(c, "step", float, "campaign")
    start = float(c.get("start_time", 0.0))
    if not (step > 0 and stop > start):
        raise SpecError(f"campaign: need step > 0 and stop_time > start_time, found {step}, {stop}, {start}")
    n = runs if runs is not None else _require(c, "runs", int, "campaign")
    if n < 1:
        raise SpecError(f"campaign.runs: expected at least 1, found {n}")
    inputs = raw.get("inputs", {})
    _unknown(inputs, {"csv", "controller", "controller_params"}, "inputs")
    keep_variables, keep_runs = _trajectories(raw.get("trajectories", {}))
    metrics = [_metric(m, k) for k, m in enumerate(raw.get("metric", []))]
    names = [m.name for m in metrics]
    if len(set(names)) != len(names):
        raise SpecError("metric: two metrics share a name")
    params = raw.get("parameters", {})
    for name, value in params.items():
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            raise SpecError(f"parameters.{name}: expected a number, found {value!r}")
    return Spec(
        path=path,
        fmu=(base / c["fmu"]).resolve() if "fmu" in c else None,
        model=(base / c["model"]).resolve() if "model" in c else None,
        start_time=start,
        stop_time=stop,
        step=step,
        runs=n,
        seed=int(c.get("seed", 0)),
        python_path=[str((base / p).resolve()) for p in c.get("python_path", [])],
        parameters={k: float(v) for k, v in params.items()},
        dispersions=[parse_dispersion(d, f"dispersion[{k}]") for k, d in enumerate(raw.get("dispersion", []))],
        input_csv=(base / inputs["csv"]).resolve() if "csv" in inputs else None,
        controller=inputs.get("controller"),
        controller_params=dict(inputs.get("controller_params", {})),
        metrics=metrics,
        keep_variables=keep_variables,
        keep_runs=keep_runs,
        raw=raw,
    )


def load(path, runs=None):
    """Reads and parses the campaign spec at `path` (`runs` overrides campaign.runs)."""
    path = pathlib.Path(path)
    try:
        raw = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise SpecError(f"{path}: {e}") from e
    try:
        return parse(raw, path, runs)
    except SpecError as e:
        raise SpecError(f"{path}: {e}") from e
