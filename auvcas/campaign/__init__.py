"""Monte Carlo campaigns: the spec, the draws, chunks, engines, per-run metrics and the report."""

from __future__ import annotations

from auvcas.campaign.chunks import (
    ChunkInput,
    SharedInput,
)
from auvcas.campaign.draws import (
    AMPLITUDE_RANGE,
    DELTA_FREQ_RANGE,
    DRAW_NAMES,
    DRAWN_FIELDS,
    X0_BOX,
    CampaignDraws,
    DrawLaw,
    draw_campaign,
    drawn_scenario,
    run_seeds,
)
from auvcas.campaign.engines import (
    CONNECT_TIMEOUT_S,
    ChunkStore,
    run_dask,
    run_threads,
)
from auvcas.campaign.metrics import (
    RUN_METRICS,
    finish,
    result_metrics,
    segments,
)
from auvcas.campaign.montecarlo import (
    CHUNK_SIZE,
    CONTROLLERS,
    CampaignInterrupted,
    CampaignPlan,
    CampaignResult,
    CampaignSpec,
    ChunkOutput,
    base_scenario,
    campaign_digest,
    connect,
    plan_campaign,
    run_campaign,
    run_chunk,
    stop_on_signals,
)
from auvcas.campaign.report import (
    HISTOGRAM_METRICS,
    Replay,
    load_replay,
    replay,
    write_campaign,
)
from auvcas.core._deprecate import deprecated_getattr

__all__ = [
    "CHUNK_SIZE",
    "CONTROLLERS",
    "CampaignInterrupted",
    "CampaignPlan",
    "CampaignResult",
    "CampaignSpec",
    "ChunkOutput",
    "base_scenario",
    "campaign_digest",
    "connect",
    "plan_campaign",
    "run_campaign",
    "run_chunk",
    "stop_on_signals",
    "AMPLITUDE_RANGE",
    "DELTA_FREQ_RANGE",
    "DRAWN_FIELDS",
    "DRAW_NAMES",
    "X0_BOX",
    "CampaignDraws",
    "DrawLaw",
    "run_seeds",
    "draw_campaign",
    "drawn_scenario",
    "ChunkInput",
    "SharedInput",
    "CONNECT_TIMEOUT_S",
    "ChunkStore",
    "run_dask",
    "run_threads",
    "RUN_METRICS",
    "finish",
    "result_metrics",
    "segments",
    "HISTOGRAM_METRICS",
    "Replay",
    "load_replay",
    "replay",
    "write_campaign",
]

#: Renamed for one word per concept; the old names warn for one release.
__getattr__ = deprecated_getattr(
    __name__,
    {
        "SAMPLED_FIELDS": ("auvcas.campaign.draws", "DRAWN_FIELDS"),
        "SAMPLE_NAMES": ("auvcas.campaign.draws", "DRAW_NAMES"),
        "CampaignSamples": ("auvcas.campaign.draws", "CampaignDraws"),
        "SamplingLaw": ("auvcas.campaign.draws", "DrawLaw"),
        "sample_campaign": ("auvcas.campaign.draws", "draw_campaign"),
        "sampled_scenario": ("auvcas.campaign.draws", "drawn_scenario"),
    },
)
