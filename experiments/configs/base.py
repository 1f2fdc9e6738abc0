"""The base training configuration; family files and variants change a few fields of it."""

from __future__ import annotations

import ml_collections


def get_config(family: str = "cuboids") -> ml_collections.ConfigDict:
  c = ml_collections.ConfigDict()
  c.family = family
  c.seed = 0
  c.num_points = 4096

  c.data = ml_collections.ConfigDict()
  c.data.dir = f"data/{family}"
  c.data.generate = 0  # > 0: run the expert engine for this many samples first when data.dir is empty
  c.data.engine_batch = 256
  c.data.engine_seed = 0
  c.data.heldout_fraction = 0.02
  c.data.max_samples = 0  # 0: every sample of data.dir

  c.model = ml_collections.ConfigDict()
  c.model.encoder = "kse"  # kse (proposed) | pspace | attention
  c.model.d_model = 128  # shipped checkpoints stay small (authors: 512)
  c.model.num_heads = 8
  c.model.point_stages = ((64, 8), (64, 8))  # (patch size, pooling stride): 4096 -> 512 -> 64 tokens
  c.model.fusion_layers = 1
  c.model.denoiser_layers = 2
  c.model.dropout = 0.1

  c.primitives = ml_collections.ConfigDict()
  c.primitives.num = 32  # 31 K-Means centroids + the straight line
  c.primitives.kmeans_iters = 50

  c.diffusion = ml_collections.ConfigDict()
  c.diffusion.mode = "ptdm"  # ptdm | ddpm (the vanilla baseline; ATDM samples a ptdm model)
  c.diffusion.num_train_steps = 1200
  c.diffusion.truncate = 50  # PTDM trains t ~ U{0..49} and starts sampling at t = 49
  c.diffusion.sample_steps = 2
  c.diffusion.ddpm_sample_steps = 50
  c.diffusion.eta = 0.1

  c.loss = ml_collections.ConfigDict()
  c.loss.recon = 1.0
  c.loss.safe = 50.0
  c.loss.smooth = 0.1
  c.loss.uniform = 20.0
  c.loss.safe_stride = 1  # the safe loss reads every n-th path state
  c.loss.focal = 1.0
  c.loss.focal_gamma = 2.0

  c.train = ml_collections.ConfigDict()
  c.train.batch_size = 64
  c.train.learning_rate = 1e-4
  c.train.grad_clip = 1.0
  c.train.num_steps = 100_000
  c.train.max_seconds = 0.0  # > 0: stop (checkpoint, evaluate) after this long, compile time not counted
  c.train.log_every = 50
  c.train.checkpoint_every = 5_000
  c.train.keep_checkpoints = 2
  c.train.eval_batch_size = 64
  c.train.eval_batches = 8
  # A model folder (exported or a workdir) whose parameters, primitives and normaliser a new run starts from:
  # fine-tuning on more data keeps the primitive head's classes. Same model, diffusion and primitives settings.
  c.train.init_from = ""
  return c


def smoke(c: ml_collections.ConfigDict) -> ml_collections.ConfigDict:
  """Shrinks a config so a whole run (data, training, evaluation) finishes in about a minute on a CPU."""
  c.data.dir = f"assets/data/{c.family}-tiny"
  c.num_points = 256
  c.model.d_model = 32
  c.model.num_heads = 2
  c.model.point_stages = ((32, 8), (32, 4))  # 256 -> 32 -> 8 tokens
  c.model.dropout = 0.0
  c.primitives.num = 8
  c.primitives.kmeans_iters = 10
  c.diffusion.ddpm_sample_steps = 5
  c.loss.safe_stride = 4
  c.train.batch_size = 8
  c.train.learning_rate = 1e-3
  c.train.num_steps = 100
  c.train.log_every = 10
  c.train.checkpoint_every = 50
  c.train.eval_batch_size = 8
  c.train.eval_batches = 1
  c.data.heldout_fraction = 0.1
  return c


def cpu(c: ml_collections.ConfigDict) -> ml_collections.ConfigDict:
  """A model small enough to train on a 2-core CPU in under an hour (a stand-in while no GPU is lent):
  1024 points, width 64, the safe loss on every 4th state (it is ~45 % of a full step on CPU)."""
  c.num_points = 1024
  c.model.d_model = 64
  c.model.num_heads = 4
  c.model.point_stages = ((64, 8), (64, 4))  # 1024 -> 128 -> 32 tokens
  c.loss.safe_stride = 4
  c.train.batch_size = 16
  c.train.log_every = 25
  c.train.checkpoint_every = 500
  c.train.eval_batch_size = 16
  c.train.eval_batches = 4
  c.data.heldout_fraction = 0.05
  return c
