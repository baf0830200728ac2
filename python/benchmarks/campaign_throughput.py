"""Campaign throughput and per-run overhead on this machine (a benchmark,
not a test: it prints a table).

    python python/benchmarks/campaign_throughput.py [--runs N] [--fmu bus_4vscmg.fmu]

The workload is the built-in example (models/bus_4vscmg.toml, 20 s, RK4 at
1 ms, 0.1 s communication step) with its bus inertia (+-5 %) and the four
wheel speeds (+-2 %) dispersed. Measured:

* the simulation alone: the communication loop on one reused instance
  (fmi2Reset between runs), in this process;
* the one-off cost per worker: extracting the FMU, reading its
  description, fmi2Instantiate;
* fmi2Reset;
* campaigns of N runs: serial (here), and on a LocalCluster of 1 and 2
  worker processes (cluster start-up excluded, scattering the FMU
  included); the overhead per run is wall time x workers / N minus the
  simulation alone (sampling, scheduling, result transfer, Parquet writes).
"""

import argparse
import os
import pathlib
import statistics
import sys
import tempfile
import time

from gyroflex import build_fmu, campaign
from gyroflex.campaign import worker

ROOT = pathlib.Path(__file__).resolve().parents[2]
SPEC = """
[campaign]
fmu = "{fmu}"
stop_time = 20.0
step = 0.1
runs = {runs}
seed = 1

[[dispersion]]
kind = "inertia"
body = "bus"
relative = 0.05

[[dispersion]]
parameter = "cmg1.Omega0"
distribution = "uniform"
relative = 0.02
[[dispersion]]
parameter = "cmg2.Omega0"
distribution = "uniform"
relative = 0.02
[[dispersion]]
parameter = "cmg3.Omega0"
distribution = "uniform"
relative = 0.02
[[dispersion]]
parameter = "cmg4.Omega0"
distribution = "uniform"
relative = 0.02

[[metric]]
name = "peak_rate"
expr = "norm(bus.omega[1], bus.omega[2], bus.omega[3])"
reduce = "max"
"""


def timed(f, *args):
    t = time.perf_counter()
    out = f(*args)
    return time.perf_counter() - t, out


def in_process(c, runs):
    """(setup s, reset s, simulation s per run) on one reused instance."""
    worker.clear_cache()
    setup, slot = timed(lambda: worker.FmuSlot(*worker._extracted_fmu(c.fmu_bytes, c.plan.fmu_sha256)))
    resets, sims = [], []
    for i in range(runs):
        if slot.runs:
            resets.append(timed(slot.slave.reset)[0])
        slot.runs += 1
        sims.append(timed(worker.simulate, slot, c.plan, c.params(i))[0])
    slot.close()
    worker.clear_cache()
    return setup, statistics.median(resets), statistics.median(sims)


def on_dask(spec, out, workers):
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
        with Client(cluster) as client:
            wall, _ = timed(campaign.run_campaign, spec, out, client, False, None, open(os.devnull, "w"))
    return wall


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--runs", type=int, default=40)
    p.add_argument("--fmu", help="the built-in example's FMU (default: packaged with gyroflex build)")
    args = p.parse_args()
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="gyroflex-bench-"))
    fmu = pathlib.Path(args.fmu) if args.fmu else build_fmu(None, tmp / "bus_4vscmg.fmu")
    (tmp / "spec.toml").write_text(SPEC.format(fmu=fmu.resolve(), runs=args.runs))
    spec = campaign.load(tmp / "spec.toml")
    c = campaign.Campaign(spec, work_dir=tmp)
    setup, reset, sim = in_process(c, min(args.runs, 20))
    rows = [("simulation alone (20 s run), median", f"{sim * 1e3:.1f} ms", f"{1 / sim:.2f} runs/s")]
    rows += [("extract + read description + instantiate (once per worker)", f"{setup * 1e3:.1f} ms", "")]
    rows += [("fmi2Reset (per run)", f"{reset * 1e6:.0f} us", "")]
    serial, _ = timed(campaign.run_campaign, spec, tmp / "serial", None, True, None, open(os.devnull, "w"))
    rows += [
        (
            f"serial campaign, {args.runs} runs",
            f"{serial:.2f} s",
            f"{args.runs / serial:.2f} runs/s, overhead {1e3 * (serial / args.runs - sim):.1f} ms/run",
        )
    ]
    for n in (1, 2):
        wall = on_dask(spec, tmp / f"dask{n}", n)
        rows += [
            (
                f"Dask LocalCluster, {n} worker(s), {args.runs} runs",
                f"{wall:.2f} s",
                f"{args.runs / wall:.2f} runs/s, overhead {1e3 * (wall * n / args.runs - sim):.1f} ms/run",
            )
        ]
    width = max(len(r[0]) for r in rows)
    print(f"{'what':<{width}}  {'time':>10}  rate / overhead")
    for what, t, rate in rows:
        print(f"{what:<{width}}  {t:>10}  {rate}")
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    print(
        f"(cores: {os.cpu_count()}; load average {load}: other processes share the cores; python {sys.version.split()[0]})"
    )


if __name__ == "__main__":
    main()
