"""One run on a worker: the FMU extracted once per worker process and one
`FMU2Slave` per worker thread, instantiated once and `fmi2Reset` between
runs; a failed run comes back as a result with its error, never as an
exception.
"""

import ctypes
import dataclasses
import hashlib
import os
import shutil
import sys
import tempfile
import threading
import time

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

from .metrics import MetricSet, import_callable

_extracted = {}  # sha256 -> (folder, model description), one per process
_extract_lock = threading.Lock()
_local = threading.local()  # .slots: sha256 -> FmuSlot, one per thread


@dataclasses.dataclass
class RunPlan:
    """What every run shares (sent to the workers once)."""

    fmu_sha256: str
    start_time: float
    stop_time: float
    step: float
    steps: int
    fixed: dict
    csv_names: list
    csv_values: np.ndarray  # (steps, len(csv_names)): the input held over step k
    controller: str
    controller_params: dict
    python_path: list
    metrics: list
    keep_variables: list


def sha256(data):
    return hashlib.sha256(data).hexdigest()


def _extracted_fmu(fmu_bytes, digest):
    with _extract_lock:
        if digest not in _extracted:
            folder = tempfile.mkdtemp(prefix="gyroflex-campaign-")
            archive = os.path.join(folder, "model.fmu")
            with open(archive, "wb") as f:
                f.write(fmu_bytes)
            unzipped = extract(archive, os.path.join(folder, "unzipped"))
            _extracted[digest] = (unzipped, read_model_description(archive))
        return _extracted[digest]


