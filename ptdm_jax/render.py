"""Pictures of a scene and the robot moving through it: matplotlib 3-D views and MuJoCo offscreen frames.

Matplotlib (Agg, always available): every surface of a picture, obstacles and robots, is one list of quads
drawn as a single `Poly3DCollection`, so mplot3d depth-sorts them face by face; faces are shaded by a
fixed light. The robot is drawn as its 12 collision spheres and the outline of its base cylinder.
MuJoCo: `scene_mjcf` with the robot, `qpos[:10]` set per frame, rendered offscreen (needs OpenGL).

Walls (`is_wall`: thin, long boxes) are drawn light and nearly transparent so the room's inside shows.
"""

from __future__ import annotations

from typing import Iterable, Iterator

import jax
import jax.numpy as jnp
import matplotlib
import mujoco
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection
from PIL import Image

from ptdm_jax import mjcf
from ptdm_jax import robot as robot_lib
from ptdm_jax import scene as scene_lib

# A box is a wall when its footprint is at most this thin (m) and at least this long (m).
WALL_THICKNESS = 0.15
WALL_LENGTH = 1.0
OBSTACLE_RGBA = (0.42, 0.53, 0.70, 0.8)
WALL_RGBA = (0.82, 0.84, 0.88, 0.12)
FLOOR_RGBA = (0.95, 0.94, 0.91, 1.0)
PATH_RGB = (0.15, 0.35, 0.75)
# Direction towards the light (unit): from above, front left of the default view.
LIGHT = np.array([-0.35, -0.55, 0.76]) / np.linalg.norm([-0.35, -0.55, 0.76])
# Default view: elevation and azimuth (degrees, matplotlib's convention).
ELEVATION, AZIMUTH = 38.0, -60.0

_BOX_FACES = np.array([[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]])
_BOX_CORNERS = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])


def is_wall(size) -> bool:
  """Whether a box of full edges `size` (3,) (m) is drawn as a wall."""
  thin, long = sorted(np.asarray(size, np.float64)[:2])
  return thin <= WALL_THICKNESS and long >= WALL_LENGTH


def box_quads(center, size, yaw) -> np.ndarray:
  """(6, 4, 3) faces of a box: centre (3,), full edges (3,) (m), yaw about +z (rad)."""
  c, s = np.cos(yaw), np.sin(yaw)
  rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
  corners = (_BOX_CORNERS * np.asarray(size)) @ rotation.T + np.asarray(center)
  return corners[_BOX_FACES]


def sphere_quads(center, radius, rings: int = 8, sectors: int = 12) -> np.ndarray:
  """(rings * sectors, 4, 3) latitude-longitude faces of a sphere (the pole faces are triangles)."""
  polar = np.linspace(0.0, np.pi, rings + 1)[:, None]
  azimuth = np.linspace(0.0, 2.0 * np.pi, sectors + 1)[None, :]
  grid = np.stack([np.sin(polar) * np.cos(azimuth), np.sin(polar) * np.sin(azimuth),
                   np.cos(polar) * np.ones_like(azimuth)], axis=-1)
  quads = np.stack([grid[:-1, :-1], grid[:-1, 1:], grid[1:, 1:], grid[1:, :-1]], axis=2)
  return np.asarray(center) + radius * quads.reshape(-1, 4, 3)


def cylinder_quads(center, axis, radius, height, sides: int = 16) -> np.ndarray:
  """(3 * sides, 4, 3) faces of a finite cylinder: sides, then the two caps as fans of (degenerate) quads."""
  a = np.asarray(axis, np.float64) / np.linalg.norm(axis)
  u = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
  u /= np.linalg.norm(u)
  v = np.cross(a, u)
  angle = np.linspace(0.0, 2.0 * np.pi, sides + 1)[:, None]
  ring = radius * (np.cos(angle) * u + np.sin(angle) * v)
  bottom, top = np.asarray(center) - 0.5 * height * a, np.asarray(center) + 0.5 * height * a
  lo, hi = bottom + ring, top + ring
  side = np.stack([lo[:-1], lo[1:], hi[1:], hi[:-1]], axis=1)
  caps = [np.stack([np.broadcast_to(end, (sides, 3)), rim[:-1], rim[1:], rim[1:]], axis=1)
          for end, rim in ((bottom, lo), (top, hi))]
  return np.concatenate([side] + caps)


