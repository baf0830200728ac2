"""Monte-Carlo campaigns of a gyroflex FMU on Dask.

    from gyroflex import campaign
    spec = campaign.load("campaigns/bus_slew_dispersion.toml")
    with campaign.dask_client(workers=2) as client:
        table = campaign.run_campaign(spec, "out/slew", client=client)
    campaign.write_report("out/slew")

See docs/campaigns.md; `gyroflex-campaign run|report` is the command line.
"""

from .dispersions import is_physical, random_rotation, rng_for, sample_run
from .plan import Campaign
from .report import write_report
from .runner import dask_client, run_campaign
from .spec import Spec, SpecError, load, parse
from .store import CampaignMismatch, Store

__all__ = [
    "Campaign",
    "CampaignMismatch",
    "Spec",
    "SpecError",
    "Store",
    "dask_client",
    "is_physical",
    "load",
    "parse",
    "random_rotation",
    "rng_for",
    "run_campaign",
    "sample_run",
    "write_report",
]
