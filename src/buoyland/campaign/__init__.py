"""Monte-Carlo campaigns (chapter 8): sampling, chunked runs, storage, statistics."""

from .core import CRITERIA, CampaignSpec, campaign_statistics, run_campaign, sample_conditions

__all__ = ["CRITERIA", "CampaignSpec", "campaign_statistics", "run_campaign", "sample_conditions"]
