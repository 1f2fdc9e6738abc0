"""The MJX collision referee: yes/no whole-body and self-collision flags for batches of states.

Geometry is checked by MuJoCo's MJX code, independently of the SDF grids the optimiser reads:
`mjx.kinematics` places every geom, `mjx.collision` and MJX's convex-convex narrow phase collide them. Only
penetration (`dist < 0`) counts: MJX returns a placeholder distance (1.0) for separated convex pairs, so
its distances are no clearances.

Which MJX functions can be trusted as a yes/no referee (mujoco-mjx 3.17, measured against exact geometry
on a few thousand near-contact configurations each, band 3 mm):

- sphere_sphere: exact. sphere_convex on a box (`mesh.box` hull): exact (its closest-edge rule is right
  for rectangular faces, whose outside regions touch at most two edges meeting at a right angle).
- convex_convex (separating axes over faces and edge pairs): exact for our prism-box and prism-prism pairs
  (0 misses in 2000 each).
- NOT trusted: sphere_convex on a mesh with many-sided faces (it takes the face edge with the smallest
  positive plane distance, wrong for a polygon cap: 3 % misses for obstacle spheres against the base's rim);
  capsule_convex (drops edge contacts within ~8 degrees of the face normal: 5 % misses); the SDF
  gradient-descent functions sphere_cylinder / cylinder_cylinder (stop short near rims: ~1 % misses, more
  iterations do not help). MJX has no cylinder-box or cylinder-mesh function at all.

So every cylinder (obstacle cylinders, the base, the chassis keep-out column) is stood in for by the
regular N-gon prism circumscribed about it (flat faces tangent, corners r (1 / cos(pi / N) - 1) outside:
1.9 mm for the base at N = 32), and:

| pair                                 | route                                                          |
|--------------------------------------|----------------------------------------------------------------|
| arm sphere - obstacle sphere / box   | mjx.collision: sphere_sphere / sphere_convex on the box         |
| arm sphere - arm sphere (self)       | mjx.collision, explicit <pair>s, sphere_sphere                 |
| arm sphere - obstacle cylinder       | mjx.collision against the N / 4 square prisms (boxes) whose    |
|                                      | intersection is the N-gon prism: a hit on all of them counts   |
| obstacle sphere - base               | the same, against the base's square prisms                     |
| arm sphere - chassis keep-out (self) | the same, explicit <pair>s with the keep-out's square prisms   |
| base - box, base - obstacle cylinder | MJX `_convex_convex`: base prism vs box / cylinder prism, for  |
|                                      | the K nearest candidates of each kind                          |

A sphere that meets the prism meets every square, and one that meets every square is within
r_sphere (1 - cos(pi / N)) of the prism (0.4 mm for an arm sphere at N = 32), so the referee is exact up to
these conservative sub-centimetre margins: it may call a state that clears a cylinder by a few millimetres a
collision, never the reverse.

Cost: convex_convex loops over every pair of edges (about 1 ms for two 32-gon prisms on one CPU core), too
slow against every box and cylinder slot, so the base is tested against the K nearest boxes and K nearest
cylinders by a conservative bound (separating axes of the box; a capsule around the cylinder's axis clipped
to the base's height). The rare states where more than K slots of a kind have a non-positive bound are
re-checked against every slot (`Referee.exhaustive`) and reported in `Flags.base_overflow`.

One template MJX model serves every scene of a capacity. Per scene, `geom_pos`, `geom_quat` and `geom_size`
of the box, sphere and cylinder-square slots are substituted as traced arrays, so different scenes of one
capacity go through one compiled, vmapped function. Fields MJX reads (checked in the 3.17 source):
kinematics reads geom_pos/geom_quat (static world geoms included); primitive and box collisions read
geom_size (box hulls are rebuilt from it at every call). geom_rbound and geom_aabb are read only by the
optional broad phase (`max_geom_pairs` numeric), which is off: the driver computes every pair. Masked slots
are parked far away, made tiny, and their contacts ignored.

Pair generation: arm spheres contype ROBOT_BIT / conaffinity SCENE_BIT, obstacles contype SCENE_BIT /
conaffinity ROBOT_BIT (robot-obstacle pairs only, none robot-robot or obstacle-obstacle); the base's squares
have contype BASE_BIT, which only obstacle spheres accept (base-box and base-cylinder go the convex route).
Self-collision uses explicit <pair>s, which MJX collides whatever the bits.

On CPU the referee's jits select XLA's legacy loop emitters where XLA still has the option (jaxlib < 0.11;
`xla_options`): with jaxlib 0.10.2's fusion emitters, MJX's body-tree kinematics becomes exponentially slow in the
tree's depth.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from typing import NamedTuple

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco import mjx
# MJX's convex narrow phase and its argument types (no public API; mujoco-mjx is pinned in pyproject).
from mujoco.mjx._src import collision_convex as mjx_convex
from mujoco.mjx._src import collision_driver as mjx_driver
from mujoco.mjx._src import mesh as mjx_mesh
from mujoco.mjx._src.collision_types import ConvexInfo, GeomInfo

from ptdm_jax import mjcf
from ptdm_jax import robot as robot_lib
from ptdm_jax import scene as scene_lib

DEFAULT_SIDES = 32
# Boxes and cylinders tested against the base per state (the K nearest of each kind).
DEFAULT_CANDIDATES = (4, 2)
BASE_BIT = 4
# Where masked slots are parked (m) and their size: far from anything, small but not degenerate.
_PARK_POS = (0.0, 0.0, -1.0e3)
_PARK_SIZE = 0.01
# States per compiled call: padded up to a power of two of at least MIN_CHUNK, at most a backend's max chunk. A
# 2-core CPU ran calls of 128 states 1.5x faster a state than calls of 2,048 (64: 1.3x, 256: 1.2x), and a plan then
# pads to a multiple of 128, not to a power of two. An H200 ran 16,384-state calls 1.53x faster a state than 4,096
# (32,768: 1.70x; kept at 16,384 for memory beside the data engine's planning on a 78 GiB H100;
# results/referee_chunks_s40).
MIN_CHUNK = 64
MAX_CHUNKS = {"cpu": 128, "gpu": 16384}


def default_max_chunk() -> int:
  return MAX_CHUNKS.get(jax.default_backend(), MAX_CHUNKS["gpu"])


_LEGACY_CPU_EMITTERS = ("xla_cpu_use_fusion_emitters", False)


def xla_options(options: dict | None = None) -> dict | None:
  """Compiler options for jitting MJX on the default backend (per jit, never process-wide).

  XLA:CPU in jaxlib 0.10.2 with its fusion emitters makes MJX's body-tree kinematics exponentially slow in
  the tree depth (measured: a 7-link chain 0.18 s vs 0.5 ms per call for 16 states; this 10-deep robot
  took ~0.5 s per state). The legacy CPU loop emitters do not, so they are chosen for the referee's jits
  where this XLA still has the option (jaxlib 0.11 dropped it). `options` overrides ({} compiles with XLA's
  defaults).
  """
  if options is not None:
    return options or None
  if jax.default_backend() == "cpu" and _has_compile_option(*_LEGACY_CPU_EMITTERS):
    return dict([_LEGACY_CPU_EMITTERS])
  return None


def _full_precision(f):
  """f traced with full float32 matrix products, MJX's own included (`ptdm_jax.geometry.EXACT` says why)."""
  @functools.wraps(f)
  def traced(*args):
    with jax.default_matmul_precision("float32"):
      return f(*args)
  return traced


