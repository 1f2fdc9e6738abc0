"""Training configuration of the indoor family."""

from experiments.configs import base


def get_config():
  return base.get_config("indoor")
