"""Running in_blender.py commands in the bpy test environment (see test_blender.py)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CHILD = Path(__file__).with_name("in_blender.py")
#: Seconds one Blender process may take (the first one compiles keyposes' kernels).
TIMEOUT = 900


def blender_python():
    path = os.environ.get("KEYPOSES_BLENDER_PYTHON")
    if not path:
        pytest.skip("KEYPOSES_BLENDER_PYTHON is not set (make the bpy environment with "
                    "`bash blender/make_venv.sh`; .ci/run runs these tests)")
    if not Path(path).exists():
        pytest.fail(f"KEYPOSES_BLENDER_PYTHON={path} does not exist")
    return path


def run_in_blender(command, *args, tmp_path, dev=True, env=None):
    """Run one in_blender.py command in a fresh Blender process; its JSON result.

    ``dev``: keyposes and the add-on come from this checkout (src/, blender/); otherwise
    from nothing but what the process installs itself (the packaged extension).
    """
    out = tmp_path / f"{command}.json"
    child_env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    child_env["NUMBA_CACHE_DIR"] = str(ROOT / ".venv-blender-numba-cache")
    child_env.setdefault("BLENDER_USER_RESOURCES", str(tmp_path / "blender-user"))
    if dev:
        child_env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src"), str(ROOT / "blender")])
    child_env.update(env or {})
    proc = subprocess.run(
        [blender_python(), str(CHILD), command, str(out), *map(str, args)],
        env=child_env, cwd=tmp_path, capture_output=True, text=True, timeout=TIMEOUT,
    )
    if proc.returncode != 0:
        pytest.fail(f"in_blender.py {command} failed (exit {proc.returncode}):\n"
                    f"{proc.stdout[-3000:]}\n{proc.stderr[-6000:]}")
    return json.loads(out.read_text())


def keyposes_cli(*args):
    """Run the keyposes command line of this checkout (the main environment)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    return subprocess.run([sys.executable, "-m", "keyposes", *map(str, args)], env=env,
                          capture_output=True, text=True, timeout=600, check=True)
