"""Sensor models: incremental encoders that map true lengths to counts and back, with their sd."""

from cdpr.sensors.encoder import (
    LX_EP_40_COUNTS_PER_MM,
    LX_EP_40_SCALE_TOLERANCE,
    Encoder,
    Sensors,
    lx_ep_40,
    winch_count,
    winch_encoder,
)

__all__ = [
    "LX_EP_40_COUNTS_PER_MM",
    "LX_EP_40_SCALE_TOLERANCE",
    "Encoder",
    "Sensors",
    "lx_ep_40",
    "winch_count",
    "winch_encoder",
]
