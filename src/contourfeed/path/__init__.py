"""Exact path geometry: segments (line, helical arc, blend), the Path, and corner handling.

Build a path from an interpreted program with :func:`build_path`, smooth its corners with
:func:`smooth_corners` (G64 P) after merging collinear lines (G64 Q), and find the joins the
solver must treat as corners with :func:`classify_joins`.
"""

from contourfeed.path.blend import Blend
from contourfeed.path.build import build_path, segment_from_motion
from contourfeed.path.corners import (
    DEFAULT_BLEND_TOLERANCE,
    Join,
    classify_joins,
    corner_joins,
    merge_collinear,
    smooth_corners,
    tolerance_from_program,
)
from contourfeed.path.path import Path, SkippedBlock
from contourfeed.path.segments import Control, HelicalArc, Line, Segment, SegmentInfo

__all__ = [
    "DEFAULT_BLEND_TOLERANCE",
    "Blend",
    "Control",
    "HelicalArc",
    "Join",
    "Line",
    "Path",
    "Segment",
    "SegmentInfo",
    "SkippedBlock",
    "build_path",
    "classify_joins",
    "corner_joins",
    "merge_collinear",
    "segment_from_motion",
    "smooth_corners",
    "tolerance_from_program",
]
