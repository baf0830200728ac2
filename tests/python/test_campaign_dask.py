"""gyroflex.campaign on a Dask LocalCluster: two worker processes give
bit-identical results to a serial run, and a worker killed in the middle of
a campaign loses no run and duplicates none."""

import os
import signal

import numpy as np
import pyarrow.dataset as ds
import pytest
from distributed import Client, LocalCluster
from gyroflex import campaign
from test_campaign import bus_fmu, columns, quiet, serial_reference  # noqa: F401 - fixtures


def local_client():
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")
    return cluster, Client(cluster)


def trajectories(out):
    t = (
        ds.dataset(out / "trajectories", partitioning="hive")
        .to_table()
        .sort_by([("run_id", "ascending"), ("time", "ascending")])
    )
    return t.to_pydict()


def test_two_workers_give_bit_identical_results_to_a_serial_run(serial_reference, tmp_path):
    spec, ref_out, reference = serial_reference
    cluster, client = local_client()
    with cluster, client:
        table = campaign.run_campaign(spec, tmp_path / "out", client=client, stream=quiet())
    d = table.to_pydict()
    assert len(set(d["worker"])) == 2, "both workers must have done runs"
    assert columns(table) == columns(reference)  # exact equality: floats compared bit for bit
    assert trajectories(tmp_path / "out") == trajectories(ref_out)


def test_a_worker_killed_mid_campaign_leaves_every_run_exactly_once(serial_reference, tmp_path):
    spec, _, reference = serial_reference
    cluster, client = local_client()
    killed = {}

    def kill_one_worker(result, progress):
        if killed:
            return
        pids = client.run(os.getpid)  # {worker address: pid}
        _, pid = min(pids.items())
        os.kill(pid, signal.SIGKILL)
        killed.update(pid=pid, done=progress.done)

    with cluster, client:
        table = campaign.run_campaign(spec, tmp_path / "out", client=client, on_result=kill_one_worker, stream=quiet())
    assert killed and killed["done"] < spec.runs, "the kill must happen while runs remain"
    with pytest.raises(ProcessLookupError):
        os.kill(killed["pid"], 0)  # that worker process is gone
    d = table.to_pydict()
    assert d["run_id"] == list(range(spec.runs))  # every run, once, in order
    assert len(list((tmp_path / "out" / "runs").glob("run-*.parquet"))) == spec.runs
    assert set(d["status"]) == {"ok"}, d["error"]
    assert columns(table) == columns(reference)
    t = trajectories(tmp_path / "out")
    assert sorted(set(t["run_id"])) == [0, 1, 2] and len(t["time"]) == 3 * 201
    assert np.all(np.diff(np.array(t["time"]).reshape(3, 201), axis=1) > 0)  # no run's rows twice