def shade(quads: np.ndarray, centres: np.ndarray, rgba) -> np.ndarray:
  """(N, 4) colours of faces lit by `LIGHT`: `rgba` (4,) or (N, 4) scaled by 0.4..1 with the outward normal.

  Normals by Newell's method (robust to repeated vertices), turned away from each face's solid centre (N, 3).
  """
  normals = np.cross(quads, np.roll(quads, -1, axis=1)).sum(axis=1)
  outward = np.sign(np.sum(normals * (quads.mean(axis=1) - centres), axis=1, keepdims=True))
  normals = outward * normals / np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
  colours = np.broadcast_to(np.asarray(rgba, np.float64), (len(quads), 4)).copy()
  colours[:, :3] *= (0.7 + 0.3 * normals @ LIGHT)[:, None]
  return colours


def scene_polygons(scene: scene_lib.Scene) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
  """The real obstacles of one scene as (quads (N, 4, 3), face colours (N, 4), edge colours (N, 4))."""
  s = jax.tree.map(np.asarray, scene)
  quads, faces, edges = [], [], []

  def add(q, centre, rgba, edge):
    quads.append(q)
    faces.append(shade(q, np.broadcast_to(centre, (len(q), 3)), rgba))
    edges.append(np.broadcast_to(faces[-1] if edge is None else edge, (len(q), 4)))

  for i in np.nonzero(s.box_mask)[0]:
    wall = is_wall(s.box_size[i])
    add(box_quads(s.box_center[i], s.box_size[i], s.box_yaw[i]), s.box_center[i],
        WALL_RGBA if wall else OBSTACLE_RGBA, (0.45, 0.47, 0.52, 0.35) if wall else (0.15, 0.2, 0.3, 0.6))
  for i in np.nonzero(s.sphere_mask)[0]:
    add(sphere_quads(s.sphere_center[i], s.sphere_radius[i]), s.sphere_center[i], OBSTACLE_RGBA, None)
  for i in np.nonzero(s.cylinder_mask)[0]:
    add(cylinder_quads(s.cylinder_center[i], s.cylinder_axis[i], s.cylinder_radius[i], s.cylinder_height[i]),
        s.cylinder_center[i], OBSTACLE_RGBA, None)
  if not quads:
    return np.zeros((0, 4, 3)), np.zeros((0, 4)), np.zeros((0, 4))
  return np.concatenate(quads), np.concatenate(faces), np.concatenate(edges)


_sphere_centres = jax.jit(robot_lib.sphere_centres)
_UNIT_SPHERE = sphere_quads(np.zeros(3), 1.0, rings=6, sectors=10)


def robot_spheres(states) -> np.ndarray:
  """(T, 12, 3) world collision-sphere centres (m) of states (T, 10)."""
  return np.asarray(_sphere_centres(jnp.asarray(states, jnp.float32)), np.float64)


def robot_polygons(centres: np.ndarray, rgba) -> tuple[np.ndarray, np.ndarray]:
  """One robot's collision spheres, centres (12, 3), as (quads (12 F, 4, 3), shaded colours (12 F, 4))."""
  radii = np.asarray(robot_lib.DDMOMA.sphere_radius)[:, None, None, None]
  quads = (centres[:, None, None, :] + radii * _UNIT_SPHERE[None]).reshape(-1, 4, 3)
  return quads, shade(quads, np.repeat(centres, len(_UNIT_SPHERE), axis=0), rgba)


