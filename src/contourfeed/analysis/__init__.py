"""The paper's pointwise analyses: feed against direction at a point (Fig. 2) and the
acceleration from standstill over a plane (Fig. 3)."""

from contourfeed.analysis.accel_map import AccelerationMap, acceleration_map
from contourfeed.analysis.polar import PolarFeed, polar_feed

__all__ = ["AccelerationMap", "PolarFeed", "acceleration_map", "polar_feed"]
