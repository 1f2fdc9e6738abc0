"""Fetch the Python 3.12 wheels the GPU machine lacks into .whl/, slimmed so that they travel with a device call.

  python -m experiments.gpu_wheels            # -> .whl/ (git-ignored), ~10 MiB instead of 33

A device call carries at most 64 MiB: the tracked files (the shipped models among them) plus these wheels. The
MuJoCo wheels spend ~70 % of their bytes on what a headless referee never loads: the interactive studio and its web
client, the Filament renderer, and MJX's own test models. Those files are dropped from the archives (and from
their RECORD, so that pip installs the rest as usual); `import mujoco, mujoco.mjx` and the engine need none of them.
"""

import argparse
import os
import subprocess
import sys
import zipfile

WHEELS = ("mujoco==3.17.0", "mujoco-mjx==3.17.0", "trimesh", "ml-collections", "absl-py", "etils")
PLATFORMS = ("manylinux_2_28_x86_64", "manylinux2014_x86_64", "manylinux_2_17_x86_64")
UNUSED = ("mujoco/experimental/", "mujoco/_render_filament", "mujoco/mjx/test_data/")


def slim(path: str) -> int:
  """Rewrites one wheel without the UNUSED files; returns the bytes saved."""
  before = os.path.getsize(path)
  with zipfile.ZipFile(path) as source:
    kept = [info for info in source.infolist() if not info.filename.startswith(UNUSED)]
    if len(kept) == len(source.infolist()):
      return 0
    names = {info.filename for info in kept}
    temp = path + ".tmp"
    try:
      with zipfile.ZipFile(temp, "w") as target:
        for info in kept:  # each entry keeps its own compression
          data = source.read(info)
          if info.filename.endswith(".dist-info/RECORD"):
            rows = [row for row in data.decode().splitlines() if row.split(",", 1)[0] in names]
            data = ("\n".join(rows) + "\n").encode()
          target.writestr(info, data)
    except BaseException:  # no half-written archive left beside the wheel
      if os.path.exists(temp):
        os.remove(temp)
      raise
  os.replace(temp, path)
  return before - os.path.getsize(path)


def main(argv: list[str] | None = None) -> int:
  parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
  parser.add_argument("--out", default=".whl", help="folder for the wheels (default: .whl)")
  args = parser.parse_args(argv)
  platforms = [arg for platform in PLATFORMS for arg in ("--platform", platform)]
  subprocess.run([sys.executable, "-m", "pip", "download", "-q", "--only-binary=:all:", "--python-version", "3.12",
                  *platforms, "--no-deps", "-d", args.out, *WHEELS], check=True)
  for name in sorted(os.listdir(args.out)):
    if name.startswith("mujoco") and name.endswith(".whl"):
      saved = slim(os.path.join(args.out, name))
      print(f"{name}: {saved / 2**20:.1f} MiB dropped")
  total = sum(os.path.getsize(os.path.join(args.out, name)) for name in os.listdir(args.out) if name.endswith(".whl"))
  print(f"{args.out}: {total / 2**20:.1f} MiB of wheels")
  return 0


if __name__ == "__main__":
  sys.exit(main())
