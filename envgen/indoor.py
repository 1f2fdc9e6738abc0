"""Procedural indoor rooms: the stand-in for the paper's ReplicaCAD apartment cut-outs.

A 10 x 10 m room is split by up to two inner walls, each with a doorway (two wall segments and a
lintel above the door), into up to three rooms that the doorways connect in a chain. Furniture is
then placed without overlaps, each piece built from boxes, cylinders and spheres:

- wall-hugging (back flush with a wall face): beds (mattress + headboard), counters (worktop + an
  optional wall cabinet up to the ceiling), sofas (seat + back + two arms), shelves (two sides, back
  panel, four boards);
- free-standing at any yaw: tables (top + four legs), round tables (top + post + foot);
- hanging lamps: a spherical shade on a thin cord from the ceiling.

Navigability: every piece that reaches the floor keeps `passage` metres (default 1.0, more than the
base's 0.8 m diameter) from every other such piece, and free-standing pieces keep it from the walls;
nothing may enter a keep-out zone of `door_clearance` metres on either side of a doorway. So the
doorways stay passable and the free floor stays one region (up to small dead-end niches a piece can
leave next to a wall: over 99% of the base's free cells are connected in practice). The base may
drive under table tops and lamps (they are above its 0.155 m slab); only legs and posts block it.

Shapes are fixed: each furniture type has a capacity and a random count within [min, max]; a slot
whose candidates all collide stays masked.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
from flax import struct

from envgen import placement
from ptdm_jax import scene as scene_lib

# Furniture dimensions (m): what a "table", "shelf" ... is. Ranges are U[lo, hi].
TABLE = dict(length=(0.8, 1.6), width=(0.6, 1.0), height=(0.65, 0.8), top=0.04, leg=0.05, inset=0.05)
ROUND_TABLE = dict(radius=(0.3, 0.45), height=(0.55, 0.75), top=0.04, post=0.04, foot=0.2, foot_height=0.03)
SHELF = dict(width=(0.6, 1.2), depth=(0.3, 0.45), height=(1.0, 1.5), panel=0.03, back=0.02)
SOFA = dict(width=(1.4, 2.2), depth=(0.8, 1.0), seat=0.45, back=0.85, back_depth=0.2, arm=0.15, arm_height=0.6)
BED = dict(width=(0.9, 1.6), length=(1.9, 2.1), mattress=0.5, headboard=0.06, headboard_height=1.0)
COUNTER = dict(length=(1.2, 2.4), depth=0.6, height=0.9, cabinet_depth=0.35, cabinet_bottom=1.25,
               cabinet_prob=0.5)
LAMP = dict(radius=(0.15, 0.25), height=(1.1, 1.3), cord=0.01)
NUM_SHELF_BOARDS = 4
# Gap between a wall-hugging piece's back and its wall, so the two never touch.
WALL_GAP = 0.01
# Inner walls (at most two); each is 3 boxes (two segments, a lintel), 2 footprints and a keep-out.
NUM_INNER_WALLS = 2


@struct.dataclass
class IndoorConfig:
  """Procedural furniture rooms. Counts are (min, max) per type; max is the capacity."""

  name: str = struct.field(pytree_node=False, default="indoor")
  bounds_min: tuple = struct.field(pytree_node=False, default=scene_lib.ROOM_MIN)
  bounds_max: tuple = struct.field(pytree_node=False, default=scene_lib.ROOM_MAX)
  num_candidates: int = struct.field(pytree_node=False, default=24)
  bed_count: tuple = struct.field(pytree_node=False, default=(0, 2))
  counter_count: tuple = struct.field(pytree_node=False, default=(1, 3))
  sofa_count: tuple = struct.field(pytree_node=False, default=(1, 2))
  shelf_count: tuple = struct.field(pytree_node=False, default=(2, 4))
  table_count: tuple = struct.field(pytree_node=False, default=(1, 4))
  round_table_count: tuple = struct.field(pytree_node=False, default=(0, 2))
  lamp_count: tuple = struct.field(pytree_node=False, default=(1, 4))
  wall_thickness: float = 0.1
  # Probability of the first inner wall, and of the second given the first.
  inner_wall_prob: tuple = (0.85, 0.6)
  # The first inner wall is x = U[-offset, offset]; the second y = U[-offset2, offset2].
  inner_wall_offset: float = 1.5
  second_wall_offset: float = 1.2
  door_width: tuple = (1.0, 1.2)
  door_height: tuple = (1.3, 1.45)
  # Keep-out depth on each side of a doorway, and the planar clearance between floor-reaching pieces.
  door_clearance: float = 1.0
  passage: float = 1.0


class Layout(NamedTuple):
  """The inner walls of one room; index 0 is the first wall, 1 the second (fields have a leading 2)."""

  start: jax.Array  # (2, 2) where the wall's centre line starts
  direction: jax.Array  # (2, 2) unit direction along the wall
  length: jax.Array  # (2,)
  door_offset: jax.Array  # (2,) distance of the door's middle from the start
  door_width: jax.Array  # (2,)
  door_height: jax.Array  # (2,)
  present: jax.Array  # (2,) bool


# U[0, 1) draws of the layout: wall positions, side, door widths and heights, door offsets, presence.
_LAYOUT_DRAWS = 11
# Per furniture candidate: up to 4 for its shape, 4 for its pose.
_PIECE_DRAWS = 8


def sample_layout(u: jax.Array, config: IndoorConfig) -> Layout:
  """Inner walls from 11 uniforms: a full-length wall x = x1 and, in one half, a wall y = y2 from it
  to the outer wall.

  The first wall's door sits 1.2..2.8 m from the junction with the second, so the junction never
  blocks it; with both walls the doorways chain the three rooms together.
  """
  lerp = placement.lerp
  (x0, y0, _), (x1_max, y1_max, _) = config.bounds_min, config.bounds_max
  x1 = lerp(u[0], (-config.inner_wall_offset, config.inner_wall_offset))
  y2 = lerp(u[1], (-config.second_wall_offset, config.second_wall_offset))
  side = jnp.where(u[2] < 0.5, 1.0, -1.0)  # which half the second wall splits
  width = lerp(u[3:5], config.door_width)
  height = lerp(u[5:7], config.door_height)
  door1_y = y2 + jnp.where(u[7] < 0.5, 1.0, -1.0) * lerp(u[8], (1.2, 2.8))
  start2_x = x1 + side * 0.5 * config.wall_thickness
  length2 = jnp.where(side > 0, x1_max - start2_x, start2_x - x0)
  door2 = lerp(u[9], (0.5 * width[1] + 0.6, length2 - 0.5 * width[1] - 0.6))
  p1, p2 = config.inner_wall_prob
  present1 = u[10] < p1
  # The second wall's presence reuses u[10] rescaled: given u[10] < p1, u[10] / p1 is U[0, 1).
  present2 = present1 & (u[10] < p1 * p2)
  return Layout(
      start=jnp.stack([jnp.stack([x1, jnp.asarray(y0, jnp.float32)]), jnp.stack([start2_x, y2])]),
      direction=jnp.stack([jnp.array([0.0, 1.0]), jnp.stack([side, 0.0])]),
      length=jnp.stack([jnp.asarray(y1_max - y0, jnp.float32), length2]),
      door_offset=jnp.stack([door1_y - y0, door2]),
      door_width=width, door_height=height,
      present=jnp.stack([present1, present2]))


def _draw_shapes(config: IndoorConfig) -> dict[str, tuple[int, ...]]:
  shapes = {"layout": (_LAYOUT_DRAWS,), "counts": (len(_PIECES),)}
  for name, *_, count_field in _PIECES:
    shapes[name] = (getattr(config, count_field)[1], config.num_candidates, _PIECE_DRAWS)
  return shapes


def doorways(key: jax.Array, config: IndoorConfig) -> tuple[jax.Array, jax.Array, jax.Array]:
  """The doorways of the scene `generate_indoor(key, config)` builds.

  Returns (centres (2, 2), unit normals through the door (2, 2), present (2,) bool).
  """
  layout = sample_layout(placement.draw_uniforms(key, _draw_shapes(config))["layout"], config)
  centres = layout.start + layout.direction * layout.door_offset[:, None]
  normals = jnp.stack([-layout.direction[:, 1], layout.direction[:, 0]], axis=1)
  return centres, normals, layout.present


def _wall_parts(layout: Layout, config: IndoorConfig):
  """Per inner wall: 3 boxes (two segments, lintel), 2 segment footprints + 1 keep-out, 4 faces."""
  room_height = config.bounds_max[2] - config.bounds_min[2]
  t = config.wall_thickness

  def one(start, direction, length, offset, width, door_height, present):
    normal = jnp.stack([-direction[1], direction[0]])
    yaw = jnp.arctan2(direction[1], direction[0])
    # (2 segments, [s0, s1]) along the wall: before and after the door.
    spans = jnp.stack([jnp.stack([0.0, offset - 0.5 * width]), jnp.stack([offset + 0.5 * width, length])])
    mid = 0.5 * (spans[:, 0] + spans[:, 1])
    seg_len = spans[:, 1] - spans[:, 0]
    seg_xy = start + direction * mid[:, None]
    lintel_xy = start + direction * offset
    box_xy = jnp.concatenate([seg_xy, lintel_xy[None]])
    box_z = jnp.array([0.5 * room_height, 0.5 * room_height, 0.5 * (door_height + room_height)])
    box_size = jnp.stack([jnp.stack([seg_len[0], t, room_height]), jnp.stack([seg_len[1], t, room_height]),
                          jnp.stack([width, t, room_height - door_height])])
    boxes = (jnp.concatenate([box_xy, box_z[:, None]], axis=1), box_size, jnp.full((3,), yaw),
             jnp.full((3,), present))
    seg_fp = placement.Footprints(seg_xy, jnp.stack([0.5 * seg_len, jnp.full((2,), 0.5 * t)], axis=1),
                                  jnp.full((2,), yaw), jnp.zeros((2,)), jnp.full((2,), room_height),
                                  jnp.full((2,), placement.WALL, jnp.int32), jnp.full((2,), present))
    keepout = placement.footprint(lintel_xy, jnp.stack([0.5 * width + 0.2, 0.5 * t + config.door_clearance]),
                                  yaw, 0.0, room_height, placement.KEEPOUT, present)
    fps = jax.tree.map(lambda a, b: jnp.concatenate([a, b[None]]), seg_fp, keepout)
    # Faces: both sides of both segments; p0 is the face's start corner, running along `direction`.
    sides = jnp.array([1.0, -1.0])
    face_p0 = (start[None, None] + direction * spans[:, None, 0:1]
               + sides[None, :, None] * normal * 0.5 * t).reshape(4, 2)
    face_normal = jnp.broadcast_to(sides[None, :, None] * normal, (2, 2, 2)).reshape(4, 2)
    face_len = jnp.repeat(seg_len, 2)
    faces = (face_p0, jnp.broadcast_to(direction, (4, 2)), face_normal, face_len, jnp.full((4,), present))
    return boxes, fps, faces

  return jax.vmap(one)(*layout)


def _outer_faces(lo: jax.Array, hi: jax.Array):
  """The four inner faces of the room walls: (p0 (4, 2), tangent, inward normal, length, mask)."""
  p0 = jnp.stack([lo, jnp.stack([hi[0], lo[1]]), jnp.stack([lo[0], hi[1]]), lo])
  tangent = jnp.array([[0.0, 1.0], [0.0, 1.0], [1.0, 0.0], [1.0, 0.0]])
  normal = jnp.array([[1.0, 0.0], [-1.0, 0.0], [0.0, -1.0], [0.0, 1.0]])
  length = jnp.stack([hi[1] - lo[1], hi[1] - lo[1], hi[0] - lo[0], hi[0] - lo[0]])
  return p0, tangent, normal, length, jnp.ones((4,), bool)


class Piece(NamedTuple):
  """One furniture piece in its own frame: local +x along its width, +y out of its front, back at -y.

  half: (2,) half footprint; z_max: top of the footprint; boxes (centres (nb, 3), sizes (nb, 3), mask (nb,));
  spheres (centres (ns, 3), radii (ns,)); cylinders (centres (nc, 3), radii (nc,), heights (nc,)), all vertical.
  """

  half: jax.Array
  z_min: jax.Array
  z_max: jax.Array
  box_center: jax.Array
  box_size: jax.Array
  box_mask: jax.Array
  sphere_center: jax.Array
  sphere_radius: jax.Array
  cylinder_center: jax.Array
  cylinder_radius: jax.Array
  cylinder_height: jax.Array


_u = placement.lerp


def _no_spheres():
  return jnp.zeros((0, 3)), jnp.zeros((0,))


def _no_cylinders():
  return jnp.zeros((0, 3)), jnp.zeros((0,)), jnp.zeros((0,))


def _no_boxes():
  return jnp.zeros((0, 3)), jnp.zeros((0, 3)), jnp.zeros((0,), bool)


def _boxes(rows):
  """rows: list of (cx, cy, cz, sx, sy, sz) -> (centres, sizes, all-True mask)."""
  array = jnp.stack([jnp.stack([jnp.asarray(v, jnp.float32) for v in row]) for row in rows])
  return array[:, :3], array[:, 3:], jnp.ones((len(rows),), bool)


# Builders: (4,) uniforms and the ceiling height -> Piece.
def _table(u, ceiling):
  p = TABLE
  length, width, height = _u(u[0], p["length"]), _u(u[1], p["width"]), _u(u[2], p["height"])
  leg_h = height - p["top"]
  lx, ly = 0.5 * length - p["inset"] - 0.5 * p["leg"], 0.5 * width - p["inset"] - 0.5 * p["leg"]
  rows = [(0.0, 0.0, height - 0.5 * p["top"], length, width, p["top"])]
  rows += [(sx * lx, sy * ly, 0.5 * leg_h, p["leg"], p["leg"], leg_h) for sx in (-1, 1) for sy in (-1, 1)]
  return Piece(jnp.stack([0.5 * length, 0.5 * width]), jnp.zeros(()), height, *_boxes(rows), *_no_spheres(),
               *_no_cylinders())


def _round_table(u, ceiling):
  p = ROUND_TABLE
  radius, height = _u(u[0], p["radius"]), _u(u[1], p["height"])
  post_h = height - p["top"] - p["foot_height"]
  centres = jnp.stack([jnp.stack([0.0, 0.0, height - 0.5 * p["top"]]),
                       jnp.stack([0.0, 0.0, p["foot_height"] + 0.5 * post_h]),
                       jnp.array([0.0, 0.0, 0.5 * p["foot_height"]])])
  radii = jnp.stack([radius, jnp.asarray(p["post"]), jnp.asarray(p["foot"])])
  heights = jnp.stack([jnp.asarray(p["top"]), post_h, jnp.asarray(p["foot_height"])])
  return Piece(jnp.stack([radius, radius]), jnp.zeros(()), height, *_no_boxes(), *_no_spheres(), centres, radii,
               heights)


def _shelf(u, ceiling):
  p = SHELF
  width, depth, height = _u(u[0], p["width"]), _u(u[1], p["depth"]), _u(u[2], p["height"])
  t, b = p["panel"], p["back"]
  inner = width - 2.0 * t
  rows = [(sx * (0.5 * width - 0.5 * t), 0.0, 0.5 * height, t, depth, height) for sx in (-1, 1)]
  rows.append((0.0, -0.5 * depth + 0.5 * b, 0.5 * height, inner, b, height))
  for i in range(NUM_SHELF_BOARDS):  # bottom board on the floor, top board flush with the sides
    z = 0.5 * t + (height - t) * i / (NUM_SHELF_BOARDS - 1)
    rows.append((0.0, 0.5 * b, z, inner, depth - b, t))
  return Piece(jnp.stack([0.5 * width, 0.5 * depth]), jnp.zeros(()), height, *_boxes(rows), *_no_spheres(),
               *_no_cylinders())


def _sofa(u, ceiling):
  p = SOFA
  width, depth = _u(u[0], p["width"]), _u(u[1], p["depth"])
  seat_depth = depth - p["back_depth"]
  rows = [(0.0, 0.5 * depth - 0.5 * seat_depth, 0.5 * p["seat"], width - 2 * p["arm"], seat_depth, p["seat"]),
          (0.0, -0.5 * depth + 0.5 * p["back_depth"], 0.5 * p["back"], width, p["back_depth"], p["back"])]
  rows += [(sx * (0.5 * width - 0.5 * p["arm"]), 0.5 * p["back_depth"], 0.5 * p["arm_height"], p["arm"],
            seat_depth, p["arm_height"]) for sx in (-1, 1)]
  return Piece(jnp.stack([0.5 * width, 0.5 * depth]), jnp.zeros(()), jnp.asarray(p["back"]), *_boxes(rows),
               *_no_spheres(), *_no_cylinders())


def _bed(u, ceiling):
  p = BED
  width, length = _u(u[0], p["width"]), _u(u[1], p["length"])
  mattress_len = length - p["headboard"]
  rows = [(0.0, 0.5 * length - 0.5 * mattress_len, 0.5 * p["mattress"], width, mattress_len, p["mattress"]),
          (0.0, -0.5 * length + 0.5 * p["headboard"], 0.5 * p["headboard_height"], width, p["headboard"],
           p["headboard_height"])]
  return Piece(jnp.stack([0.5 * width, 0.5 * length]), jnp.zeros(()), jnp.asarray(p["headboard_height"]),
               *_boxes(rows), *_no_spheres(), *_no_cylinders())


def _counter(u, ceiling):
  p = COUNTER
  length = _u(u[0], p["length"])
  depth, cab_depth = p["depth"], p["cabinet_depth"]
  cab_h = ceiling - p["cabinet_bottom"]
  rows = [(0.0, 0.0, 0.5 * p["height"], length, depth, p["height"]),
          (0.0, -0.5 * depth + 0.5 * cab_depth, p["cabinet_bottom"] + 0.5 * cab_h, length, cab_depth, cab_h)]
  centres, sizes, _ = _boxes(rows)
  has_cabinet = u[1] < p["cabinet_prob"]
  mask = jnp.stack([jnp.asarray(True), has_cabinet])
  z_max = jnp.where(has_cabinet, ceiling, p["height"]).astype(jnp.float32)
  return Piece(jnp.stack([0.5 * length, 0.5 * depth]), jnp.zeros(()), z_max, centres, sizes, mask,
               *_no_spheres(), *_no_cylinders())


def _lamp(u, ceiling):
  p = LAMP
  radius, height = _u(u[0], p["radius"]), _u(u[1], p["height"])
  cord_h = ceiling - (height + radius)
  return Piece(jnp.stack([radius, radius]), height - radius, jnp.asarray(ceiling, jnp.float32), *_no_boxes(),
               jnp.stack([jnp.stack([0.0, 0.0, height])]), radius[None],
               jnp.stack([jnp.stack([0.0, 0.0, height + radius + 0.5 * cord_h])]), jnp.asarray([p["cord"]]),
               cord_h[None])


def _pose_on_face(u, piece: Piece, faces):
  """A pose (xy, yaw, valid) from 2 uniforms putting the piece's back against a random active wall face."""
  p0, tangent, normal, length, mask = faces
  # The k-th active face, k uniform among the active ones.
  k = jnp.minimum(jnp.floor(u[0] * jnp.sum(mask)), jnp.sum(mask) - 1)
  f = jnp.argmax(jnp.cumsum(mask) > k)
  width, depth = 2.0 * piece.half[0], 2.0 * piece.half[1]
  s = 0.5 * width + jnp.maximum(length[f] - width, 0.0) * u[1]
  xy = p0[f] + tangent[f] * s + normal[f] * (0.5 * depth + WALL_GAP)
  yaw = jnp.arctan2(-normal[f, 0], normal[f, 1])  # the piece's local +y (its front) along the face normal
  return xy, yaw, mask[f] & (length[f] >= width)


