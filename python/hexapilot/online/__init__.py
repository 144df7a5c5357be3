"""The motion computer's online interfaces (docs/online.md): its telemetry for viewers."""

from hexapilot.online.telemetry import (  # noqa: F401
    HEAD_SERIES,
    MODES,
    STATES,
    VERSION,
    TelemetryError,
    TelemetrySubscriber,
    decode,
    encode,
)