class FmuSlot:
    """A reusable FMU instance with its variable lookup and logged messages."""

    def __init__(self, unzipped, md):
        self.md = md
        self.vr = {v.name: v.valueReference for v in md.modelVariables if v.type == "Real"}
        self.outputs = [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
        self.output_vrs = [self.vr[n] for n in self.outputs]
        self.messages = []
        self.runs = 0
        self.controllers = {}
        self._callbacks = self._make_callbacks()
        self.slave = FMU2Slave(
            guid=md.guid,
            unzipDirectory=unzipped,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="campaign",
        )
        self.slave.instantiate(callbacks=self._callbacks)

    def _make_callbacks(self):
        from fmpy.logging import addLoggerProxy

        def logger(env, name, status, category, message):
            if len(self.messages) < 20:
                self.messages.append(message.decode("utf-8", "replace"))

        libc = ctypes.CDLL(None)
        libc.calloc.restype = ctypes.c_void_p
        libc.free.argtypes = [ctypes.c_void_p]
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(libc.calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(libc.free)
        addLoggerProxy(ctypes.byref(cb))
        return cb

    def prepare(self):
        """Back to the start values (fmi2Reset) for the next run."""
        if self.runs:
            self.slave.reset()
        self.runs += 1
        self.messages.clear()

    def read(self, names):
        return list(self.slave.getReal([self.vr[n] for n in names]))

    def close(self):
        try:
            self.slave.freeInstance()
        except Exception:  # noqa: BLE001 - a broken instance is being discarded
            pass


def _slot(plan, fmu_bytes):
    slots = getattr(_local, "slots", None)
    if slots is None:
        slots = _local.slots = {}
    if plan.fmu_sha256 not in slots:
        slots[plan.fmu_sha256] = FmuSlot(*_extracted_fmu(fmu_bytes, plan.fmu_sha256))
    return slots[plan.fmu_sha256]


def _discard_slot(plan):
    slot = getattr(_local, "slots", {}).pop(plan.fmu_sha256, None)
    if slot is not None:
        slot.close()


def _controller(slot, plan):
    if plan.controller is None:
        return None
    key = (plan.controller, repr(sorted(plan.controller_params.items())))
    if key not in slot.controllers:
        slot.controllers[key] = import_callable(plan.controller)(**plan.controller_params)
    return slot.controllers[key]


def _worker_name():
    distributed = sys.modules.get("distributed")  # a Dask worker has imported it
    if distributed is not None:
        try:
            return str(distributed.get_worker().name)
        except ValueError:
            pass
    return f"serial-{os.getpid()}"


def simulate(slot, plan, params):
    """The communication loop of the controller protocol; returns the
    recorded outputs, one row per communication point (steps + 1)."""
    s = slot.slave
    s.setupExperiment(startTime=plan.start_time, stopTime=plan.stop_time)
    s.enterInitializationMode()
    values = dict(plan.fixed, **params)
    if values:
        s.setReal([slot.vr[n] for n in values], list(values.values()))
    s.exitInitializationMode()
    ctrl = _controller(slot, plan)
    if ctrl is not None:
        ctrl.reset(slot.read)
        ctrl_out = [slot.vr[n] for n in ctrl.outputs]
        ctrl_in = [slot.vr[n] for n in ctrl.inputs]
    csv_vrs = [slot.vr[n] for n in plan.csv_names]
    y = np.empty((plan.steps + 1, len(slot.output_vrs)))
    for k in range(plan.steps):
        t = plan.start_time + k * plan.step
        y[k] = s.getReal(slot.output_vrs)
        if not np.isfinite(y[k]).all():
            bad = [n for n, v in zip(slot.outputs, y[k]) if not np.isfinite(v)]
            raise FloatingPointError(f"diverged: {bad[0]} is {y[k][slot.outputs.index(bad[0])]} at t = {t}")
        if csv_vrs:
            s.setReal(csv_vrs, list(plan.csv_values[k]))
        if ctrl is not None:
            s.setReal(ctrl_in, [float(u) for u in ctrl.step(t, list(s.getReal(ctrl_out)))])
        s.doStep(currentCommunicationPoint=t, communicationStepSize=plan.step)
    y[plan.steps] = s.getReal(slot.output_vrs)
    if not np.isfinite(y[plan.steps]).all():
        raise FloatingPointError(f"diverged: a non-finite output at t = {plan.stop_time}")
    s.terminate()
    return y


def execute_run(plan, fmu_bytes, run_id, params):
    """Run `run_id` with `params` ({FMU name: value}); returns a result dict
    (status "ok" or "failed" with its error)."""
    started = time.perf_counter()
    result = {"run_id": run_id, "params": params, "metrics": {}, "trajectory": None, "error": ""}
    for p in plan.python_path:
        if p not in sys.path:
            sys.path.insert(0, p)
    slot = None
    try:
        slot = _slot(plan, fmu_bytes)
        slot.prepare()
        y = simulate(slot, plan, params)
        traj = dict(zip(slot.outputs, y.T))
        traj["time"] = plan.start_time + plan.step * np.arange(plan.steps + 1)
        result["metrics"], errors = MetricSet(plan.metrics, set(traj)).evaluate(traj)
        if errors:
            result["error"] = "; ".join(f"metric {k}: {v}" for k, v in errors.items())
        if plan.keep_variables:
            result["trajectory"] = {n: traj[n] for n in ["time"] + plan.keep_variables}
        result["status"] = "failed" if errors else "ok"
    except Exception as e:  # noqa: BLE001 - every failure is recorded with its run
        messages = " | ".join(slot.messages) if slot is not None else ""
        result["status"] = "failed"
        result["error"] = f"{type(e).__name__}: {e}" + (f" [FMU: {messages}]" if messages else "")
        result["metrics"] = {m.name: float("nan") for m in plan.metrics}
        _discard_slot(plan)  # a fresh instance for the next run, whatever state this one is in
    result["seconds"] = time.perf_counter() - started
    result["worker"] = _worker_name()
    return result


def clear_cache():
    """Frees this thread's instances and this process's extracted FMUs."""
    for slot in getattr(_local, "slots", {}).values():
        slot.close()
    _local.slots = {}
    with _extract_lock:
        for folder, _ in _extracted.values():
            shutil.rmtree(os.path.dirname(folder), ignore_errors=True)
        _extracted.clear()
