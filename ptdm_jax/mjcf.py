"""MJCF (MuJoCo XML) generated from the robot constants and from scenes.

Every number comes from `robot.RobotSpec` or the `Scene`; nothing is retyped here. The robot model:

- body "base" carries the joints slide "base_x" (axis 1 0 0), slide "base_y" (0 1 0), hinge "base_yaw"
  (0 0 1), then the arm's hinges "joint1".."joint7" follow in the link bodies, so `qpos[:10]` is the
  state `[x, y, theta, q1..q7]`;
- collision geoms: the 12 spheres "arm_sphere_0".."arm_sphere_11" (their `geom_xpos` equals
  `robot.sphere_centres(state)`) and "base_cylinder" (radius base_radius, z from 0 to base_height);
- "chassis_keepout": the column the arm may not enter (self-collision), used only through explicit
  <pair>s; the sphere-sphere self-collision pairs are <pair>s too;
- visual geoms (chassis box, link capsules) with contype = conaffinity = 0.

Collision bits: robot geoms have contype ROBOT_BIT and conaffinity SCENE_BIT, obstacles the reverse, so
MuJoCo generates robot-obstacle pairs but neither robot-robot nor obstacle-obstacle ones.

Run `python -m ptdm_jax.mjcf` to regenerate `assets/ddmoma.xml`.
"""

from __future__ import annotations

import pathlib

import numpy as np

from ptdm_jax import robot as robot_lib
from ptdm_jax import scene as scene_lib

ASSET_PATH = pathlib.Path(__file__).resolve().parents[1] / "assets" / "ddmoma.xml"

ROBOT_BIT = 1
SCENE_BIT = 2
# Geom groups (viewer toggles): visuals in 1, obstacles in 2, robot collision geoms in 3.
VISUAL_GROUP, SCENE_GROUP, COLLISION_GROUP = 1, 2, 3
# Drawing only: the radius of the link capsules and the colours.
VISUAL_LINK_RADIUS = 0.035
_RGBA_CHASSIS = (0.25, 0.25, 0.3, 1.0)
_RGBA_LINK = (0.8, 0.8, 0.85, 1.0)
_RGBA_COLLISION = (0.9, 0.3, 0.2, 0.3)
_RGBA_OBSTACLE = (0.55, 0.6, 0.7, 1.0)

BASE_JOINTS = ("base_x", "base_y", "base_yaw")


def sphere_name(i: int) -> str:
  return f"arm_sphere_{i}"


def joint_name(i: int) -> str:
  """Arm joint i = 1..7."""
  return f"joint{i}"


def _num(x) -> str:
  # repr of a Python float is the shortest string that reads back to the same double.
  value = float(x)
  if value.is_integer() and abs(value) < 1e15:
    return str(int(value))
  return repr(value)


def _vec(values) -> str:
  return " ".join(_num(v) for v in np.asarray(values, dtype=np.float64).reshape(-1))


def yaw_quat(yaw, xp=np):
  """(w, x, y, z) quaternion of a rotation by `yaw` about +z; `xp` is numpy (MJCF text) or jax.numpy (MJX)."""
  zero = xp.zeros_like(yaw)
  return xp.stack([xp.cos(0.5 * yaw), zero, zero, xp.sin(0.5 * yaw)])


def axis_quat(axis, xp=np):
  """(w, x, y, z) quaternion turning +z onto `axis` (shortest arc); `xp` as in `yaw_quat`.

  A cylinder is symmetric under flipping its axis, so an axis with negative z is flipped first and the
  formula never meets its singularity at -z.
  """
  a = xp.asarray(axis)
  a = a / xp.linalg.norm(a)
  a = xp.where(a[2] < 0.0, -a, a)
  q = xp.stack([1.0 + a[2], -a[1], a[0], xp.zeros_like(a[0])])
  return q / xp.linalg.norm(q)


def chassis_keepout(robot: robot_lib.RobotSpec = robot_lib.DDMOMA) -> tuple[float, float]:
  """(bottom, top) heights of the column, of radius base_radius, that arm spheres may not enter.

  Top: base_height + chassis_margin. The column continues downwards past anything the arm can reach
  (twice the arm's reach below the mount), so "inside the column" means what the
  reference rule says: below the chassis top while within base_radius of the base axis in xy.
  """
  top = robot.base_height + robot.chassis_margin
  starts = np.concatenate([[0.0], np.cumsum(robot.segment_lengths)])
  # Farthest any sphere surface gets from the mount: its segment start, offset and radius.
  reach = max(starts[seg] + off + r for seg, off, r in
              zip(robot.sphere_segment, robot.sphere_offset, robot.sphere_radius))
  return robot.mount_height - 2.0 * reach, top


