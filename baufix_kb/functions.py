"""The functions ``knowledge_bases/baufix.yaml`` names (as ``baufix.<function>``).

The search's functions live in :mod:`baufix_kb.parsing`, the analysis job's hooks (reader,
clusters, labelings, rank, report) in :mod:`baufix_kb.detect`; this module only lists them,
so neither of those imports the other's registry.
"""
from __future__ import annotations

from . import detect, parsing, reportdata
from .parsing import MISC_KINDS, NUT_KINDS, child, features, objects_of  # noqa: F401 (re-exported)

FUNCTIONS = {
    "mating_features": parsing.mating_features,
    "features_free": parsing.features_free,
    "bolt_carries": parsing.bolt_carries,
    "thread_direction": parsing.thread_direction,
    "assembly_judgment": parsing.assembly_judgment,
    "next_object": parsing.next_object,
    "anchor_start": parsing.anchor_start,
    "roles": parsing.roles,
    "read_scene": detect.read_scene,
    "cluster_datasets": detect.cluster_datasets,
    "alternative_labelings": detect.alternative_labelings,
    "rank_result": detect.rank_result,
    "write_report": detect.write_report,
    "is_input": detect.is_input,
    "report_data": reportdata.report_data,
}
