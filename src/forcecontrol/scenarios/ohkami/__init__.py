"""Scenarios of Ohkami, Matsunaga & Lakhani 1996 (see :mod:`.setup`): importing this package
registers ohkami-bode, ohkami-2link-lqr, ohkami-nonlinear-feedback, ohkami-feedback-robustness
and ohkami-experiment."""

from ...analysis.compliant_loop import compliant_disturbance_loop
from .setup import (
    SOURCE,
    OhkamiBode,
    OhkamiExperiment,
    OhkamiFeedbackRobustness,
    OhkamiNonlinearFeedback,
    OhkamiTwoLinkLQR,
)

__all__ = [
    "SOURCE",
    "OhkamiBode",
    "OhkamiExperiment",
    "OhkamiFeedbackRobustness",
    "OhkamiNonlinearFeedback",
    "OhkamiTwoLinkLQR",
    "compliant_disturbance_loop",
]