@functools.cache
def _has_compile_option(name: str, value) -> bool:
  """Whether the default backend's compiler accepts this option (unknown ones are an error at compile time)."""
  try:
    jax.jit(lambda x: x + 1).lower(1.0).compile({name: value})
  except jax.errors.JaxRuntimeError:
    return False
  return True


# -- prisms -------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class PrismTopology:
  """Static index structure of a regular N-gon prism, centred at the origin, axis +z, flats at radius 1.

  Side k faces the angle 2 pi k / N (as the square prisms of `mjcf.square_prism_yaws` do); vertices
  0..N-1 are the bottom ring (z = -1), N..2N-1 the top ring (z = +1), corners at radius 1 / cos(pi / N).
  Faces (N + 2) are CCW seen from outside, padded to N vertices by repeating their last one (as MJX pads).
  """

  unit_vert: np.ndarray  # (2N, 3)
  face_index: np.ndarray  # (N + 2, N) int
  face_normal: np.ndarray  # (N + 2, 3)
  edge: np.ndarray  # (3N, 2) int
  edge_face_normal: np.ndarray  # (3N, 2, 3)

  @property
  def corner_factor(self) -> float:
    """Corner radius / flat radius, 1 / cos(pi / N)."""
    return float(np.linalg.norm(self.unit_vert[0, :2]))


@functools.lru_cache(maxsize=None)
def prism_topology(sides: int) -> PrismTopology:
  """The N-gon prism's vertices, faces, normals and edges (N = sides, a multiple of 4, >= 8)."""
  mjcf.square_prism_yaws(sides)  # validates sides
  n = sides
  k = np.arange(n)
  nxt = (k + 1) % n
  corner = 2.0 * np.pi * (k - 0.5) / n  # side k, between corners k and k + 1, faces 2 pi k / n
  ring = np.stack([np.cos(corner), np.sin(corner)], axis=1) / np.cos(np.pi / n)
  unit_vert = np.concatenate([np.c_[ring, -np.ones(n)], np.c_[ring, np.ones(n)]])
  side_faces = np.stack([k, nxt, n + nxt, n + k], axis=1)
  side_faces = np.concatenate([side_faces, np.repeat(side_faces[:, -1:], n - 4, axis=1)], axis=1)
  top, bottom = n + k, k[::-1]  # CCW seen from +z and from -z
  face_index = np.concatenate([side_faces, top[None], bottom[None]]).astype(np.int32)
  facing = 2.0 * np.pi * k / n
  side_normal = np.stack([np.cos(facing), np.sin(facing), np.zeros(n)], axis=1)
  up, down = np.tile([0.0, 0.0, 1.0], (n, 1)), np.tile([0.0, 0.0, -1.0], (n, 1))
  face_normal = np.concatenate([side_normal, up[:1], down[:1]])
  # Edges: bottom ring (side k, bottom cap), top ring (side k, top cap), vertical k (sides k - 1 and k).
  edge = np.concatenate([np.stack([k, nxt], 1), np.stack([n + k, n + nxt], 1),
                         np.stack([k, n + k], 1)]).astype(np.int32)
  edge_face_normal = np.concatenate([np.stack([side_normal, down], 1), np.stack([side_normal, up], 1),
                                     np.stack([side_normal[(k - 1) % n], side_normal], 1)])
  return PrismTopology(unit_vert, face_index, face_normal, edge, edge_face_normal)


