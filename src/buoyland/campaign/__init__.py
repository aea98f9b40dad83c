"""Monte-Carlo campaigns (chapter 8): sampling, chunked runs, storage, statistics, report."""

from .core import CRITERIA, campaign_statistics, run_campaign, sample_conditions
from .definition import SEA_STATES, CampaignSpec, Distribution, load_campaign

__all__ = [
    "CRITERIA",
    "CampaignSpec",
    "Distribution",
    "SEA_STATES",
    "campaign_statistics",
    "load_campaign",
    "run_campaign",
    "sample_conditions",
]
