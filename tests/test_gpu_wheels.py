"""The slimmed GPU wheels: unused files leave the archive and its RECORD, everything else stays byte for byte."""
import zipfile

from experiments import gpu_wheels

FILES = {"mujoco/__init__.py": b"import os\n", "mujoco/libmujoco.so": b"\x7fELF" * 100,
         "mujoco/experimental/studio/web.wasm": b"w" * 1000, "mujoco/_render_filament.so": b"f" * 1000,
         "mujoco/mjx/test_data/hand.png": b"p" * 1000}


def test_slim_drops_unused_files_and_their_record_rows(tmp_path):
  wheel = tmp_path / "mujoco-0-py3-none-any.whl"
  record = "".join(f"{name},sha256=x,{len(data)}\n" for name, data in FILES.items()) + "mujoco-0.dist-info/RECORD,,\n"
  with zipfile.ZipFile(wheel, "w") as z:
    for name, data in FILES.items():
      z.writestr(name, data)
    z.writestr("mujoco-0.dist-info/RECORD", record)
  assert gpu_wheels.slim(str(wheel)) > 0
  with zipfile.ZipFile(wheel) as z:
    kept = {name: z.read(name) for name in z.namelist()}
  assert set(kept) == {"mujoco/__init__.py", "mujoco/libmujoco.so", "mujoco-0.dist-info/RECORD"}
  assert all(kept[name] == FILES[name] for name in kept if not name.endswith("RECORD"))
  rows = [row.split(",")[0] for row in kept["mujoco-0.dist-info/RECORD"].decode().splitlines()]
  assert rows == ["mujoco/__init__.py", "mujoco/libmujoco.so", "mujoco-0.dist-info/RECORD"]
  assert gpu_wheels.slim(str(wheel)) == 0  # nothing left to drop: the file is not rewritten
