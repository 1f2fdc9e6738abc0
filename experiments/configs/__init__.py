"""Config registry: `get("cuboids")`, `get("mixed:smoke")`, ... A wrong name lists the valid ones.

A name is a family (one module here) optionally followed by variants, `family:variant[:variant]`:
  smoke      tiny model and data, a full run in about a minute on CPU (tests, first try)
  cpu        a small model that trains on a 2-core CPU in under an hour (no GPU at hand)
  pspace     the Pspace ablation encoder      attention  the Attention ablation encoder
  ddpm       the vanilla DDPM baseline (Gaussian start, full schedule)
  recon      reconstruction and focal losses only, no geometric losses (better planners from a few thousand
             samples: results/train_ablation_cpu_s13/)
"""

from __future__ import annotations

import importlib

import ml_collections

from envgen.families import FAMILIES  # each has a module here
from experiments.configs import base


def _encoder(name):
  def apply(c):
    c.model.encoder = name
    return c
  return apply


def _ddpm(c):
  c.diffusion.mode = "ddpm"
  return c


def _recon(c):
  c.loss.safe = c.loss.smooth = c.loss.uniform = 0.0
  return c


VARIANTS = {"smoke": base.smoke, "cpu": base.cpu, "pspace": _encoder("pspace"), "attention": _encoder("attention"),
            "ddpm": _ddpm, "recon": _recon}


def names() -> list[str]:
  return list(FAMILIES) + [f"{f}:{v}" for f in FAMILIES for v in VARIANTS]


def get(name: str) -> ml_collections.ConfigDict:
  family, *variants = name.split(":")
  if family not in FAMILIES or any(v not in VARIANTS for v in variants):
    raise ValueError(f"config {name!r}: unknown; valid names are family[:variant...] with family in "
                     f"{list(FAMILIES)} and variants {list(VARIANTS)}, e.g. cuboids, cuboids:smoke, mixed:ddpm")
  config = importlib.import_module(f"experiments.configs.{family}").get_config()
  for v in variants:
    config = VARIANTS[v](config)
  return config
