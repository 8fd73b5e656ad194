"""The software of a wrist force/torque sensor: taring, tool gravity compensation, payload
identification, deadband and low-pass, and the wrench carried to the tool centre point."""

from .payload import PayloadEstimate, PoorExcitationWarning, identify_payload
from .pipeline import FTPipeline, FTProcessing, InLoopFTPipeline, deadband, lowpass_phase_lag_deg
from .tool import ToolLoad, tool_from_model

__all__ = ["FTPipeline", "FTProcessing", "InLoopFTPipeline", "PayloadEstimate", "PoorExcitationWarning", "ToolLoad",
           "deadband", "identify_payload", "lowpass_phase_lag_deg", "tool_from_model"]