def _pose_free(u, piece: Piece, lo, hi, random_yaw: bool):
  """A pose (xy, yaw, valid) from 3 uniforms anywhere inside the walls; yaw 0 unless `random_yaw` (static)."""
  yaw = placement.lerp(u[0], (-jnp.pi, jnp.pi)) if random_yaw else jnp.zeros(())
  xy = placement.uniform_center_inside(u[1:3], placement.rect_aabb_half(piece.half, yaw), lo, hi)
  return xy, yaw, jnp.asarray(True)


def _to_world(xy, yaw, local):
  """Local (n, 3) points -> world: rotate xy by yaw, translate by xy, keep z."""
  c, s = jnp.cos(yaw), jnp.sin(yaw)
  wx = xy[0] + c * local[:, 0] - s * local[:, 1]
  wy = xy[1] + s * local[:, 0] + c * local[:, 1]
  return jnp.stack([wx, wy, local[:, 2]], axis=1)


# (name, builder, mount, footprint kind, count field). Placement order: big wall pieces first.
_PIECES = (
    ("bed", _bed, "face", placement.HUG, "bed_count"),
    ("counter", _counter, "face", placement.HUG, "counter_count"),
    ("sofa", _sofa, "face", placement.HUG, "sofa_count"),
    ("shelf", _shelf, "face", placement.HUG, "shelf_count"),
    ("table", _table, "free", placement.FREE, "table_count"),
    ("round_table", _round_table, "free_upright", placement.FREE, "round_table_count"),
    ("lamp", _lamp, "free_upright", placement.LAMP, "lamp_count"),
)


