"""The conventional methods' constant limits (tool-space axes or actuators), derived from the model."""

from contourfeed.conventional.limits import (
    AXES, ActuatorConstantLimits, ToolLimits, actuator_limits, derive_actuator_limits, derive_tool_limits,
    tool_limits,
)

__all__ = ["AXES", "ActuatorConstantLimits", "ToolLimits", "actuator_limits", "derive_actuator_limits",
           "derive_tool_limits", "tool_limits"]