def prism_info(topology: PrismTopology, pos: jax.Array, mat: jax.Array, radius: jax.Array,
               half_height: jax.Array) -> ConvexInfo:
  """MJX convex description of the prism circumscribed about a cylinder (`radius`, `half_height`, m)
  centred at `pos` with its axis along `mat[:, 2]`.

  Scaling xy uniformly and z separately keeps every face normal, so only the vertices depend on the size and
  the hull can be traced (one per scene). Built here rather than by MJX's mesh conversion, which decimates
  faces of more than 20 vertices and fixes a mesh's size at `put_model`.
  """
  vert = jnp.asarray(topology.unit_vert, pos.dtype) * jnp.stack([radius, radius, half_height])
  return ConvexInfo(pos, mat, jnp.zeros(3, pos.dtype), vert, vert[topology.face_index],
                    jnp.asarray(topology.face_normal, pos.dtype), jnp.asarray(topology.edge),
                    jnp.asarray(topology.edge_face_normal, pos.dtype))


# -- small geometry -----------------------------------------------------------------------------------


def quat_mul(p: jax.Array, q: jax.Array) -> jax.Array:
  """Hamilton product of (w, x, y, z) quaternions."""
  w1, x1, y1, z1 = p
  w2, x2, y2, z2 = q
  return jnp.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                    w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def quat_matrix(q: jax.Array) -> jax.Array:
  """3x3 rotation of a unit (w, x, y, z) quaternion."""
  w, x, y, z = q
  return jnp.array([
      [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
      [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
      [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
  ])


def _point_segment_distance_2d(p: jax.Array, a: jax.Array, b: jax.Array) -> jax.Array:
  ab = b - a
  t = jnp.clip(jnp.dot(p - a, ab) / jnp.maximum(jnp.dot(ab, ab), 1e-12), 0.0, 1.0)
  return jnp.linalg.norm(p - (a + t * ab))


def box_base_bound(base_xy: jax.Array, z_range: jax.Array, base_radius: jax.Array, center: jax.Array,
                   half: jax.Array, yaw: jax.Array) -> jax.Array:
  """Lower bound (m) on the gap between an upright base solid (disc of `base_radius` in xy, z in `z_range`)
  and a yawed box: the largest separation along the box's own axes and z. Positive: certainly apart."""
  c, s = jnp.cos(yaw), jnp.sin(yaw)
  d = base_xy - center[:2]
  local = jnp.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
  along_xy = jnp.max(jnp.abs(local) - half[:2]) - base_radius
  along_z = jnp.maximum(center[2] - half[2] - z_range[1], z_range[0] - center[2] - half[2])
  return jnp.maximum(along_xy, along_z)


def cylinder_base_bound(base_xy: jax.Array, z_range: jax.Array, base_radius: jax.Array, center: jax.Array,
                        axis: jax.Array, radius: jax.Array, half_height: jax.Array) -> jax.Array:
  """Lower bound (m) on the gap between an upright base solid (as in `box_base_bound`) and a capped cylinder.

  Every point of the cylinder (of `radius`, here the prism's corner radius) is its axis point plus an offset
  perpendicular to the axis of length <= radius, whose z part is <= radius sqrt(1 - axis_z^2). So only the
  part of the axis within that height of `z_range` can reach the base's height, and its planar distance from
  the base axis minus both radii bounds the gap.
  """
  e0, e1 = center - axis * half_height, center + axis * half_height
  dz = e1[2] - e0[2]
  reach_z = radius * jnp.sqrt(jnp.maximum(1.0 - axis[2] ** 2, 0.0))
  z_lo, z_hi = z_range[0] - reach_z, z_range[1] + reach_z
  flat = jnp.abs(dz) < 1e-9
  safe_dz = jnp.where(flat, 1.0, dz)
  t_a, t_b = (z_lo - e0[2]) / safe_dz, (z_hi - e0[2]) / safe_dz
  t_lo = jnp.where(flat, 0.0, jnp.maximum(0.0, jnp.minimum(t_a, t_b)))
  t_hi = jnp.where(flat, 1.0, jnp.minimum(1.0, jnp.maximum(t_a, t_b)))
  reaches = jnp.where(flat, (e0[2] >= z_lo) & (e0[2] <= z_hi), t_lo <= t_hi)
  a = e0 + (e1 - e0) * t_lo
  b = e0 + (e1 - e0) * jnp.maximum(t_hi, t_lo)
  planar = _point_segment_distance_2d(base_xy, a[:2], b[:2]) - base_radius - radius
  gap_z = jnp.maximum(jnp.minimum(e0[2], e1[2]) - z_hi, z_lo - jnp.maximum(e0[2], e1[2]))
  return jnp.where(reaches, planar, jnp.maximum(gap_z, 0.0) + 1.0)


# -- template -----------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class _Layout:
  """Geom ids of the template and the contact index tables (host, static)."""

  box: np.ndarray  # (NB,) geom ids
  sphere: np.ndarray  # (NS,)
  cylinder_squares: np.ndarray  # (NC, S) geom ids, S = sides / 4
  base: int  # pose-only native cylinder geom of the base
  # Contact indices: single contacts that count alone, and groups of S that count when all hit.
  scene_single: np.ndarray  # (P,) arm sphere vs box / obstacle sphere
  scene_single_slot: np.ndarray  # (P,) geom id of the obstacle involved (for its mask)
  scene_group: np.ndarray  # (G, S) arm sphere vs a cylinder's squares, obstacle sphere vs the base's squares
  scene_group_slot: np.ndarray  # (G,) geom id whose mask decides (a cylinder's first square, or the sphere)
  self_single: np.ndarray  # (Q,) sphere-sphere self pairs
  self_group: np.ndarray  # (H, S) arm sphere vs the keep-out's squares


def template_mjcf(capacity: tuple[int, int, int], robot: robot_lib.RobotSpec = robot_lib.DDMOMA,
                  sides: int = DEFAULT_SIDES) -> str:
  """MJCF of the referee's template: the robot (square-prism base and keep-out) and every slot, parked."""
  nb, ns, nc = capacity
  squares = len(mjcf.square_prism_yaws(sides))
  pad = "    "
  box_bits = dict(contype=mjcf.SCENE_BIT, conaffinity=mjcf.ROBOT_BIT, group=mjcf.SCENE_GROUP)
  sphere_bits = dict(box_bits, conaffinity=mjcf.ROBOT_BIT | BASE_BIT)
  park_box = dict(type="box", pos=_PARK_POS, size=(_PARK_SIZE,) * 3)
  slots = [pad + mjcf.geom_xml(name=f"box_{i}", **park_box, **box_bits) for i in range(nb)]
  slots += [pad + mjcf.geom_xml(name=f"sphere_{i}", type="sphere", pos=_PARK_POS, size=_PARK_SIZE, **sphere_bits)
            for i in range(ns)]
  slots += [pad + mjcf.geom_xml(name=mjcf.square_name(f"cylinder_{i}", j), **park_box, **box_bits)
            for i in range(nc) for j in range(squares)]
  worldbody = mjcf.robot_worldbody(robot, squares=sides, base_bits=(BASE_BIT, 0))
  return mjcf.document("ptdm_referee", "\n".join(slots + [worldbody]), mjcf.robot_contact(robot, squares=sides))


def driver_contact_geoms(m: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
  """(geom1, geom2) of every contact `mjx.collision` emits for model `m`, in its order.

  Mirrors `collision_driver.collision`: function groups in `_geom_groups` order, each pair repeated by its
  function's contact count, groups concatenated by ascending condim. (Inside a jit the driver's geom ids are
  traced, so they are not read off a call.) tests/test_validate.py checks this against a jitted call.
  """
  by_condim: dict[int, list[np.ndarray]] = {}
  for key, pairs in mjx_driver._geom_groups(m).items():
    ncon = mjx_driver._COLLISION_FUNC[key.types].ncon
    by_condim.setdefault(key.condim, []).append(np.repeat(np.asarray(pairs)[:, :2], ncon, axis=0))
  geoms = np.concatenate([g for c in sorted(by_condim) for g in by_condim[c]])
  return geoms[:, 0], geoms[:, 1]


def _layout(m: mujoco.MjModel, capacity: tuple[int, int, int], robot: robot_lib.RobotSpec, sides: int,
            geom1: np.ndarray, geom2: np.ndarray) -> _Layout:
  """Geom ids, and contact tables from the driver's (static) contact geom order `geom1`, `geom2`."""
  geom = lambda name: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)
  nb, ns, nc = capacity
  squares = range(len(mjcf.square_prism_yaws(sides)))
  box = np.array([geom(f"box_{i}") for i in range(nb)], np.int32)
  sphere = np.array([geom(f"sphere_{i}") for i in range(ns)], np.int32)
  cyl = np.array([[geom(mjcf.square_name(f"cylinder_{i}", j)) for j in squares] for i in range(nc)], np.int32)
  arm = np.array([geom(mjcf.sphere_name(i)) for i in range(len(robot.sphere_radius))], np.int32)
  base_sq = [geom(mjcf.square_name("base_cylinder", j)) for j in squares]
  keep_sq = [geom(mjcf.square_name("chassis_keepout", j)) for j in squares]
  index = {(int(a), int(b)): c for c, (a, b) in enumerate(zip(geom1, geom2))}
  index.update({(b, a): c for (a, b), c in list(index.items())})
  if len(index) != 2 * len(geom1):
    raise RuntimeError("referee: the MJX driver emitted a geom pair twice")
  pick = lambda pairs: np.array([index[p] for p in pairs], np.int32).reshape(-1)
  obstacles = np.concatenate([box, sphere])
  single_pairs = [(int(a), int(o)) for a in arm for o in obstacles]
  groups = [[(int(a), int(g)) for g in cyl[c]] for a in arm for c in range(nc)]
  group_slot = [int(cyl[c, 0]) for _ in arm for c in range(nc)]
  groups += [[(int(s), g) for g in base_sq] for s in sphere]
  group_slot += [int(s) for s in sphere]
  self_pairs = [(int(arm[i]), int(arm[j])) for i, j in robot.self_collision_pairs]
  self_groups = [[(int(arm[k]), g) for g in keep_sq]
                 for k in range(robot.first_chassis_checked_sphere, len(robot.sphere_radius))]
  width = len(squares)
  return _Layout(
      box=box, sphere=sphere, cylinder_squares=cyl, base=geom("base_cylinder"),
      scene_single=pick(single_pairs), scene_single_slot=np.array([o for _, o in single_pairs], np.int32),
      scene_group=pick([p for g in groups for p in g]).reshape(-1, width),
      scene_group_slot=np.array(group_slot, np.int32),
      self_single=pick(self_pairs), self_group=pick([p for g in self_groups for p in g]).reshape(-1, width))


@dataclasses.dataclass(frozen=True)
class SceneFields:
  """One scene's substitutions into the template, and its cylinders (a pytree; batches get a leading axis)."""

  geom_pos: jax.Array  # (ngeom, 3)
  geom_quat: jax.Array  # (ngeom, 4)
  geom_size: jax.Array  # (ngeom, 3)
  geom_active: jax.Array  # (ngeom,) bool: robot geoms and unmasked slots
  box_mask: jax.Array  # (NB,)
  box_yaw: jax.Array  # (NB,)
  cylinder_center: jax.Array  # (NC, 3), parked when masked
  cylinder_axis: jax.Array  # (NC, 3)
  cylinder_mat: jax.Array  # (NC, 3, 3): the prism's frame, axis in the third column
  cylinder_radius: jax.Array  # (NC,)
  cylinder_half_height: jax.Array  # (NC,)
  cylinder_mask: jax.Array  # (NC,)


jax.tree_util.register_dataclass(
    SceneFields, data_fields=[f.name for f in dataclasses.fields(SceneFields)], meta_fields=[])


class Flags(NamedTuple):
  """Per-state referee verdicts (boolean arrays of the states' leading shape)."""

  scene_collision: np.ndarray  # arm spheres or base penetrate an obstacle
  self_collision: np.ndarray  # sphere pairs (i, j > i + 1) overlap or a checked sphere enters the keep-out
  base_overflow: np.ndarray  # more than K boxes or cylinders were near the base: re-checked against all


class Referee:
  """MJX collision referee for scenes of one capacity (boxes, spheres, cylinders). Build with `make_referee`.

  sides: N of the N-gon prisms standing in for cylinders (a multiple of 4). candidates: (boxes, cylinders)
  tested against the base per state, the nearest of each kind. compiler_options: see `xla_options`.
  max_chunk: most states per compiled call (a power of two; default `default_max_chunk()`, the backend's).
  """

  def __init__(self, capacity: tuple[int, int, int], robot: robot_lib.RobotSpec = robot_lib.DDMOMA,
               sides: int = DEFAULT_SIDES, candidates: tuple[int, int] = DEFAULT_CANDIDATES,
               compiler_options: dict | None = None, max_chunk: int | None = None):
    self.capacity = tuple(int(c) for c in capacity)
    if len(self.capacity) != 3 or min(self.capacity) < 1:
      raise ValueError(f"capacity: expected (boxes, spheres, cylinders) >= 1 each, got {capacity}")
    if len(candidates) != 2 or min(candidates) < 1:
      raise ValueError(f"candidates: expected (boxes, cylinders) >= 1 each, got {candidates}")
    self.robot, self.sides, self.candidates = robot, int(sides), tuple(int(k) for k in candidates)
    self.max_chunk = 1 << (max(int(max_chunk or default_max_chunk()), MIN_CHUNK) - 1).bit_length()
    self.topology = prism_topology(self.sides)
    self.square_yaws = mjcf.square_prism_yaws(self.sides)
    self.xml = template_mjcf(self.capacity, robot, self.sides)
    self.mj_model = mujoco.MjModel.from_xml_string(self.xml)
    self.model = mjx.put_model(self.mj_model)
    self.data = mjx.make_data(self.model)
    self.layout = _layout(self.mj_model, self.capacity, robot, self.sides, *driver_contact_geoms(self.mj_model))
    jit = functools.partial(jax.jit, compiler_options=xla_options(compiler_options))
    # Scenes (S,) -> fields (S,); then per-state fields (B,) with states (B, 10) -> flags (B,). Every state
    # carries its scene's fields, so one scene or many go through the same program, compiled once per
    # chunk size (`_chunks`).
    self._scene_fields = jit(jax.vmap(_full_precision(self.scene_fields)))
    self._state_flags = jit(jax.vmap(_full_precision(self.state_flags)))

  # -- traced pieces: one scene, one state -----------------------------------------------------------

  def scene_fields(self, scene: scene_lib.Scene) -> SceneFields:
    """The template substitutions and cylinder frames of one (unbatched) scene."""
    lay, m = self.layout, self.model
    dtype = m.geom_pos.dtype
    park = jnp.asarray(_PARK_POS, dtype)
    tiny = jnp.full((3,), _PARK_SIZE, dtype)
    parked = lambda mask, values, rest: jnp.where(mask[:, None], values.astype(dtype), rest)
    squares = lay.cylinder_squares.shape[1]
    # Cylinders: frame turning +z onto the axis, then each square turned about it by its yaw.
    axis = scene.cylinder_axis.astype(dtype)
    yaw_quat = functools.partial(mjcf.yaw_quat, xp=jnp)
    cyl_quat = jax.vmap(functools.partial(mjcf.axis_quat, xp=jnp))(axis)
    square_quat = jax.vmap(lambda q: jax.vmap(lambda yaw: quat_mul(q, yaw_quat(yaw)))(
        jnp.asarray(self.square_yaws, dtype)))(cyl_quat)  # (NC, S, 4)
    radius = jnp.where(scene.cylinder_mask, scene.cylinder_radius, _PARK_SIZE).astype(dtype)
    half = jnp.where(scene.cylinder_mask, 0.5 * scene.cylinder_height, _PARK_SIZE).astype(dtype)
    center = parked(scene.cylinder_mask, scene.cylinder_center, park)
    square_size = jnp.stack([radius, radius, half], 1)
    flat = lambda x: jnp.repeat(x, squares, axis=0)
    cyl_ids = lay.cylinder_squares.reshape(-1)
    pos = (m.geom_pos.at[lay.box].set(parked(scene.box_mask, scene.box_center, park))
           .at[lay.sphere].set(parked(scene.sphere_mask, scene.sphere_center, park))
           .at[cyl_ids].set(flat(center)))
    quat = (m.geom_quat.at[lay.box].set(jax.vmap(yaw_quat)(scene.box_yaw.astype(dtype)))
            .at[cyl_ids].set(square_quat.reshape(-1, 4)))
    size = (m.geom_size.at[lay.box].set(parked(scene.box_mask, 0.5 * scene.box_size, tiny))
            .at[lay.sphere].set(parked(scene.sphere_mask, jnp.stack([scene.sphere_radius] * 3, 1), tiny))
            .at[cyl_ids].set(flat(square_size)))
    active = (jnp.ones(m.ngeom, bool).at[lay.box].set(scene.box_mask).at[lay.sphere].set(scene.sphere_mask)
              .at[cyl_ids].set(flat(scene.cylinder_mask)))
    return SceneFields(
        geom_pos=pos, geom_quat=quat, geom_size=size, geom_active=active, box_mask=scene.box_mask,
        box_yaw=scene.box_yaw.astype(dtype), cylinder_center=center, cylinder_axis=axis,
        cylinder_mat=jax.vmap(quat_matrix)(cyl_quat), cylinder_radius=radius, cylinder_half_height=half,
        cylinder_mask=scene.cylinder_mask)

  def kinematics(self, fields: SceneFields, state: jax.Array) -> tuple[mjx.Model, mjx.Data]:
    """The scene's model and the data after `mjx.kinematics` at one state."""
    m = self.model.replace(geom_pos=fields.geom_pos, geom_quat=fields.geom_quat, geom_size=fields.geom_size)
    qpos = self.data.qpos.at[:robot_lib.STATE_DIM].set(state.astype(self.data.qpos.dtype))
    return m, mjx.kinematics(m, self.data.replace(qpos=qpos))

  def state_flags(self, fields: SceneFields, state: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array]:
    """(scene_collision, self_collision, base_overflow) of one state in one scene."""
    lay, robot = self.layout, self.robot
    m, d = self.kinematics(fields, state)

    # Driver contacts: single ones count alone, a group of square prisms counts when all of them hit.
    hit = mjx.collision(m, d)._impl.contact.dist < 0.0
    active = fields.geom_active
    scene_hit = (jnp.any(hit[lay.scene_single] & active[lay.scene_single_slot])
                 | jnp.any(jnp.all(hit[lay.scene_group], axis=1) & active[lay.scene_group_slot]))
    self_hit = jnp.any(hit[lay.self_single]) | jnp.any(jnp.all(hit[lay.self_group], axis=1))

    # Base prism vs the K nearest boxes and cylinder prisms (MJX's convex-convex test).
    base_pos, base_mat = d.geom_xpos[lay.base], d.geom_xmat[lay.base]
    base_half = 0.5 * robot.base_height
    base = prism_info(self.topology, base_pos, base_mat, jnp.asarray(robot.base_radius, base_pos.dtype),
                      jnp.asarray(base_half, base_pos.dtype))
    corner = self.topology.corner_factor
    z_range = base_pos[2] + base_half * jnp.array([-1.0, 1.0], base_pos.dtype)
    box_pos, box_half = d.geom_xpos[lay.box], m.geom_size[lay.box]
    box_bound = jax.vmap(box_base_bound, in_axes=(None, None, None, 0, 0, 0))(
        base_pos[:2], z_range, robot.base_radius * corner, box_pos, box_half, fields.box_yaw)
    cyl_bound = jax.vmap(cylinder_base_bound, in_axes=(None, None, None, 0, 0, 0, 0))(
        base_pos[:2], z_range, robot.base_radius * corner, fields.cylinder_center, fields.cylinder_axis,
        fields.cylinder_radius * corner, fields.cylinder_half_height)

    def nearest(bound, mask, k):
      bound = jnp.where(mask, bound, scene_lib.FAR)
      k = min(k, bound.shape[0])
      neg, index = jax.lax.top_k(-bound, k)
      return index, -neg <= 0.0, jnp.sum(bound <= 0.0) > k

    box_idx, box_near, box_over = nearest(box_bound, fields.box_mask, self.candidates[0])
    boxes = mjx_mesh.box(GeomInfo(box_pos[box_idx], d.geom_xmat[lay.box][box_idx], box_half[box_idx]))
    box_axes = jax.tree_util.tree_map(lambda _: None, boxes).replace(pos=0, mat=0, size=0, face=0, vert=0)
    base_box = jax.vmap(mjx_convex._convex_convex, in_axes=(box_axes, None))(boxes, base)[0]  # (K, 4)
    scene_hit |= jnp.any((base_box < 0.0) & box_near[:, None])

    cyl_idx, cyl_near, cyl_over = nearest(cyl_bound, fields.cylinder_mask, self.candidates[1])
    prisms = jax.vmap(functools.partial(prism_info, self.topology))(
        fields.cylinder_center[cyl_idx], fields.cylinder_mat[cyl_idx], fields.cylinder_radius[cyl_idx],
        fields.cylinder_half_height[cyl_idx])
    base_cyl = jax.vmap(mjx_convex._convex_convex, in_axes=(0, None))(prisms, base)[0]
    scene_hit |= jnp.any((base_cyl < 0.0) & cyl_near[:, None])

    overflow = box_over | cyl_over
    return scene_hit | overflow, self_hit, overflow

  # -- host API --------------------------------------------------------------------------------------

  def check_detailed(self, scenes: scene_lib.Scene, states, check_limits: bool = True,
                     where=None) -> Flags:
    """`check`, with the base-overflow flags as well (states re-checked against every slot)."""
    batch_shape = np.shape(scenes.box_mask)[:-1]
    if len(batch_shape) > 1:
      raise ValueError(f"scenes: expected one scene or a 1-D batch, got batch shape {batch_shape}")
    if tuple(scenes.capacity) != self.capacity:
      raise ValueError(f"scenes: capacity {tuple(scenes.capacity)} differs from the referee's {self.capacity}")
    check_scene_values(scenes)
    states = check_states_array(states, self.robot, check_limits)
    if batch_shape and (states.ndim < 2 or states.shape[0] != batch_shape[0]):
      raise ValueError(f"states: with {batch_shape[0]} scenes expected shape ({batch_shape[0]}, ..., 10), "
                       f"got {states.shape}")
    batched = scenes if batch_shape else jax.tree.map(lambda x: jnp.asarray(x)[None], scenes)
    fields = self._scene_fields(batched)
    shape = states.shape[:-1]
    flat = states.reshape(-1, robot_lib.STATE_DIM)
    # Row r of `flat` lies in scene `which[r]`.
    which = (np.repeat(np.arange(batch_shape[0]), flat.shape[0] // batch_shape[0]) if batch_shape
             else np.zeros(flat.shape[0], np.int32))
    checked = np.ones(flat.shape[0], bool)
    if where is not None:
      where = np.asarray(where)
      if where.dtype != bool or where.shape != shape:
        raise ValueError(f"where: expected a boolean array of shape {shape} (the states' leading shape), got "
                         f"{where.dtype} {where.shape}")
      checked = where.reshape(-1)
    scene_hit, self_hit, overflow = (np.zeros(flat.shape[0], bool) for _ in range(3))
    rows = np.nonzero(checked)[0]
    if rows.size:
      scene_hit[rows], self_hit[rows], overflow[rows] = self.flags_for(fields, which[rows], flat[rows])
    if overflow.any():
      # Rare: more obstacles of a kind near the base than candidates. Those get the exhaustive check.
      rows = np.nonzero(overflow)[0]
      scene_hit[rows] = self.exhaustive().flags_for(fields, which[rows], flat[rows])[0]
    return Flags(scene_hit.reshape(shape), self_hit.reshape(shape), overflow.reshape(shape))

  def flags_for(self, fields: SceneFields, which: np.ndarray, states: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(scene_collision, self_collision, base_overflow) numpy flags of (B, 10) `states`, state b in the scene
    whose fields are `fields[which[b]]` (fields with a leading scene axis, from `scene_fields`)."""
    # Every chunk is dispatched before any result is fetched, so the device never waits on the host between them.
    pending = []
    for start, size, bucket in _chunks(len(states), self.max_chunk):
      rows = np.resize(np.arange(start, start + size), bucket)  # pad by repeating rows
      per_state = jax.tree.map(lambda x: x[jnp.asarray(which[rows])], fields)
      pending.append((size, self._state_flags(per_state, jnp.asarray(states[rows], self.data.qpos.dtype))))
    out = [[np.array(x)[:size] for x in flags] for size, flags in pending]
    return tuple(np.concatenate(parts) for parts in zip(*out))

  def exhaustive(self) -> "Referee":
    """This referee with the base tested against every box and cylinder slot (no overflow possible)."""
    full = (self.capacity[0], self.capacity[2])
    if self.candidates == full:
      return self
    return make_referee(self.capacity, self.robot, self.sides, full)

  def check(self, scenes: scene_lib.Scene, states, check_limits: bool = True,
            where=None) -> tuple[np.ndarray, np.ndarray]:
    """Collision flags of states in one scene, or of states each paired with its own scene.

    scenes: one Scene (all states (..., 10) in it) or a batch with leading shape (S,) (states (S, ..., 10),
      row s in scene s), of this referee's capacity.
    where: optional boolean array of the states' leading shape: only the states marked True are checked
      (e.g. not the padded tails of trajectories of different durations); the rest come back False.
    Returns (scene_collision, self_collision), boolean numpy arrays of the states' leading shape.
    Raises ValueError naming the field for malformed states or scenes.
    """
    flags = self.check_detailed(scenes, states, check_limits, where)
    return flags.scene_collision, flags.self_collision


def _chunks(n: int, max_chunk: int):
  """(start, size, padded size) of the chunks of n rows: at most max_chunk each, padded so that few shapes
  get compiled. A call of up to max_chunk rows pads to a power of two of at least MIN_CHUNK; a longer one
  pads its last chunk to max_chunk as well (at most one chunk's extra work): the data engine's calls vary in
  length, and a remainder in a new power-of-two size cost it an MJX compile."""
  for start in range(0, n, max_chunk):
    size = min(max_chunk, n - start)
    yield start, size, max_chunk if n > max_chunk else max(MIN_CHUNK, 1 << (size - 1).bit_length())


def check_states_array(states, robot: robot_lib.RobotSpec = robot_lib.DDMOMA, check_limits: bool = True,
                       name: str = "states") -> np.ndarray:
  """Vectorised host check of a (..., 10) array of states (what `robot.check_state` does for one).

  Raises ValueError naming the first bad row: wrong width, NaN or infinity, joints beyond their limits.
  """
  try:
    array = np.asarray(states, dtype=np.float64)
  except (TypeError, ValueError) as err:
    raise ValueError(f"{name}: expected an array of states [x, y, theta, q1..q7], got {type(states)}") from err
  if array.ndim == 0 or array.shape[-1] != robot_lib.STATE_DIM:
    raise ValueError(f"{name}: expected shape (..., {robot_lib.STATE_DIM}) [x, y, theta, q1..q7], "
                     f"got {array.shape}")
  if array.size == 0:
    raise ValueError(f"{name}: no states given (shape {array.shape})")
  where = lambda index: name + (str(list(index)) if index else "")
  finite = np.isfinite(array).all(axis=-1)
  if not finite.all():
    index = tuple(int(i) for i in np.argwhere(~finite)[0]) if array.ndim > 1 else ()
    raise ValueError(f"{where(index)}: contains NaN or infinity: {array[index].tolist()}")
  if check_limits:
    limits = np.asarray(robot.joint_limits)
    beyond = np.abs(array[..., 3:]) > limits + 1e-9
    if beyond.any():
      first = tuple(int(i) for i in np.argwhere(beyond)[0])
      index, j = first[:-1], first[-1]
      raise ValueError(f"{where(index)}: joint q{j + 1} = {array[index + (3 + j,)]:.4f} rad is beyond "
                       f"its limit +-{limits[j]}")
  return array


def check_scene_values(scene: scene_lib.Scene, name: str = "scene") -> None:
  """Raises ValueError naming the field if a scene holds NaN/infinity or a real primitive of non-positive size."""
  for field in dataclasses.fields(scene):
    value = np.asarray(getattr(scene, field.name))
    if value.dtype != bool and not np.all(np.isfinite(value)):
      raise ValueError(f"{name}.{field.name}: contains NaN or infinity")
  checks = (("box_size", "box_mask", lambda v: np.all(v > 0.0, axis=-1)),
            ("sphere_radius", "sphere_mask", lambda v: v > 0.0),
            ("cylinder_radius", "cylinder_mask", lambda v: v > 0.0),
            ("cylinder_height", "cylinder_mask", lambda v: v > 0.0))
  for field, mask, positive in checks:
    bad = np.asarray(getattr(scene, mask)) & ~positive(np.asarray(getattr(scene, field)))
    if bad.any():
      raise ValueError(f"{name}.{field}: slot {np.argwhere(bad)[0].tolist()} is not positive")


def make_referee(capacity: tuple[int, int, int], robot: robot_lib.RobotSpec = robot_lib.DDMOMA,
                 sides: int = DEFAULT_SIDES, candidates: tuple[int, int] = DEFAULT_CANDIDATES) -> Referee:
  """The referee for scenes of `capacity` = (boxes, spheres, cylinders) slots, cached (with its compiled
  programs) per argument values."""
  return _cached_referee(tuple(int(c) for c in capacity), robot, int(sides), tuple(int(k) for k in candidates))


@functools.lru_cache(maxsize=8)
def _cached_referee(capacity, robot, sides, candidates) -> Referee:
  return Referee(capacity, robot, sides, candidates)


def check_states(scene: scene_lib.Scene, states, robot: robot_lib.RobotSpec = robot_lib.DDMOMA,
                 sides: int = DEFAULT_SIDES, candidates: tuple[int, int] = DEFAULT_CANDIDATES
                 ) -> tuple[np.ndarray, np.ndarray]:
  """(scene_collision, self_collision) flags of states (..., 10) in one scene (or a batch, see `Referee.check`),
  with the cached referee of the scene's capacity."""
  referee = make_referee(tuple(scene.capacity), robot, sides, tuple(candidates))
  return referee.check(scene, states)


def benchmark_referee(num_states: int = 4096, scene: scene_lib.Scene | None = None, repeats: int = 3,
                      seed: int = 0, sides: int = DEFAULT_SIDES, candidates: tuple[int, int] = DEFAULT_CANDIDATES,
                      verbose: bool = True) -> float:
  """Validated states per second of the referee's compiled path on one scene (random states), timed after a
  warm-up call, results fetched to the host (so blocked on); prints the device. Overflowing states are not
  re-checked here (`check_detailed` does that).

  scene: defaults to `benchmark_scene(seed)`, a mixed-family-like room.
  """
  if scene is None:
    scene = benchmark_scene(seed)
  referee = make_referee(tuple(scene.capacity), sides=sides, candidates=tuple(candidates))
  states = np.asarray(robot_lib.random_states(jax.random.key(seed), num_states))
  fields = referee._scene_fields(jax.tree.map(lambda x: jnp.asarray(x)[None], scene))
  which = np.zeros(num_states, np.int32)
  referee.flags_for(fields, which, states)  # warm-up: compiles
  start = time.perf_counter()
  for _ in range(repeats):
    referee.flags_for(fields, which, states)  # returns numpy arrays, so the work is done
  rate = repeats * num_states / (time.perf_counter() - start)
  if verbose:
    print(f"referee: {rate:,.0f} states/s ({num_states} states, capacity {referee.capacity}, {sides}-gon prisms, "
          f"base candidates {referee.candidates}) on {jax.devices()[0]}")
  return rate


def benchmark_scene(seed: int = 0) -> scene_lib.Scene:
  """A mixed-family-like room for benchmarks: walls, 10 boxes, 10 spheres (r 0.4), 25 tilted cylinders (r 0.25)."""
  rng = np.random.default_rng(seed)
  boxes = list(scene_lib.room_walls())
  for _ in range(10):
    size = rng.uniform(0.2, 0.8, 3)
    boxes.append(((*rng.uniform(-4.5, 4.5, 2), 0.5 * size[2]), tuple(size), rng.uniform(-np.pi, np.pi)))
  spheres = [((*rng.uniform(-4.5, 4.5, 2), rng.uniform(0.4, 1.6)), 0.4) for _ in range(10)]
  cylinders = []
  for _ in range(25):
    tilt, heading = rng.uniform(0.0, np.pi / 4), rng.uniform(-np.pi, np.pi)
    axis = (np.sin(tilt) * np.cos(heading), np.sin(tilt) * np.sin(heading), np.cos(tilt))
    cylinders.append(((*rng.uniform(-4.5, 4.5, 2), 0.8), axis, 0.25, 1.6 / np.cos(tilt)))
  return scene_lib.make_scene(boxes, spheres, cylinders)
