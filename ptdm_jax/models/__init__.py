"""Flax modules of the learned planner."""

from ptdm_jax.models.network import ENCODERS, PTDMNetwork
from ptdm_jax.models.point_encoder import PointEncoder

__all__ = ["ENCODERS", "PTDMNetwork", "PointEncoder"]
