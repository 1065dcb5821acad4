"""Machine models: the protocol, the built-in models and their definition files.

``load_machine("hexaglide")`` (or a TOML path) gives an immutable machine whose kinematics and
inverse dynamics are vectorised over poses; see :mod:`contourfeed.machines.base`.
"""

from contourfeed.machines.base import ActuatorLimits, Box, Friction, Machine
from contourfeed.machines.definition import builtin_names, load_machine, read_definition

__all__ = ["ActuatorLimits", "Box", "Friction", "Machine", "builtin_names", "load_machine",
           "read_definition"]
