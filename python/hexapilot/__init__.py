"""hexapilot: simulate and tune the motion platform of a flight simulator.

A 6-RSU (rotary Stewart, HEXA-type) platform with its Lagrangian dynamics reduced to the six
task-space equations, computed-torque controllers, a pilot in the loop and genetic-algorithm
tuning, after "Emulation of pilot control behavior across a Stewart platform simulator".
The C++ core lives in hexapilot._core; this package re-exports it.
"""

from hexapilot._core import (  # noqa: F401
    ForwardKinematicsError,
    Platform,
    SingularConfigurationError,
    WorkspaceError,
)
from hexapilot._core import __version__  # noqa: F401
