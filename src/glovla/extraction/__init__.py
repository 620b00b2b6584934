"""Sphere-conditioned demonstration extraction (paper Sec. III-B, Eqs. 2-6).

:mod:`glovla.extraction.rules` holds the clip rules as pure numpy functions over one demo's arrays.
"""

from glovla.extraction.rules import ClipIndices, ExtractionConfig, distances, extract_clip_indices

__all__ = ["ClipIndices", "ExtractionConfig", "distances", "extract_clip_indices"]
