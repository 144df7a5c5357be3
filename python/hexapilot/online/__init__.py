"""The motion computer's online interfaces (docs/online.md): the host's packets and the command
stream (``packets``), a recorded session (``session``), building and running the computer
(``computer``), and hosts (``host``: send a recorded motion, fly JSBSim live)."""

from hexapilot.online.packets import (  # noqa: F401
    decode_command,
    decode_commands,
    encode_fgnetfdm,
    encode_host_packet,
    fgnetfdm_from_motion,
)
from hexapilot.online.session import Session, read_session  # noqa: F401