def base_outline(state, points: int = 32) -> np.ndarray:
  """(2 points + 5, 2, 3) segments outlining the base cylinder of a state: rims, 4 sides, a heading tick."""
  spec = robot_lib.DDMOMA
  x, y, theta = (float(v) for v in np.asarray(state)[:3])
  angle = theta + np.linspace(0.0, 2.0 * np.pi, points + 1)
  rim = np.stack([x + spec.base_radius * np.cos(angle), y + spec.base_radius * np.sin(angle)], axis=1)
  segments = []
  for z in (0.0, spec.base_height):
    ring = np.concatenate([rim, np.full((points + 1, 1), z)], axis=1)
    segments.append(np.stack([ring[:-1], ring[1:]], axis=1))
  sides = rim[:points:points // 4]
  segments.append(np.stack([np.c_[sides, np.zeros(4)], np.c_[sides, np.full(4, spec.base_height)]], axis=1))
  segments.append(np.array([[[x, y, spec.base_height], [*rim[0], spec.base_height]]]))
  return np.concatenate(segments)


class SceneView:
  """A matplotlib 3-D view of one room: robots and paths are drawn on it and cleared, one picture at a time.

  size: figure inches (width, height); dpi: pixels per inch. The picture is `rgb()` or `save(path)`.
  """

  def __init__(self, scene: scene_lib.Scene, size=(9.0, 7.2), dpi: int = 110):
    self.fig = Figure(figsize=size, dpi=dpi)
    FigureCanvasAgg(self.fig)
    self.fig.subplots_adjust(left=0.0, right=1.0, bottom=0.02, top=0.9)
    # mplot3d keeps the axes box square; the artists are not clipped to it, so a wide view fills the figure.
    self.ax = self.fig.add_subplot(projection="3d", computed_zorder=False)
    lo = np.asarray(scene.bounds_min, np.float64)
    hi = np.asarray(scene.bounds_max, np.float64)
    margin = 0.5 * WALL_THICKNESS
    self.ax.set(xlim=(lo[0] - margin, hi[0] + margin), ylim=(lo[1] - margin, hi[1] + margin), zlim=(lo[2], hi[2]),
                xlabel="x (m)", ylabel="y (m)")
    self.ax.set_box_aspect(tuple(hi - lo + np.array([2 * margin, 2 * margin, 0.0])), zoom=1.2)
    self.ax.view_init(elev=ELEVATION, azim=AZIMUTH)
    self.ax.tick_params(labelsize=7, pad=0)
    self.ax.grid(False)
    heights = np.arange(lo[2], hi[2] + 1e-6, 0.5)
    self.ax.set_zticks(heights, [f"{h:g} m" for h in heights])
    for axis in (self.ax.xaxis, self.ax.yaxis, self.ax.zaxis):
      axis.set_pane_color((1.0, 1.0, 1.0, 0.0))
      axis.label.set_size(8)
    floor = np.array([[lo[0], lo[1], lo[2]], [hi[0], lo[1], lo[2]], [hi[0], hi[1], lo[2]], [lo[0], hi[1], lo[2]]])
    self.ax.add_collection3d(Poly3DCollection([floor], facecolors=[FLOOR_RGBA], edgecolors="none", zorder=0,
                                              clip_on=False))
    self.scene = scene_polygons(scene)
    self._shown: list = []
    self._texts: list = []

  def path(self, states, rgb=PATH_RGB, alpha: float = 1.0, width: float = 1.6, keep: bool = True) -> None:
    """Draws the base path of states (T, 10) on the floor; keep=False: removed by the next `clear`."""
    states = np.asarray(states)
    (line,) = self.ax.plot(states[:, 0], states[:, 1], np.full(len(states), 0.01), color=rgb, alpha=alpha,
                           lw=width, zorder=1, clip_on=False)
    if not keep:
      self._shown.append(line)

  def mark(self, state, marker: str, rgb, label: str) -> None:
    """A floor marker (kept) at a state's base position, with a legend label."""
    self.ax.plot([state[0]], [state[1]], [0.01], marker, color=rgb, ms=9, mec="k", mew=0.6, linestyle="none",
                 zorder=4, clip_on=False, label=label)

  def clear(self) -> None:
    """Removes the robots and the paths drawn with keep=False."""
    for artist in self._shown:
      artist.remove()
    self._shown = []

  def show(self, states, colours) -> None:
    """Draws the obstacles and one robot per state (T, 10), colour (T, 4) RGBA each, until `clear`."""
    quads, faces, edges = self.scene
    parts_q, parts_f, parts_e = [quads], [faces], [edges]
    segments, segment_colours = [], []
    for centres, state, rgba in zip(robot_spheres(states), np.asarray(states), colours):
      q, f = robot_polygons(centres, rgba)
      parts_q.append(q), parts_f.append(f), parts_e.append(f)
      outline = base_outline(state)
      segments.append(outline)
      segment_colours.append(np.broadcast_to(np.asarray(rgba) * (0.7, 0.7, 0.7, 1.0), (len(outline), 4)))
    surfaces = Poly3DCollection(np.concatenate(parts_q), facecolors=np.concatenate(parts_f),
                                edgecolors=np.concatenate(parts_e), linewidths=0.25, zorder=2, clip_on=False)
    lines = Line3DCollection(np.concatenate(segments), colors=np.concatenate(segment_colours), linewidths=1.1,
                             zorder=3, clip_on=False)
    self.ax.add_collection3d(surfaces)
    self.ax.add_collection3d(lines)
    self._shown += [surfaces, lines]

  def title(self, text: str, note: str = "") -> None:
    """Sets the title (above) and a small note (bottom left)."""
    for artist in self._texts:
      artist.remove()
    self._texts = [self.fig.text(0.5, 0.97, text, ha="center", va="top", fontsize=11)]
    if note:
      self._texts.append(self.fig.text(0.01, 0.01, note, ha="left", va="bottom", fontsize=7.5, color="0.3"))

  def legend(self) -> None:
    """Shows the markers' labels (upper right)."""
    self.ax.legend(loc="upper right", fontsize=8, frameon=False)

  def rgb(self) -> np.ndarray:
    """(H, W, 3) uint8 picture."""
    self.fig.canvas.draw()
    return np.asarray(self.fig.canvas.buffer_rgba())[..., :3].copy()

  def save(self, path: str) -> None:
    """Writes the picture (PNG by the file name's extension)."""
    self.fig.savefig(path)


def key_frames(num: int, count: int) -> np.ndarray:
  """(min(num, count),) indices evenly spaced in [0, num - 1], first and last included (count >= 1)."""
  if count == 1:
    return np.array([num - 1])
  return np.unique(np.round(np.linspace(0, num - 1, min(num, count))).astype(int))


def shades(count: int, cmap: str = "Oranges") -> np.ndarray:
  """(count, 4) RGBA from light to dark (earlier to later key frames)."""
  return matplotlib.colormaps[cmap](np.linspace(0.4, 0.95, count) if count > 1 else [0.8])


class MujocoFrames:
  """MuJoCo offscreen renderer of one scene with the robot (`mjcf.scene_mjcf`); raises if OpenGL is missing.

  Collision spheres (geom group 3) are shown with the visual geoms; walls are made transparent.
  Use as a context manager so the OpenGL context is freed.
  """

  def __init__(self, scene: scene_lib.Scene, width: int = 640, height: int = 480):
    self.model = mujoco.MjModel.from_xml_string(mjcf.scene_mjcf(scene))
    self.model.vis.global_.offwidth, self.model.vis.global_.offheight = width, height
    sizes, masks = np.asarray(scene.box_size), np.asarray(scene.box_mask)
    for i in np.nonzero(masks)[0]:
      if is_wall(sizes[i]):
        self.model.geom_rgba[mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, f"box_{i}"), 3] = 0.2
    self.data = mujoco.MjData(self.model)
    self.renderer = mujoco.Renderer(self.model, height, width)
    lo, hi = np.asarray(scene.bounds_min, np.float64), np.asarray(scene.bounds_max, np.float64)
    self.camera = mujoco.MjvCamera()
    self.camera.lookat[:] = 0.5 * (lo + hi) * (1.0, 1.0, 0.0)
    self.camera.distance = 1.1 * float(np.linalg.norm(hi[:2] - lo[:2]))
    self.camera.azimuth, self.camera.elevation = AZIMUTH + 180.0, -ELEVATION
    self.option = mujoco.MjvOption()
    self.option.geomgroup[mjcf.COLLISION_GROUP] = 1

  def frames(self, states: Iterable) -> Iterator[np.ndarray]:
    """(H, W, 3) uint8 pictures, one per state (10,)."""
    for state in states:
      self.data.qpos[:robot_lib.STATE_DIM] = state
      mujoco.mj_forward(self.model, self.data)
      self.renderer.update_scene(self.data, camera=self.camera, scene_option=self.option)
      yield self.renderer.render()

  def __enter__(self):
    return self

  def __exit__(self, *exc):
    self.renderer.close()


def write_gif(path: str, frames: Iterable[np.ndarray], fps: float) -> int:
  """Writes RGB frames (H, W, 3) uint8 as a looping GIF with Pillow (what matplotlib's PillowWriter uses).

  Returns the number of frames.
  """
  images = [Image.fromarray(frame).quantize(256, method=Image.Quantize.FASTOCTREE) for frame in frames]
  images[0].save(path, save_all=True, append_images=images[1:], duration=round(1000.0 / fps), loop=0)
  return len(images)
