"""simcore: the ODE hand-to-handle simulation (Algorithm 1 of Orzechowski et al. 2020).

Public API (see simcore/README.md): load_config, EvaluationRequest, evaluate, hold,
hand_description, reference_request, certify, force_direction, JOINT_NAMES, BODY_NAMES, STATUS_NAMES.
"""
from ._bench_inputs import benchmark_requests
from ._api import (
    BODY_NAMES,
    JOINT_NAMES,
    QUATERNION_TOLERANCE,
    DIRECTION_NORM_MIN,
    STATUS_NAMES,
    Contact,
    EvaluationRequest,
    EvaluationResult,
    InternalLoad,
    HoldResult,
    SimConfig,
    evaluate,
    force_direction,
    hand_description,
    hold,
    load_config,
    reference_placement,
    reference_request,
    time_step_variant,
    overlap_grip_model,
    OVERLAP_GRIP_FILE,
)
from . import rotation
from .certificate import Certificate, certify, with_static_force

__all__ = [
    "BODY_NAMES",
    "JOINT_NAMES",
    "QUATERNION_TOLERANCE",
    "DIRECTION_NORM_MIN",
    "STATUS_NAMES",
    "Certificate",
    "Contact",
    "benchmark_requests",
    "certify",
    "EvaluationRequest",
    "EvaluationResult",
    "InternalLoad",
    "HoldResult",
    "SimConfig",
    "evaluate",
    "force_direction",
    "hand_description",
    "hold",
    "load_config",
    "reference_placement",
    "reference_request",
    "rotation",
    "time_step_variant",
    "overlap_grip_model",
    "OVERLAP_GRIP_FILE",
    "with_static_force",
]
