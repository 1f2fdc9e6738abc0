"""Training configuration of the mixed family."""

from experiments.configs import base


def get_config():
  return base.get_config("mixed")
