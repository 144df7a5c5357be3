"""The motion computer's online interfaces (docs/online.md): the host's packets and the command
stream (``packets``), a recorded session (``session``), building and running the computer
(``computer``), hosts (``host``: send a recorded motion, fly JSBSim live), and its telemetry for
viewers (``telemetry``)."""

from hexapilot.online.packets import (  # noqa: F401
    decode_command,
    decode_commands,
    encode_fgnetfdm,
    encode_host_packet,
    fgnetfdm_from_motion,
)
from hexapilot.online.session import Session, read_session  # noqa: F401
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
