"""The model-based method against the conventional ones, each executed against the exact model."""

from contourfeed.comparison.compare import LABELS, METHODS, TOLERANCE, TOOL_METHODS, Comparison, MethodResult, compare_program

__all__ = ["LABELS", "METHODS", "TOLERANCE", "TOOL_METHODS", "Comparison", "MethodResult", "compare_program"]
