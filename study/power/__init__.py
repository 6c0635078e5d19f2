"""Power planning: many simulated studies of a protocol, analysed as its analysis plan says.

Simulated data are for planning, not evidence. `run_power` runs a sweep over N and effect
scales (resumable, locally or on Dask), `write_outputs` writes power.csv, the curves and the
report; `fastpath` and `replicates` hold the reused objective part and the per-replicate
questionnaire sampling.
"""

from study.power.executors import EXECUTORS, DaskExecutor, ExecutorError, LocalExecutor
from study.power.fastpath import Profile, ProfileTable, profile_orders, simulate_profile
from study.power.replicates import QuestionnaireModel, ReplicateSampler, replicate_seed
from study.power.report import format_table, recommend, write_outputs
from study.power.sweep import PowerResult, PowerSettings, analyse_chunk, run_power

__all__ = [
    "EXECUTORS",
    "DaskExecutor",
    "ExecutorError",
    "LocalExecutor",
    "PowerResult",
    "PowerSettings",
    "Profile",
    "ProfileTable",
    "QuestionnaireModel",
    "ReplicateSampler",
    "analyse_chunk",
    "format_table",
    "profile_orders",
    "recommend",
    "replicate_seed",
    "run_power",
    "simulate_profile",
    "write_outputs",
]