def _attrs(**kwargs) -> str:
  parts = []
  for key, value in kwargs.items():
    if value is None:
      continue
    if isinstance(value, str):
      text = value
    elif isinstance(value, (int, np.integer)) and not isinstance(value, bool):
      text = str(int(value))
    elif np.ndim(value) == 0:
      text = _num(value)
    else:
      text = _vec(value)
    parts.append(f'{key}="{text}"')
  return " ".join(parts)


def geom_xml(**kwargs) -> str:
  """One <geom .../> element; arrays become space-separated lists, None drops the attribute."""
  return f"<geom {_attrs(**kwargs)}/>"


def square_name(name: str, j: int) -> str:
  """Name of square prism j of the cylinder geom `name` (see `square_prism_yaws`)."""
  return f"{name}_square_{j}"


def square_prism_yaws(sides: int) -> np.ndarray:
  """Yaws (rad) of the sides / 4 square prisms whose intersection is the regular `sides`-gon prism.

  A square turned by j 2 pi / sides, j < sides / 4, has flats facing j 2 pi / sides + m pi / 2; together they
  face every multiple of 2 pi / sides, which makes the intersection the regular polygon circumscribed about
  the circle that each square circumscribes.
  """
  if sides % 4 or sides < 8:
    raise ValueError(f"sides: expected a multiple of 4, at least 8, got {sides}")
  return 2.0 * np.pi * np.arange(sides // 4) / sides


def _upright_cylinder_geom(name: str, radius: float, bottom: float, top: float, squares: int,
                           **bits) -> list[str]:
  """A vertical cylinder from z = bottom to z = top: one native geom, or (squares = sides > 0) a native
  pose-only geom plus the square prisms ("<name>_square_j") whose intersection circumscribes it."""
  centre = (0.0, 0.0, 0.5 * (bottom + top))
  size = (radius, 0.5 * (top - bottom))
  if not squares:
    return [geom_xml(name=name, type="cylinder", size=size, pos=centre, **bits)]
  pose_only = {**bits, "contype": 0, "conaffinity": 0}
  lines = [geom_xml(name=name, type="cylinder", size=size, pos=centre, **pose_only)]
  for j, yaw in enumerate(square_prism_yaws(squares)):
    lines.append(geom_xml(name=square_name(name, j), type="box", size=(radius, radius, size[1]), pos=centre,
                          quat=yaw_quat(float(yaw)), **bits))
  return lines


def robot_worldbody(robot: robot_lib.RobotSpec = robot_lib.DDMOMA, squares: int = 0,
                    base_bits: tuple[int, int] | None = None, indent: int = 4) -> str:
  """The robot's body tree as MJCF lines (to go inside <worldbody>).

  squares: 0 for native cylinders (base, keep-out); a multiple of 4 for the MJX referee, which stands the
  base and keep-out in by square prisms intersecting to that polygon (see ptdm_jax.validate).
  base_bits: (contype, conaffinity) of the base's collision geoms instead of the robot's (ROBOT_BIT, SCENE_BIT).
  """
  collision = dict(contype=ROBOT_BIT, conaffinity=SCENE_BIT, group=COLLISION_GROUP, rgba=_RGBA_COLLISION)
  base_collision = dict(collision)
  if base_bits is not None:
    base_collision.update(contype=base_bits[0], conaffinity=base_bits[1])
  visual = dict(contype=0, conaffinity=0, group=VISUAL_GROUP)
  lines = []

  def add(depth, text):
    lines.append(" " * (indent + 2 * depth) + text)

  add(0, '<body name="base">')
  add(1, f'<joint {_attrs(name=BASE_JOINTS[0], type="slide", axis=(1, 0, 0))}/>')
  add(1, f'<joint {_attrs(name=BASE_JOINTS[1], type="slide", axis=(0, 1, 0))}/>')
  add(1, f'<joint {_attrs(name=BASE_JOINTS[2], type="hinge", axis=(0, 0, 1))}/>')
  for line in _upright_cylinder_geom("base_cylinder", robot.base_radius, 0.0, robot.base_height, squares,
                                    **base_collision):
    add(1, line)
  bottom, top = chassis_keepout(robot)
  # Collides only through the explicit self-collision pairs.
  for line in _upright_cylinder_geom("chassis_keepout", robot.base_radius, bottom, top, squares,
                                     contype=0, conaffinity=0, group=4, rgba=(0.2, 0.6, 0.9, 0.15)):
    add(1, line)
  chassis = np.asarray(robot.chassis_size)
  add(1, geom_xml(name="chassis", type="box", size=0.5 * chassis, pos=(0.0, 0.0, 0.5 * chassis[2]),
               rgba=_RGBA_CHASSIS, **visual))
  # Link i holds segment i; link 0 is the mount frame, link i >= 1 starts at joint i.
  mount = np.array([0.0, 0.0, robot.chassis_size[2]]) + np.asarray(robot.mount_offset)
  depth = 1
  for i, length in enumerate(robot.segment_lengths):
    pos = mount if i == 0 else (0.0, 0.0, robot.segment_lengths[i - 1])
    quat = yaw_quat(float(robot.mount_yaw)) if i == 0 else None
    add(depth, f'<body {_attrs(name=f"link{i}", pos=pos, quat=quat)}>')
    depth += 1
    if i > 0:
      j = i - 1
      limit = robot.joint_limits[j]
      add(depth, f'<joint {_attrs(name=joint_name(i), type="hinge", axis=_axis_vector(robot.joint_axes[j]))} '
                 f'{_attrs(range=(-limit, limit), limited="true")}/>')
    add(depth, geom_xml(name=f"link{i}_visual", type="capsule", fromto=(0.0, 0.0, 0.0, 0.0, 0.0, length),
                     size=VISUAL_LINK_RADIUS, rgba=_RGBA_LINK, **visual))
    for k, segment in enumerate(robot.sphere_segment):
      if segment == i:
        add(depth, geom_xml(name=sphere_name(k), type="sphere", size=robot.sphere_radius[k],
                         pos=(0.0, 0.0, robot.sphere_offset[k]), **collision))
  for d in range(depth - 1, -1, -1):
    add(d, "</body>")
  return "\n".join(lines)


def _axis_vector(axis: str) -> tuple[int, int, int]:
  return {"x": (1, 0, 0), "y": (0, 1, 0), "z": (0, 0, 1)}[axis]


def robot_contact(robot: robot_lib.RobotSpec = robot_lib.DDMOMA, squares: int = 0, indent: int = 4) -> str:
  """Explicit self-collision <pair>s: sphere pairs (i, j > i + 1) and chassis-checked spheres vs the keep-out
  (vs each of its square prisms when `squares`)."""
  pad = " " * indent
  lines = [f'{pad}<pair geom1="{sphere_name(i)}" geom2="{sphere_name(j)}"/>'
           for i, j in robot.self_collision_pairs]
  keepout = (["chassis_keepout"] if not squares else
             [square_name("chassis_keepout", j) for j in range(len(square_prism_yaws(squares)))])
  lines += [f'{pad}<pair geom1="{sphere_name(k)}" geom2="{name}"/>'
            for k in range(robot.first_chassis_checked_sphere, len(robot.sphere_radius)) for name in keepout]
  return "\n".join(lines)


def document(name: str, worldbody: str, contact: str = "", asset: str = "", keyframe: str = "") -> str:
  parts = [f'<mujoco model="{name}">',
           '  <compiler angle="radian" autolimits="true"/>',
           '  <option gravity="0 0 0"/>']
  if asset:
    parts += ["  <asset>", asset, "  </asset>"]
  parts += ["  <worldbody>",
            '    <light name="sun" pos="0 0 4" dir="0 0 -1" directional="true"/>',
            worldbody, "  </worldbody>"]
  if contact:
    parts += ["  <contact>", contact, "  </contact>"]
  if keyframe:
    parts += ["  <keyframe>", keyframe, "  </keyframe>"]
  parts.append("</mujoco>")
  return "\n".join(parts) + "\n"


def robot_mjcf(robot: robot_lib.RobotSpec = robot_lib.DDMOMA) -> str:
  """A complete, loadable MJCF of the robot alone (what `assets/ddmoma.xml` holds)."""
  return document("ddmoma", robot_worldbody(robot), robot_contact(robot))


def write_robot_asset(path: str | pathlib.Path = ASSET_PATH,
                      robot: robot_lib.RobotSpec = robot_lib.DDMOMA) -> pathlib.Path:
  """Writes `robot_mjcf(robot)` to `path` (default: the shipped asset) and returns the path."""
  path = pathlib.Path(path)
  path.parent.mkdir(parents=True, exist_ok=True)
  path.write_text(robot_mjcf(robot))
  return path


def _host_scene(scene: scene_lib.Scene) -> dict[str, np.ndarray]:
  fields = {name: np.asarray(getattr(scene, name)) for name in scene.__dataclass_fields__}
  if fields["box_mask"].ndim != 1:
    raise ValueError(f"scene: expected one scene, got a batch with shape {fields['box_mask'].shape[:-1]}")
  for name, value in fields.items():
    if value.dtype != bool and not np.all(np.isfinite(value)):
      raise ValueError(f"scene.{name}: contains NaN or infinity")
  return fields


def obstacle_geoms(scene: scene_lib.Scene, indent: int = 4) -> str:
  """The scene's real (unmasked) primitives as static world geoms "box_i", "sphere_i", "cylinder_i" (slot i)."""
  s = _host_scene(scene)
  bits = dict(contype=SCENE_BIT, conaffinity=ROBOT_BIT, group=SCENE_GROUP, rgba=_RGBA_OBSTACLE)
  pad = " " * indent
  lines = []
  for i in np.nonzero(s["box_mask"])[0]:
    lines.append(pad + geom_xml(name=f"box_{i}", type="box", pos=s["box_center"][i], size=0.5 * s["box_size"][i],
                             quat=yaw_quat(float(s["box_yaw"][i])), **bits))
  for i in np.nonzero(s["sphere_mask"])[0]:
    lines.append(pad + geom_xml(name=f"sphere_{i}", type="sphere", pos=s["sphere_center"][i],
                             size=s["sphere_radius"][i], **bits))
  for i in np.nonzero(s["cylinder_mask"])[0]:
    lines.append(pad + geom_xml(name=f"cylinder_{i}", type="cylinder", pos=s["cylinder_center"][i],
                             size=(s["cylinder_radius"][i], 0.5 * s["cylinder_height"][i]),
                             quat=axis_quat(np.asarray(s["cylinder_axis"][i], np.float64)), **bits))
  return "\n".join(lines)


def _floor_geom(scene: dict[str, np.ndarray], indent: int = 4) -> str:
  # Drawing only: the scene's floor is not an obstacle (the SDF has none either).
  lo, hi = scene["bounds_min"], scene["bounds_max"]
  centre = (0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), lo[2])
  half = (0.5 * (hi[0] - lo[0]), 0.5 * (hi[1] - lo[1]), 0.05)
  return " " * indent + geom_xml(name="floor", type="plane", pos=centre, size=half, contype=0, conaffinity=0,
                              group=0, rgba=(0.9, 0.9, 0.9, 1.0))


def scene_mjcf(scene: scene_lib.Scene, robot: bool = True,
               spec: robot_lib.RobotSpec = robot_lib.DDMOMA, state=None, name: str = "ptdm_scene") -> str:
  """A complete, loadable MJCF of one scene's obstacles (static geoms), optionally with the robot.

  Boxes keep their yaw, cylinders their tilt (as a quaternion turning +z onto the axis). With `state`
  (10 numbers, needs robot=True) a keyframe "state" holds it as qpos.
  """
  host = _host_scene(scene)
  worldbody = [_floor_geom(host), obstacle_geoms(scene)]
  contact, keyframe = "", ""
  if robot:
    worldbody.append(robot_worldbody(spec))
    contact = robot_contact(spec)
  if state is not None:
    if not robot:
      raise ValueError("state: given but robot=False")
    qpos = robot_lib.check_state(state, "state", spec)
    keyframe = f'    <key name="state" qpos="{_vec(qpos)}"/>'
  return document(name, "\n".join(line for line in worldbody if line), contact, keyframe=keyframe)


if __name__ == "__main__":
  print(f"wrote {write_robot_asset()}")
