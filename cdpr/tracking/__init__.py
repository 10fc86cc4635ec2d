"""EE1's trajectory tracking: computed-torque control and MPC, closed on the whole robot's dynamics.

Computed-torque control (:class:`ComputedTorque`) and a model-predictive controller
(:class:`ModelPredictive`, real-time iteration or SQP) on one model of EE1
(:class:`cdpr.tracking.model.TrackingModel`: Newton-Euler with EE2's reaction, switchable), the
tensions distributed at every sample with the compliant actuators' spring tensions fixed, the
winch commands from the cables' elastic law; :func:`track` closes either on
:class:`cdpr.dynamics.RobotDynamics` with the prototype's encoders, each EE2 following its lE ramp
through :mod:`cdpr.control`'s cascade; :func:`mismatched` builds a plant that differs from the
model.
"""

from cdpr.control.plant import DEFAULT_PLANT
from cdpr.tracking.ctc import ComputedTorque, TrackingStep
from cdpr.tracking.loop import mismatched, track
from cdpr.tracking.mpc import ModelPredictive
from cdpr.tracking.options import CONTROLLERS, TrackingOptions
from cdpr.tracking.result import TrackingResult

__all__ = ["CONTROLLERS", "DEFAULT_PLANT", "ComputedTorque", "ModelPredictive", "TrackingOptions",
           "TrackingResult", "TrackingStep", "mismatched", "track"]
