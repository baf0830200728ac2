"""`gyroflex-campaign report OUT_DIR`: summary statistics of every metric,
a histogram of each, each metric against its most influential parameters
(largest |Spearman rank correlation|), the failures; `OUT_DIR/report.md`
with PNG plots in `OUT_DIR/report/`."""

import pathlib

import numpy as np
import pyarrow.parquet as pq

from .store import Store

TOP_PARAMETERS = 2
QUANTILES = (0.05, 0.5, 0.95)


def _ranks(x):
    order = np.argsort(x, kind="stable")
    r = np.empty(len(x))
    r[order] = np.arange(len(x))
    return r


def spearman(x, y):
    """Spearman's rank correlation (ties broken by order; NaN if constant)."""
    if len(x) < 3 or np.ptp(x) == 0 or np.ptp(y) == 0:
        return float("nan")
    return float(np.corrcoef(_ranks(x), _ranks(y))[0, 1])


def statistics(values):
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return None
    q = np.quantile(v, QUANTILES)
    return {
        "n": v.size,
        "mean": v.mean(),
        "std": v.std(ddof=1) if v.size > 1 else 0.0,
        "min": v.min(),
        "p5": q[0],
        "p50": q[1],
        "p95": q[2],
        "max": v.max(),
    }


def influences(columns, metric, params):
    """[(parameter, rho)] sorted by |rho|, largest first."""
    y = columns[metric]
    rhos = [(p, spearman(columns[p], y)) for p in params]
    rhos = [(p, r) for p, r in rhos if np.isfinite(r)]
    return sorted(rhos, key=lambda pr: -abs(pr[1]))


def _plots(columns, metric, ranked, folder, name):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    files = []
    y = columns[metric]
    fig, ax = plt.subplots(figsize=(5, 3.2))
    ax.hist(y[np.isfinite(y)], bins=min(50, max(10, int(np.sqrt(len(y))))), color="tab:blue")
    ax.set_xlabel(name)
    ax.set_ylabel("runs")
    fig.tight_layout()
    files.append(folder / f"hist_{name}.png")
    fig.savefig(files[-1], dpi=100)
    plt.close(fig)
    for p, rho in ranked[:TOP_PARAMETERS]:
        fig, ax = plt.subplots(figsize=(5, 3.2))
        ax.plot(columns[p], y, ".", ms=3)
        ax.set_xlabel(p[len("param.") :])
        ax.set_ylabel(name)
        ax.set_title(f"Spearman rho = {rho:+.2f}")
        fig.tight_layout()
        files.append(folder / f"scatter_{name}_{_safe(p)}.png")
        fig.savefig(files[-1], dpi=100)
        plt.close(fig)
    return files


def _safe(name):
    return "".join(c if c.isalnum() else "_" for c in name)


def write_report(out_dir):
    """Writes OUT_DIR/report.md (and its plots); returns its path."""
    store = Store(out_dir)
    path = store.root / "results.parquet"
    table = pq.read_table(path) if path.exists() else store.results()
    if table is None:
        raise RuntimeError(f"{out_dir}: no runs yet")
    cols = table.to_pydict()
    ok = np.array([s == "ok" for s in cols["status"]])
    columns = {k: np.asarray(v, dtype=float)[ok] for k, v in cols.items() if k.startswith(("param.", "metric."))}
    params = [k for k in columns if k.startswith("param.") and np.ptp(columns[k]) > 0] if ok.any() else []
    metrics = [k for k in columns if k.startswith("metric.")]
    folder = store.root / "report"
    folder.mkdir(exist_ok=True)
    lines = [
        f"# Campaign report: {store.root.name}",
        "",
        f"{table.num_rows} runs, {int(ok.sum())} ok, {int((~ok).sum())} failed.",
        "",
    ]
    lines += ["| metric | n | mean | std | min | p5 | median | p95 | max |", "|---|---|---|---|---|---|---|---|---|"]
    for m in metrics:
        s = statistics(columns[m])
        if s is None:
            lines.append(f"| {m[7:]} | 0 | | | | | | | |")
        else:
            lines.append(
                f"| {m[7:]} | {s['n']} | "
                + " | ".join(f"{s[k]:.6g}" for k in ("mean", "std", "min", "p5", "p50", "p95", "max"))
                + " |"
            )
    for m in metrics:
        if not np.isfinite(columns[m]).any():
            continue
        ranked = influences(columns, m, params)
        lines += ["", f"## {m[7:]}", ""]
        if ranked:
            lines.append(
                "Most influential parameters (Spearman rank correlation): "
                + ", ".join(f"`{p[6:]}` {r:+.2f}" for p, r in ranked[:5])
                + "."
            )
            lines.append("")
        for f in _plots(columns, m, ranked, folder, m[7:]):
            lines.append(f"![{f.stem}](report/{f.name})")
    if (~ok).any():
        lines += ["", "## Failed runs", "", "| run | error |", "|---|---|"]
        failed = [(r, e) for r, e, s in zip(cols["run_id"], cols["error"], cols["status"]) if s != "ok"]
        for r, e in failed[:50]:
            lines.append(f"| {r} | {e.replace('|', '/')[:300]} |")
        if len(failed) > 50:
            lines.append(f"| … | {len(failed) - 50} more |")
    out = store.root / "report.md"
    out.write_text("\n".join(lines) + "\n")
    return pathlib.Path(out)
