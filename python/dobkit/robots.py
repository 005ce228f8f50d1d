"""Rigid robots of section 4: models with the dynamics of eq. (63), the DOB tracking controller
and its passivity-based equivalent (section 4.4), and the closed-loop simulation in Rust."""

from dobkit._core import (
    DobTrackingController,
    PassivityController,
    SerialChain,
    Sinusoid,
    TwoLinkArm,
    equivalent_passivity,
    simulate,
)

__all__ = [
    "TwoLinkArm",
    "SerialChain",
    "Sinusoid",
    "DobTrackingController",
    "PassivityController",
    "equivalent_passivity",
    "simulate",
]