def _gap_table(passage):
  """Planar clearance between footprint kinds (rows: the candidate's kind)."""
  g = jnp.zeros((placement.NUM_KINDS, placement.NUM_KINDS))
  floor_pieces = (placement.HUG, placement.FREE)
  for a in floor_pieces:
    for b in floor_pieces:
      g = g.at[a, b].set(passage)
  # Free-standing pieces also keep the passage from walls; wall huggers sit against them.
  return g.at[placement.FREE, placement.WALL].set(passage)


def capacity(config: IndoorConfig) -> tuple[int, int, int]:
  """(boxes, spheres, cylinders) slots of an indoor scene."""
  nb, ns, nc = 4 + 3 * NUM_INNER_WALLS, 0, 0
  for name, builder, *_, count_field in _PIECES:
    piece = jax.eval_shape(lambda: builder(jnp.zeros(4), 1.0))
    cap = getattr(config, count_field)[1]
    nb, ns, nc = nb + cap * piece.box_mask.shape[0], ns + cap * piece.sphere_radius.shape[0], \
        nc + cap * piece.cylinder_radius.shape[0]
  return nb, ns, nc


def generate_indoor(key: jax.Array, config: IndoorConfig) -> scene_lib.Scene:
  """An indoor scene with capacity `capacity(config)` (62, 4, 10 by default)."""
  draws = placement.draw_uniforms(key, _draw_shapes(config))
  ceiling = config.bounds_max[2]
  lo, hi = placement.inner_extent(config.bounds_min, config.bounds_max, config.wall_thickness)
  layout = sample_layout(draws["layout"], config)
  (wb_center, wb_size, wb_yaw, wb_mask), wall_fps, wall_faces = _wall_parts(layout, config)
  faces = tuple(jnp.concatenate([a, b.reshape((-1,) + b.shape[2:])])
                for a, b in zip(_outer_faces(lo, hi), wall_faces))
  inner_fps = jax.tree.map(lambda x: x.reshape((-1,) + x.shape[2:]), wall_fps)
  num_slots = sum(getattr(config, field)[1] for *_, field in _PIECES)
  fixed = jax.tree.map(lambda a, b: jnp.concatenate([a, b]),
                       placement.wall_footprints(config.bounds_min, config.bounds_max), inner_fps)
  placed = jax.tree.map(lambda a, b: jnp.concatenate([a, b]), fixed, placement.empty_footprints(num_slots))
  gap = _gap_table(config.passage)

  wc, ws, wy = placement.wall_boxes(config.bounds_min, config.bounds_max)
  boxes = [(wc, ws, wy, jnp.ones((4,), bool)),
           (wb_center.reshape(-1, 3), wb_size.reshape(-1, 3), wb_yaw.reshape(-1), wb_mask.reshape(-1))]
  spheres, cylinders = [], []
  next_slot = fixed.mask.shape[0]
  for index, (name, builder, mount, kind, count_field) in enumerate(_PIECES):
    lo_count, cap = getattr(config, count_field)
    count = lo_count + jnp.floor(draws["counts"][index] * (cap - lo_count + 1))

    def candidate(u, builder=builder, mount=mount, kind=kind):
      piece = builder(u[:4], ceiling)
      if mount == "face":
        xy, yaw, valid = _pose_on_face(u[4:6], piece, faces)
      else:
        xy, yaw, valid = _pose_free(u[4:7], piece, lo, hi, random_yaw=(mount == "free"))
      fp = placement.footprint(xy, piece.half, yaw, piece.z_min, piece.z_max, kind)
      world = (_to_world(xy, yaw, piece.box_center), piece.box_size, jnp.full(piece.box_mask.shape, yaw),
               piece.box_mask, _to_world(xy, yaw, piece.sphere_center), piece.sphere_radius,
               _to_world(xy, yaw, piece.cylinder_center), piece.cylinder_radius, piece.cylinder_height)
      return fp, world, valid

    placed, world, found = placement.place_slots(draws[name], placed, next_slot, candidate,
                                                 jnp.arange(cap) < count, gap)
    next_slot += cap
    bc, bs, by, bm, sc, sr, cc, cr, ch = world
    flat = lambda x: x.reshape((-1,) + x.shape[2:])
    boxes.append((flat(bc), flat(bs), flat(by), flat(bm & found[:, None])))
    spheres.append((flat(sc), flat(sr), flat(jnp.broadcast_to(found[:, None], sr.shape))))
    cylinders.append((flat(cc), flat(cr), flat(ch), flat(jnp.broadcast_to(found[:, None], cr.shape))))

  cat = lambda parts: [jnp.concatenate(field) for field in zip(*parts)]
  box_center, box_size, box_yaw, box_mask = cat(boxes)
  sphere_center, sphere_radius, sphere_mask = cat(spheres)
  cyl_center, cyl_radius, cyl_height, cyl_mask = cat(cylinders)
  cyl_axis = jnp.broadcast_to(jnp.array([0.0, 0.0, 1.0]), cyl_center.shape)
  scene = scene_lib.Scene(box_center, box_size, box_yaw, box_mask, sphere_center, sphere_radius, sphere_mask,
                          cyl_center, cyl_axis, cyl_radius, cyl_height, cyl_mask,
                          jnp.asarray(config.bounds_min, jnp.float32), jnp.asarray(config.bounds_max, jnp.float32))
  return placement.compact_scene(scene)
