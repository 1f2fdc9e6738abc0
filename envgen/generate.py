"""Expert data engine: scenes, problems and classical-planner trajectories, MJX-validated, as shards.

  python -m envgen.generate --config=cuboids --num 10000 --out data/cuboids

Work is split into chunks of `--batch` scenes (one problem each); chunk c is fully determined by
(seed, c), so a stopped run resumes at the first chunk without a shard and regenerates nothing. Scene
generation, problem sampling, grid building, planning, dense sampling and the referee all run on the
device in batched calls. Each chunk's valid samples go to one shard, written atomically.
"""

from __future__ import annotations

import argparse
import collections
import concurrent.futures
import dataclasses
import itertools
import json
import os
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np
from tqdm import tqdm

from envgen import families
from envgen import problems as problems_lib
from ptdm_jax import benchmarking
from ptdm_jax import classical
from ptdm_jax import clearance
from ptdm_jax import data as data_lib
from ptdm_jax import planner as planner_lib
from ptdm_jax import robot as robot_lib
from ptdm_jax import trajectory as traj_lib
from ptdm_jax import trajopt
from ptdm_jax import validate

REJECT_REASONS = ("no_problem", "no_route", "optimizer", "too_long", "referee")


@dataclasses.dataclass(frozen=True)
class EngineConfig:
  batch: int = 64  # scenes (one problem each) per chunk
  check_dt: float = 0.02  # referee sampling step (s)
  max_duration: float = 30.0  # longer trajectories are rejected (s)
  # MJX re-checks the states whose exact clearance to the scene or to the chassis keep-out is below
  # referee_band (m), those whose closest sphere pair is within referee_self_band (some pairs sit 3.5 mm apart
  # in every posture, so the pairs get a band of their own), and every audit_every-th state of each trajectory
  # whatever its clearance; referee_band None: every state. The referee agrees with the exact SDF on >= 99.5 %
  # of states more than 1 cm from contact (test_validate.py), so far from contact it mostly repeats the exact
  # check; the audit keeps an independent sample there.
  referee_band: float | None = 0.03
  referee_self_band: float = 0.001
  audit_every: int = 8
  # Dispatch the next chunk before refereeing this one, so that the device plans while the host-driven referee
  # works. None: on an accelerator only; on a CPU the two share the cores (this 2-core CPU, session 31: 14 % slower).
  prefetch: bool | None = None
  classical: classical.ClassicalConfig = classical.ClassicalConfig()

  @property
  def max_iterations(self) -> int:
    return self.classical.trajopt.max_iterations

  @property
  def triage(self) -> list | None:
    """The referee triage settings [band, self band, audit step], or None for the full check."""
    return None if self.referee_band is None else [self.referee_band, self.referee_self_band, self.audit_every]

  @property
  def check_steps(self) -> int:
    return int(np.ceil(self.max_duration / self.check_dt))


def chunk_keys(seed: int, index: int, batch: int) -> tuple[jax.Array, jax.Array]:
  """(scene keys, problem keys), each (batch,), of chunk `index`: a pure function of (seed, index)."""
  k_scene, k_problem = jax.random.split(jax.random.fold_in(jax.random.key(seed), index))
  return jax.random.split(k_scene, batch), jax.random.split(k_problem, batch)


def _chunk_on_device(scene_keys: jax.Array, problem_keys: jax.Array, family_config, config: EngineConfig):
  """Everything of one chunk that runs on the device; returns arrays with a leading batch axis."""
  scenes = jax.vmap(families.generate, (0, None))(scene_keys, family_config)
  starts, goals, ok = jax.vmap(problems_lib.sample_problem)(problem_keys, scenes)
  problems = jax.vmap(planner_lib.prepare)(scenes, starts, goals)
  out = jax.vmap(classical.plan, (0, None))(problems, config.classical)
  trajectories = jax.vmap(trajopt.best_trajectory)(out.result, out.candidates, problems)
  dense = jax.vmap(traj_lib.states_at_steps, (0, None, None))(trajectories, config.check_dt, config.check_steps)
  paths = jax.vmap(traj_lib.resample_by_arc_length, (0, None))(dense, robot_lib.PATH_WAYPOINTS)
  clearances = None
  if config.referee_band is not None:
    def nearest(scene, states):  # (scene and chassis keep-out, sphere pairs); lower bounds: more referee work only
      c = clearance.path_state_clearances(scene, states)
      return jnp.stack([jnp.minimum(jnp.minimum(c.base, c.arm), c.chassis), c.self], axis=-1)
    clearances = jax.vmap(nearest)(scenes, dense)  # (S, T, 2)
  return dict(scenes=scenes, starts=starts, goals=goals, problem_ok=ok, route_ok=jnp.any(out.routes.valid, -1),
              solved=out.result.success, duration=trajectories.duration, dense=dense, paths=paths,
              clearances=clearances)


