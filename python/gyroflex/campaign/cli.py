"""`gyroflex-campaign run SPEC.toml -o OUT_DIR [--scheduler ADDRESS | --workers N | --serial] [--runs N]`
and `gyroflex-campaign report OUT_DIR`."""

import argparse
import sys

from .report import write_report
from .runner import dask_client, run_campaign
from .spec import SpecError, load
from .store import CampaignMismatch


def _parser():
    p = argparse.ArgumentParser(prog="gyroflex-campaign", description="Monte-Carlo campaigns of a gyroflex FMU on Dask")
    sub = p.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run the campaign's missing runs (an interrupted campaign resumes)")
    run.add_argument("spec", help="campaign spec (TOML)")
    run.add_argument("-o", "--out", required=True, help="campaign folder (created, or resumed)")
    where = run.add_mutually_exclusive_group()
    where.add_argument("--scheduler", help="address of a running Dask scheduler (tcp://host:8786)")
    where.add_argument("--workers", type=int, help="worker processes of a local cluster (default: one per core)")
    where.add_argument("--serial", action="store_true", help="run here, one run after another, without Dask")
    run.add_argument("--runs", type=int, help="number of runs (overrides campaign.runs)")
    rep = sub.add_parser("report", help="summary statistics and plots of a campaign folder")
    rep.add_argument("out", help="campaign folder")
    return p


def main(argv=None):
    args = _parser().parse_args(argv)
    try:
        if args.command == "report":
            path = write_report(args.out)
            print(f"wrote {path}")
            return 0
        spec = load(args.spec, runs=args.runs)
        if args.serial:
            table = run_campaign(spec, args.out, serial=True)
        else:
            with dask_client(args.scheduler, args.workers) as client:
                table = run_campaign(spec, args.out, client=client)
        failed = sum(s != "ok" for s in table.column("status").to_pylist())
        print(f"campaign: {table.num_rows} runs in {args.out}/results.parquet, {failed} failed")
        return 0
    except (SpecError, CampaignMismatch, FileNotFoundError, RuntimeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
