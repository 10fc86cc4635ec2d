"""Sensor models (encoders: true length -> counts -> length, with their sd) and experiment data."""

from cdpr.sensors.data import (
    GAP_FACTOR,
    POSE_COLUMNS,
    Experiment,
    load_experiment,
)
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
    "GAP_FACTOR",
    "LX_EP_40_COUNTS_PER_MM",
    "LX_EP_40_SCALE_TOLERANCE",
    "POSE_COLUMNS",
    "Encoder",
    "Experiment",
    "Sensors",
    "load_experiment",
    "lx_ep_40",
    "winch_count",
    "winch_encoder",
]
