"""Vision for the baufix domain: synthetic scenes with ground truth, and the recognition
of elementary objects as labeled image regions (thesis 3.2, 3.3, 6.2).

Public API
----------
render_scene(plans, seed, size=(640, 480), difficulty="easy", loose=None) -> (image, truth)
segment_image(image) -> regions
truth_to_regions(truth) -> regions
layout_assembly(spec) -> placed parts;  spec_from_plan(plan) -> AssemblySpec
read_image(path) -> BGR image
score(regions, truth) -> recognition scores; cluster_measures(regions, truth=None) -> 6.2 factors

Formats: ``docs/formats.md`` (truth.json, regions.json); part proportions:
``docs/baufix-parts.md``.
"""
from .evaluate import cluster_measures, match, score
from .imageio import read_image, write_image
from .layout import AssemblySpec, ChainLink, LayoutError, PartSpec, layout_assembly
from .plan_adapter import spec_from_file, spec_from_plan, spec_from_text
from .render import DIFFICULTIES, parse_loose, render_scene
from .segmenter import segment_image
from .truth import truth_to_regions

__all__ = ["render_scene", "segment_image", "truth_to_regions", "layout_assembly",
           "spec_from_plan", "spec_from_text", "spec_from_file", "AssemblySpec", "PartSpec",
           "ChainLink", "LayoutError", "read_image", "write_image", "score", "match",
           "parse_loose", "DIFFICULTIES", "cluster_measures"]
