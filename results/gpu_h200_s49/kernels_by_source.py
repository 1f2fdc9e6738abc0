"""The device kernels of one loop body of an XLA GPU dump (`--xla_dump_to=DIR --xla_dump_hlo_as_text`, the module's
*after_optimizations.txt), each attributed to the innermost frame of the project's code in its metadata: how many
kernels an optimiser iteration launches, and from which function and line.

  python results/gpu_h200_s49/kernels_by_source.py MODULE.txt NAME [rows]

NAME is a computation, or an instruction (a kernel named in a trace, e.g. input_concatenate_fusion.32) whose
computation is meant; `rows` lists every kernel too. `kernels_by_source.txt` has session 49's three bodies.
"""
import collections
import re
import sys

text = open(sys.argv[1]).read()
section = lambda name: re.search(rf'^{name}\n(.*?)\n\n', text, re.S | re.M).group(1).splitlines()
files = {int(l.split()[0]): l.split('"')[1].split('/')[-1] for l in section('FileNames')}
funcs = {int(l.split()[0]): l.split('"')[1] for l in section('FunctionNames')}
locs = {}
for l in section('FileLocations'):
  m = re.match(r'(\d+) \{file_name_id=(\d+) function_name_id=(\d+) line=(\d+)', l)
  locs[int(m.group(1))] = (files[int(m.group(2))], funcs[int(m.group(3))], int(m.group(4)))
frames = {}
for l in section('StackFrames'):
  m = re.match(r'(\d+) \{file_location_id=(\d+)(?: parent_frame_id=(\d+))?', l)
  frames[int(m.group(1))] = (int(m.group(2)), int(m.group(3)) if m.group(3) else None)
def chain(fid):
  out = []
  while fid and fid in frames:
    loc, parent = frames[fid]
    out.append(locs[loc])
    if parent == fid: break
    fid = parent
  return out  # innermost first
comps, name = {}, None
for line in text.splitlines():
  m = re.match(r'^(?:ENTRY )?%?([\w.\-]+) .*\{$', line)
  if m and not line.startswith(' '): name = m.group(1); comps[name] = []
  elif line.startswith('}'): name = None
  elif name: comps[name].append(line)
target = sys.argv[2]
if target not in comps:  # the body of the while loop whose body holds this instruction
  target = next(n for n, ls in comps.items() if any(f'%{target} = ' in l for l in ls))
counts, rows = collections.Counter(), []
for l in comps[target]:
  m = re.match(r'\s*(?:ROOT )?%([\w.\-]+) = (\S+) ([a-z\-]+)\(', l)
  if not m or m.group(3) in ('parameter', 'get-tuple-element', 'tuple', 'constant', 'bitcast'): continue
  f = re.search(r'stack_frame_id=(\d+)', l)
  c = chain(int(f.group(1))) if f else []
  inner = next((x for x in c if x[0] in ('trajopt.py', 'trajectory.py', 'robot.py', 'sdf.py', 'geometry.py', 'clearance.py')), None)
  key = f"{inner[0]}:{inner[1]}:{inner[2]}" if inner else '(no frame)'
  counts[key] += 1
  rows.append((m.group(1), m.group(3), m.group(2)[:30], key))
print(target, len(rows), 'instructions')
for k, v in counts.most_common(): print(f"{v:4d} {k}")
if len(sys.argv) > 3:
  for r in rows: print(*r)
