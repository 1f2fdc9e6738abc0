"""Training configuration of the cuboids family."""

from experiments.configs import base


def get_config():
  return base.get_config("cuboids")
