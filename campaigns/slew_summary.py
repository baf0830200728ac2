"""The slew campaign's distributions for the README and docs/campaigns.md:
a Markdown table of every metric (with its two most influential parameters)
and campaign_slew.svg in the folder named (settling time, peak gimbal rate).

    python campaigns/slew_summary.py out/slew out   (docs/campaign_slew.svg is that figure)
"""

import sys, pathlib
import numpy as np
import pyarrow.parquet as pq
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from gyroflex.campaign.report import influences, statistics

out, docs = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
d = pq.read_table(out / "results.parquet").to_pydict()
ok = np.array([s == "ok" for s in d["status"]])
cols = {k: np.asarray(v, float)[ok] for k, v in d.items() if k.startswith(("param.", "metric."))}
params = [k for k in cols if k.startswith("param.") and np.ptp(cols[k]) > 0]
units = {
    "settling_time": "s",
    "peak_gimbal_rate": "rad/s",
    "final_pointing_error": "rad",
    "peak_body_rate": "rad/s",
    "peak_gimbal1_torque": "N m",
}
lines = [
    f"{len(ok)} runs, {ok.sum()} ok, {(~ok).sum()} failed; wall time per run (worker) median {np.median(np.asarray(d['seconds'])[ok]):.2f} s.",
    "",
    "| metric | unit | mean | std | min | 5 % | median | 95 % | max | most influential (Spearman ρ) |",
    "|---|---|---|---|---|---|---|---|---|---|",
]
for m, u in units.items():
    s = statistics(cols[f"metric.{m}"])
    top = influences(cols, f"metric.{m}", params)[:2]
    lines.append(
        f"| {m} | {u} | "
        + " | ".join(f"{s[k]:.4g}" for k in ("mean", "std", "min", "p5", "p50", "p95", "max"))
        + " | "
        + ", ".join(f"`{p[6:]}` {r:+.2f}" for p, r in top)
        + " |"
    )
print("\n".join(lines))
fig, axes = plt.subplots(1, 2, figsize=(9, 3.2))
st = cols["metric.settling_time"]
# the settling time is a communication point: one bin per 0.02 s step
edges = np.arange(np.floor(st.min() / 0.02) - 0.5, np.ceil(st.max() / 0.02) + 1.5) * 0.02
axes[0].hist(st, bins=edges, color="tab:blue")
axes[0].set_xlabel("settling time to 1e-3 rad [s] (0.02 s steps)")
axes[1].hist(1e3 * cols["metric.peak_gimbal_rate"], bins=40, color="tab:blue")
axes[1].set_xlabel("peak gimbal rate [mrad/s]")
for ax in axes:
    ax.set_ylabel("runs")
fig.suptitle(f"bus slew, {ok.sum()} dispersed runs (campaigns/bus_slew_dispersion.toml)", fontsize=10)
fig.tight_layout()
fig.savefig(docs / "campaign_slew.svg")
