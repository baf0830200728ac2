"""Metrics per run: a reduction of an expression over the recorded outputs,
or an importable function of the trajectory.

An expression is numpy arithmetic over FMU variable names as they are
written (`bus.omega[1]`), with `sqrt abs sin cos tan arcsin arccos arctan
arctan2 exp log minimum maximum degrees radians pi`, `norm(a, b, ...)` (the
Euclidean norm of its arguments) and `where`. The reduction turns the time
series into one number: `final`, `max`, `min`, `mean`, `rms`, `maxabs`.

A function metric is `"module:function"`, called as `function(traj, **params)`
with `traj` a dict of numpy arrays keyed by FMU variable name plus `"time"`;
it returns a number, or a time series that the metric's `reduce` reduces.
"""

import importlib
import re

import numpy as np

NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(?:\.[A-Za-z_][A-Za-z0-9_]*)*(?:\[\d+\])?")


def _norm(*xs):
    return np.sqrt(sum(np.asarray(x, dtype=float) ** 2 for x in xs))


FUNCTIONS = {
    name: getattr(np, name)
    for name in (
        "sqrt abs sin cos tan arcsin arccos arctan arctan2 exp log minimum maximum degrees radians where"
    ).split()
}
FUNCTIONS.update(norm=_norm, pi=np.pi)


def _rms(x):
    return np.sqrt(np.mean(np.square(x)))


REDUCTIONS = {
    "final": lambda x: x[-1],
    "max": np.max,
    "min": np.min,
    "mean": np.mean,
    "rms": _rms,
    "maxabs": lambda x: np.max(np.abs(x)),
}


class Expression:
    """A compiled metric expression over FMU variable names."""

    def __init__(self, text, known):
        self.text = text
        self.variables = []
        pieces, last = [], 0
        for m in NAME.finditer(text):
            word = m.group(0)
            if word in FUNCTIONS:
                continue
            if word not in known:
                raise ValueError(f"expression {text!r}: {word!r} is neither a variable of the FMU nor a function")
            if word not in self.variables:
                self.variables.append(word)
            pieces += [text[last : m.start()], f"_v[{self.variables.index(word)}]"]
            last = m.end()
        pieces.append(text[last:])
        self.code = compile("".join(pieces), f"<metric {text}>", "eval")

    def __call__(self, traj):
        scope = dict(FUNCTIONS, _v=[np.asarray(traj[v], dtype=float) for v in self.variables])
        return np.asarray(eval(self.code, {"__builtins__": {}}, scope), dtype=float)


def import_callable(ref):
    """`module:attribute` imported (the module must be on sys.path)."""
    module, _, attr = ref.partition(":")
    if not module or not attr:
        raise ValueError(f"{ref!r}: expected module:callable")
    return getattr(importlib.import_module(module), attr)


class MetricSet:
    """The spec's metrics, ready to evaluate on one trajectory."""

    def __init__(self, metrics, known):
        self.metrics = metrics
        self.expressions = {m.name: Expression(m.expr, known) for m in metrics if m.expr is not None}

    def evaluate(self, traj):
        """{name: float} for every metric; a metric that raises is NaN and its
        error is returned in the second dict."""
        values, errors = {}, {}
        for m in self.metrics:
            try:
                if m.expr is not None:
                    series = np.broadcast_to(self.expressions[m.name](traj), np.shape(traj["time"]))
                    values[m.name] = float(REDUCTIONS[m.reduce](series))
                else:
                    value = import_callable(m.function)(traj, **m.params)
                    values[m.name] = float(REDUCTIONS[m.reduce](np.asarray(value)) if m.reduce else value)
            except Exception as e:  # noqa: BLE001 - a metric's failure is recorded with the run
                values[m.name] = float("nan")
                errors[m.name] = f"{type(e).__name__}: {e}"
        return values, errors
