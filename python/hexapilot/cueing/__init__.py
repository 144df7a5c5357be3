"""Motion cueing: an aircraft's motion, through a washout (classical or model-predictive) and the
closed loop, to what the pilot perceives on the platform, one C++ pipeline stepped a sample at a
time (docs/cueing.md)."""

from hexapilot._core import ClassicalWashout, MPCWashout  # noqa: F401
from hexapilot.cueing.chain import (  # noqa: F401
    CueingResult,
    cue,
    default_controller,
    default_washout,
    washout_settings,
    workspace_ranges,
)
from hexapilot.cueing.delay import PART60_TRANSPORT_DELAY, DelayResult, transport_delay  # noqa: F401
from hexapilot.cueing.flight import AIRCRAFT, MANOEUVRES, FlightLog, fly, fly_logged  # noqa: F401
from hexapilot.cueing.frames import body_to_pilot  # noqa: F401
from hexapilot.cueing.head import DEFAULT_HEAD, head_motion  # noqa: F401
from hexapilot.cueing.metrics import CueingMetrics  # noqa: F401
from hexapilot.cueing.motion import AircraftMotion  # noqa: F401
from hexapilot.cueing.omct import (  # noqa: F401
    FREQUENCIES,
    TESTS,
    OmctPoint,
    OmctResult,
    fit_sinusoid,
    omct_point,
    run_omct,
)
from hexapilot.cueing.perception import CHANNELS, THRESHOLDS, perceive  # noqa: F401
from hexapilot.cueing.pipeline import Pipeline  # noqa: F401
