"""Running a campaign: the missing runs submitted to Dask (or run here, one
after another), each result written as it arrives."""

import contextlib
import sys
import uuid

from .plan import Campaign
from .progress import Progress
from .store import Store
from .worker import execute_run


def _infrastructure_failure(run_id, params, error, metrics):
    return {
        "run_id": run_id,
        "status": "failed",
        "error": f"not run: {error}",
        "params": params,
        "metrics": {m.name: float("nan") for m in metrics},
        "trajectory": None,
        "seconds": float("nan"),
        "worker": "",
    }


@contextlib.contextmanager
def dask_client(scheduler=None, workers=None):
    """A client of the scheduler at `scheduler`, or of a LocalCluster of
    `workers` single-threaded worker processes (default: one per core)."""
    from distributed import Client, LocalCluster

    if scheduler:
        with Client(scheduler) as client:
            yield client
        return
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
        with Client(cluster) as client:
            yield client


def run_campaign(spec, out_dir, client=None, serial=False, on_result=None, stream=sys.stderr):
    """Runs every run of `spec` not yet in `out_dir`; returns the summary
    table (every run, sorted by run_id). `client`: a distributed Client
    (None with serial=True runs here). `on_result(result, progress)` is
    called after each result is written."""
    store = Store(out_dir)
    campaign = Campaign(spec, work_dir=store.root / "build")
    metric_names = [m.name for m in spec.metrics]
    store.open(campaign.identity(), campaign.fmu_path, campaign.parameter_names, metric_names)
    done = store.done()
    todo = [i for i in range(spec.runs) if i not in done]
    print(
        f"campaign: {len(done & set(range(spec.runs)))} of {spec.runs} runs already in {store.root}, {len(todo)} to run",
        file=stream,
        flush=True,
    )
    progress = Progress(spec.runs, spec.runs - len(todo), stream=stream)

    def record(result):
        store.write(result, campaign.parameter_names, metric_names)
        progress.update(result)
        if on_result is not None:
            on_result(result, progress)

    if serial or client is None:
        for i in todo:
            record(execute_run(campaign.plan_for(i), campaign.fmu_bytes, i, campaign.params(i)))
    else:
        _run_on_dask(client, campaign, todo, record)
    return store.write_summary()


def _run_on_dask(client, campaign, todo, record):
    from distributed import as_completed

    token = uuid.uuid4().hex[:8]  # task keys unique to this invocation
    fmu = client.scatter(campaign.fmu_bytes, broadcast=True, hash=False)
    plans = {}
    futures = {}
    for i in todo:
        plan = campaign.plan_for(i)
        if id(plan) not in plans:
            plans[id(plan)] = client.scatter(plan, broadcast=True, hash=False)
        params = campaign.params(i)
        f = client.submit(execute_run, plans[id(plan)], fmu, i, params, key=f"gyroflex-run-{token}-{i}", pure=False)
        futures[f] = (i, params)
    for f in as_completed(futures):
        i, params = futures.pop(f)
        try:
            result = f.result()
        except Exception as e:  # noqa: BLE001 - e.g. KilledWorker: recorded, not lost
            result = _infrastructure_failure(i, params, f"{type(e).__name__}: {e}", campaign.spec.metrics)
        record(result)
        f.release()