def referee_mask(durations: np.ndarray, clearances: np.ndarray | None, config: EngineConfig
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
  """Which dense states of S trajectories the referee checks (host side).

  durations: (S,) s; clearances: (S, check_steps + 1, 2) exact (scene/chassis, sphere-pair) clearances of the
  dense states, or None with `config.referee_band` None. Returns boolean (S, check_steps + 1) arrays:
  in_trajectory (up to each one's end; later states repeat the final one), checked, and beyond_band (the
  states the triage trusts to the exact check, except on audit steps).
  """
  ends = np.minimum(traj_lib.steps_to_end(durations, config.check_dt), config.check_steps)
  steps = np.arange(config.check_steps + 1)[None, :]
  in_trajectory = steps <= ends[:, None]
  if config.referee_band is None:
    return in_trajectory, in_trajectory, np.zeros_like(in_trajectory)
  beyond_band = (clearances[..., 0] >= config.referee_band) & (clearances[..., 1] >= config.referee_self_band)
  return in_trajectory, in_trajectory & (~beyond_band | (steps % config.audit_every == 0)), beyond_band


class Engine:
  """Compiled chunk generator of one family; `run` writes shards until `num` valid samples exist."""

  def __init__(self, family: str, config: EngineConfig = EngineConfig(), seed: int = 0,
               num_devices: int | None = None):
    self.family = family
    self.family_config = families.family_config(family)
    self.config = config
    self.seed = seed
    # The chunk's batch is split over this host's devices; the compiler partitions the whole pipeline.
    devices = np.asarray(jax.local_devices()[:num_devices or jax.local_device_count()])
    if config.audit_every < 1:
      raise ValueError(f"audit_every: expected >= 1, got {config.audit_every}")
    if config.max_iterations < config.classical.trajopt.check_every:
      raise ValueError(f"max_iterations: expected >= {config.classical.trajopt.check_every} (one check block), "
                       f"got {config.max_iterations}")
    if config.batch % devices.size:
      raise ValueError(f"batch: {config.batch} is not divisible by the {devices.size} devices")
    self._keys_sharding = jax.sharding.NamedSharding(jax.sharding.Mesh(devices, ("data",)),
                                                     jax.sharding.PartitionSpec("data"))
    self._device_chunk = jax.jit(_chunk_on_device, static_argnums=3)
    self.prefetch = devices[0].platform != "cpu" if config.prefetch is None else config.prefetch
    # With prefetch, the device work is launched from a helper thread: XLA:GPU drives a program's while loops from
    # the thread that launched it, so the call returns only once the planning is nearly done (H100, session 32: of
    # a Mixed chunk's 1.6 s, ~0.95 s was neither the wait for the planning nor the referee, so it was the launch,
    # and the referee could not overlap it). The helper thread does not inherit thread-local JAX settings
    # (`jax.default_device`, `jax.enable_x64`, ...) made around `run`.
    self._launcher = (concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="engine-launch") if self.prefetch
                      else None)
    self._launch_seconds = {}  # chunk index -> seconds its launch blocked the calling thread (prefetch off)
    self.rejects = collections.Counter()
    # Wall time per stage: the device's planning that the host waited for (its launch, without prefetch, and the
    # wait for its results: with prefetch, only what the host's work before it did not cover), the host-driven
    # referee (with prefetch its device work shares the GPU with the next chunk's planning).
    self.seconds = collections.Counter()
    # States of accepted trajectories, those the referee checked, and checked states it flagged although
    # their exact clearance was beyond the band (the states the triage trusts would be like these).
    self.referee_states = collections.Counter(in_trajectories=0, checked=0, flagged_beyond_band=0)
    # Per chunk: stage seconds (as `seconds`) and states checked; the first one includes compilation.
    self.chunk_log = []

  def chunk(self, index: int) -> data_lib.Shard:
    """The valid samples of chunk `index` (deterministic in (seed, index))."""
    return self.finish(index, self.dispatch(index))

  def dispatch(self, index: int) -> dict | concurrent.futures.Future:
    """Starts chunk `index`'s device work: returns its arrays (on a GPU, once the launch has run nearly the whole
    planning; see `_launcher`), or with prefetch at once a future of them."""
    keys = jax.device_put(chunk_keys(self.seed, index, self.config.batch), self._keys_sharding)
    if self._launcher is not None:
      return self._launcher.submit(self._device_chunk, *keys, self.family_config, self.config)
    started = time.perf_counter()
    pending = self._device_chunk(*keys, self.family_config, self.config)
    self._launch_seconds[index] = time.perf_counter() - started  # counted as planning by its `finish`
    return pending

  def finish(self, index: int, pending: dict | concurrent.futures.Future) -> data_lib.Shard:
    """Waits for `dispatch`'s device work of chunk `index`, referees it and returns its valid samples."""
    started = time.perf_counter()
    out = jax.device_get(pending.result() if isinstance(pending, concurrent.futures.Future) else pending)
    # The wait (less than the device's time where it overlapped the host's), and without prefetch the launch
    planning = time.perf_counter() - started + self._launch_seconds.pop(index, 0.0)
    self.seconds["planning"] += planning
    checked_before = self.referee_states["checked"]
    ok = out["problem_ok"].copy()
    self.rejects["no_problem"] += int(np.sum(~ok))
    for reason, passed in (("no_route", out["route_ok"]), ("optimizer", out["solved"]),
                           ("too_long", out["duration"] <= self.config.max_duration)):
      self.rejects[reason] += int(np.sum(ok & ~passed))
      ok &= passed
    started = time.perf_counter()
    if np.any(ok):
      # The whole chunk goes to the referee, the rejected trajectories masked out (their scene and states
      # replaced by a kept one's): the shapes then stay the same from chunk to chunk and nothing is compiled
      # again (the kept subset's size changed every chunk, and with it a dozen small programs).
      rows = np.where(ok, np.arange(ok.size), np.argmax(ok))
      scenes = jax.tree.map(lambda x: x[rows], out["scenes"])
      referee = validate.make_referee(tuple(out["scenes"].capacity))
      masks = referee_mask(np.where(ok, out["duration"], 0.0), out["clearances"], self.config)
      in_trajectory, where, beyond_band = (m & ok[:, None] for m in masks)
      scene_hit, self_hit = referee.check(scenes, out["dense"][rows], check_limits=False, where=where)
      hit = np.asarray(scene_hit) | np.asarray(self_hit)
      self.referee_states.update(in_trajectories=int(in_trajectory.sum()), checked=int(where.sum()),
                                 flagged_beyond_band=int(np.sum(hit & beyond_band)))
      rejected = ok & np.any(hit, axis=1)
      self.rejects["referee"] += int(np.sum(rejected))
      ok &= ~rejected
    refereeing = time.perf_counter() - started
    self.seconds["referee"] += refereeing
    keep = np.nonzero(ok)[0]
    self.chunk_log.append({"index": index, "valid": int(keep.size), "planning_s": round(planning, 3),
                           "referee_s": round(refereeing, 3),
                           "checked": self.referee_states["checked"] - checked_before})
    return data_lib.Shard(
        scenes=jax.tree.map(lambda x: np.asarray(x[keep]), out["scenes"]),
        start=out["starts"][keep].astype(np.float32), goal=out["goals"][keep].astype(np.float32),
        path=out["paths"][keep].astype(np.float32), duration=out["duration"][keep].astype(np.float32),
        expert=np.array(["classical"] * len(keep)),
        problem_id=np.array([f"{self.family}-{self.seed}-{index}-{i}" for i in keep]))

  def run(self, num: int, out_dir: str, progress: bool = True, worker: int = 0, num_workers: int = 1,
          max_seconds: float | None = None) -> dict:
    """Writes shards into `out_dir` until at least `num` valid samples exist; resumes from existing shards.

    With `max_seconds`, stops after the first chunk that ends past that budget (a time-boxed run).

    With `num_workers` > 1 (several hosts, or several processes), worker `worker` writes its own share of
    the chunks into the same folder; run `--index-only` once all are done to write the merged index.
    """
    os.makedirs(out_dir, exist_ok=True)
    meta_path = os.path.join(out_dir, "engine.json")
    # Folders written before the referee triage read back as None: every state checked.
    meta = {"family": self.family, "seed": self.seed, "batch": self.config.batch, "check_dt": self.config.check_dt,
            "referee_triage": self.config.triage, "max_iterations": self.config.max_iterations}
    if os.path.exists(meta_path):
      with open(meta_path) as f:
        previous = json.load(f)
      # Folders written before a setting was recorded read back with the value every one was made with.
      made_with = {"max_iterations": 300}
      if {k: previous.get(k, made_with.get(k)) for k in meta} != meta:
        raise ValueError(f"{out_dir}: holds a run with settings {previous}, not {meta}; use another --out")
    else:
      with open(meta_path, "w") as f:
        json.dump(meta, f)
    # Worker w of n owns chunks w, w + n, w + 2n, ...: no two workers ever write the same shard, and each
    # aims for its share of `num`.
    if not 0 <= worker < num_workers:
      raise ValueError(f"worker: {worker} is not in 0..{num_workers - 1}")
    num = -(-num // num_workers)
    mine = lambda name: int(name[len("shard-"):-len(".npz")]) % num_workers == worker
    have = {os.path.basename(p): len(data_lib.read_shard(p)) for p in data_lib.shard_files(out_dir)
            if mine(os.path.basename(p))}
    total = sum(have.values())
    started, made = time.perf_counter(), 0
    # The first chunk includes compilation; the steady rate is measured over the chunks after the first (with
    # prefetch, after the second: the first one's referee waited behind the second one's planning).
    warm_chunks = 2 if self.prefetch else 1
    first_chunk_seconds, finished, steady_began, made_steady = None, 0, None, 0
    stopped = "done"  # or why the run ended before `num`: "max_seconds", "interrupted"
    with tqdm(total=num, initial=min(total, num), unit="traj", disable=not progress, file=sys.stderr) as bar:
      # Ctrl-C stops between or inside chunks: the shards already written stay, and the index and summary are
      # still written.
      todo = (i for i in itertools.count(worker, num_workers)
              if os.path.basename(data_lib.shard_path(out_dir, i)) not in have)
      queue = collections.deque()  # (chunk index, its dispatched device work)
      expected = self.config.batch  # a chunk's valid samples: at most the batch, until one is made

      def start_next():
        index = next(todo)
        queue.append((index, self.dispatch(index)))

      try:
        while total < num:
          if not queue:
            start_next()
          # The chunk after this one is dispatched before this one is refereed, so that the device plans it while
          # the host works; not where this one is expected to complete `num` (it would be planned for nothing).
          if self.prefetch and total + expected < num:
            start_next()
          chunk_index, pending = queue.popleft()
          shard = self.finish(chunk_index, pending)
          data_lib.write_shard(data_lib.shard_path(out_dir, chunk_index), shard)
          expected = len(shard)
          total += len(shard)
          made += len(shard)
          finished += 1
          if first_chunk_seconds is None:
            first_chunk_seconds = time.perf_counter() - started
          if finished == warm_chunks:
            steady_began = time.perf_counter()
          elif finished > warm_chunks:
            made_steady += len(shard)
          bar.update(min(len(shard), max(0, num - bar.n)))
          rate = made / (time.perf_counter() - started)
          bar.set_postfix(valid_per_s=f"{rate:.1f}", **{k: v for k, v in self.rejects.items() if v})
          if max_seconds is not None and total < num and time.perf_counter() - started > max_seconds:
            print(f"stopping: max_seconds = {max_seconds} reached with {total} valid samples", file=sys.stderr)
            stopped = "max_seconds"
            break
      except KeyboardInterrupt:
        print(f"interrupted with {total} valid samples", file=sys.stderr)
        stopped = "interrupted"
      finally:
        # Launches not yet begun are dropped; one already running on the helper thread cannot be stopped and
        # finishes in the background (the process waits for it at exit).
        for _, pending in queue:
          if isinstance(pending, concurrent.futures.Future):
            pending.cancel()
    elapsed = time.perf_counter() - started
    steady = time.perf_counter() - steady_began if steady_began is not None else 0.0
    summary = {"family": self.family, "worker": worker, "valid": total, "generated_now": made, "stopped": stopped,
               "seconds": elapsed, "valid_per_second": made / elapsed if elapsed > 0 else None,
               "first_chunk_seconds": first_chunk_seconds,
               "steady_valid_per_second": made_steady / steady if made_steady and steady > 0 else None,
               "batch": self.config.batch, "max_iterations": self.config.max_iterations,
               "prefetch": self.prefetch, "rejects": {r: self.rejects[r] for r in REJECT_REASONS},
               "stage_seconds": {k: round(v, 2) for k, v in self.seconds.items()},
               "referee_triage": self.config.triage, "referee_states": dict(self.referee_states),
               "device": benchmarking.device_name(), "devices": int(self._keys_sharding.mesh.devices.size),
               "chunks": self.chunk_log}
    if num_workers == 1:
      data_lib.write_index(out_dir, {"family": self.family, "seed": self.seed})
    return summary


def main(argv: list[str] | None = None) -> int:
  parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
  parser.add_argument("--config", required=True, help=f"scene family: one of {sorted(families.FAMILIES)}")
  parser.add_argument("--num", type=int, required=True, help="valid expert samples to have in --out")
  parser.add_argument("--out", required=True, help="dataset folder (shards are added; a stopped run resumes)")
  parser.add_argument("--batch", type=int, default=EngineConfig.batch, help="scenes per device call")
  parser.add_argument("--seed", type=int, default=0)
  parser.add_argument("--worker", type=int, default=None, help="this worker's index (default: the JAX process index)")
  parser.add_argument("--num-workers", type=int, default=None, help="workers sharing --out (default: JAX processes)")
  parser.add_argument("--distributed", action="store_true", help="jax.distributed.initialize() first (multi-host)")
  parser.add_argument("--index-only", action="store_true", help="only write the merged index.json of --out")
  parser.add_argument("--referee-band", type=float, default=EngineConfig.referee_band,
                      help="MJX checks states within this exact clearance (m) plus an audit sample; <= 0: every state")
  parser.add_argument("--audit-every", type=int, default=EngineConfig.audit_every,
                      help="MJX also checks every n-th state of each trajectory whatever its clearance")
  parser.add_argument("--prefetch", choices=("auto", "on", "off"), default="auto",
                      help="plan the next chunk while this one is refereed (auto: on an accelerator, not on a CPU)")
  parser.add_argument("--max-iterations", type=int, default=EngineConfig().max_iterations,
                      help="optimiser iterations per problem: fewer make samples faster and plans longer (Cuboids, "
                           "this CPU, session 29: 140 gave 1.8x the samples/s, plans 6.6%% longer at the median)")
  parser.add_argument("--max-seconds", type=float, default=None,
                      help="stop after the chunk that ends past this many seconds (time-boxed run)")
  parser.add_argument("--summary", default=None, help="also write the run's summary JSON to this file")
  args = parser.parse_args(argv)
  if args.index_only:  # the folder's own settings where its runs recorded them (an index made without --seed said 0)
    meta_path = os.path.join(args.out, "engine.json")
    meta = {"family": args.config, "seed": args.seed}
    if os.path.exists(meta_path):
      with open(meta_path) as f:
        recorded = json.load(f)
      meta = {k: recorded[k] for k in meta}
      if meta["family"] != args.config:
        parser.error(f"--config={args.config}: {args.out} holds {meta['family']} data")
    print(json.dumps(data_lib.write_index(args.out, meta), indent=1))
    return 0
  if args.distributed:
    jax.distributed.initialize()
  worker = jax.process_index() if args.worker is None else args.worker
  num_workers = jax.process_count() if args.num_workers is None else args.num_workers
  try:
    band = args.referee_band if args.referee_band > 0 else None
    expert = EngineConfig().classical  # the engine's expert, with the optimiser's cap from the command line
    expert = dataclasses.replace(expert, trajopt=dataclasses.replace(expert.trajopt,
                                                                     max_iterations=args.max_iterations))
    engine = Engine(args.config, EngineConfig(batch=args.batch, referee_band=band, audit_every=args.audit_every,
                                              prefetch={"auto": None, "on": True, "off": False}[args.prefetch],
                                              classical=expert), seed=args.seed)
  except ValueError as err:
    parser.error(str(err))
  print(f"family {args.config}, {jax.local_device_count()} x {jax.devices()[0].device_kind}, batch {args.batch}, "
        f"seed {args.seed}, worker {worker}/{num_workers}", file=sys.stderr)
  try:
    summary = engine.run(args.num, args.out, worker=worker, num_workers=num_workers, max_seconds=args.max_seconds)
  except ValueError as err:
    parser.error(str(err))
  print(json.dumps(summary, indent=1))
  if args.summary:
    os.makedirs(os.path.dirname(args.summary) or ".", exist_ok=True)
    with open(args.summary, "w") as f:
      json.dump(summary, f, indent=1)
  return 0


if __name__ == "__main__":
  sys.exit(main())
