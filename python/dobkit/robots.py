"""Rigid robots of section 4: models with the dynamics of eq. (63)."""

from dobkit._core import TwoLinkArm

__all__ = ["TwoLinkArm"]
