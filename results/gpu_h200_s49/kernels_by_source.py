"""The device kernels of one loop body of an XLA GPU dump (`--xla_dump_to=DIR --xla_dump_hlo_as_text`, the module's
*after_optimizations.txt), each attributed to the innermost frame of the project's code in its metadata: how many
kernels an optimiser iteration launches, and from which function and line.

  python results/gpu_h200_s49/kernels_by_source.py MODULE.txt NAME [rows]

NAME is a computation, or an instruction (a kernel named in a trace, e.g. input_concatenate_fusion.32) whose
computation is meant; `rows` lists every instruction too. Counted are the body's instructions but parameters,
tuples, constants and bitcasts: its fusions (kernels) and a few copies. `kernels_by_source.txt` has session 49's
three bodies.
"""

import collections
import re
import sys

PROJECT_FILES = ("trajopt.py", "trajectory.py", "robot.py", "sdf.py", "geometry.py", "clearance.py")
NOT_KERNELS = ("parameter", "get-tuple-element", "tuple", "constant", "bitcast")


def section(text: str, name: str) -> list[str]:
  return re.search(rf"^{name}\n(.*?)\n\n", text, re.S | re.M).group(1).splitlines()


def frames_of(text: str):
  """A function from a stack frame id to its (file, function, line) chain, innermost first."""
  files = {int(line.split()[0]): line.split('"')[1].split("/")[-1] for line in section(text, "FileNames")}
  functions = {int(line.split()[0]): line.split('"')[1] for line in section(text, "FunctionNames")}
  locations, frames = {}, {}
  for line in section(text, "FileLocations"):
    m = re.match(r"(\d+) \{file_name_id=(\d+) function_name_id=(\d+) line=(\d+)", line)
    locations[int(m.group(1))] = (files[int(m.group(2))], functions[int(m.group(3))], int(m.group(4)))
  for line in section(text, "StackFrames"):
    m = re.match(r"(\d+) \{file_location_id=(\d+)(?: parent_frame_id=(\d+))?", line)
    frames[int(m.group(1))] = (int(m.group(2)), int(m.group(3)) if m.group(3) else None)

  def chain(frame):
    out = []
    while frame in frames:
      location, parent = frames[frame]
      out.append(locations[location])
      if parent == frame:
        break
      frame = parent
    return out
  return chain


def computations(text: str) -> dict[str, list[str]]:
  found, name = {}, None
  for line in text.splitlines():
    m = re.match(r"^(?:ENTRY )?%?([\w.\-]+) .*\{$", line)
    if m and not line.startswith(" "):
      name = m.group(1)
      found[name] = []
    elif line.startswith("}"):
      name = None
    elif name:
      found[name].append(line)
  return found


def main() -> int:
  if len(sys.argv) < 3:
    print(__doc__)
    return 2
  text = open(sys.argv[1]).read()
  chain, bodies, target = frames_of(text), computations(text), sys.argv[2]
  if target not in bodies:
    target = next((n for n, lines in bodies.items() if any(f"%{target} = " in line for line in lines)), None)
    if target is None:
      sys.exit(f"{sys.argv[2]}: neither a computation nor an instruction of {sys.argv[1]}")
  counts, rows = collections.Counter(), []
  for line in bodies[target]:
    m = re.match(r"\s*(?:ROOT )?%([\w.\-]+) = (\S+) ([a-z\-]+)\(", line)
    if not m or m.group(3) in NOT_KERNELS:
      continue
    frame = re.search(r"stack_frame_id=(\d+)", line)
    ours = [f for f in (chain(int(frame.group(1))) if frame else []) if f[0] in PROJECT_FILES]
    key = f"{ours[0][0]}:{ours[0][1]}:{ours[0][2]}" if ours else "(no frame)"
    counts[key] += 1
    rows.append((m.group(1), m.group(3), m.group(2)[:30], key))
  print(target, len(rows), "instructions")
  for key, count in counts.most_common():
    print(f"{count:4d} {key}")
  if len(sys.argv) > 3:
    for row in rows:
      print(*row)
  return 0


if __name__ == "__main__":
  raise SystemExit(main())
