"""The .glb files keyposes writes, opened by the real Blender glTF importer (``bpy`` 4.5).

Issue 24: Blender's importer ignores CUBICSPLINE tangents (it keeps the key values and gives
them automatic handles), so a cubic glb plays differently in Blender from what ``reduce``
reports; ``interpolation="linear"`` (LINEAR samplers at every frame) plays the reported
motion there too. Skipped unless KEYPOSES_BLENDER_PYTHON names a Python with ``bpy``.
"""

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from blender_env import TIMEOUT, blender_python

import keyposes

pytest.importorskip("pygltflib")
from keyposes.io.gltf import write_gltf  # noqa: E402

CHILD = Path(__file__).with_name("glb_in_blender.py")


def blender_heads(glb, fps, n_frames, tmp_path):
    """Bone names and world heads in glTF's axes (Y up) after Blender imports `glb`."""
    out = tmp_path / (Path(glb).stem + ".npz")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env.setdefault("BLENDER_USER_RESOURCES", str(tmp_path / "blender-user"))
    proc = subprocess.run([blender_python(), str(CHILD), str(glb), repr(fps), str(n_frames),
                           str(out)], env=env, cwd=tmp_path, capture_output=True, text=True,
                          timeout=TIMEOUT)
    if proc.returncode != 0:
        pytest.fail(f"glb_in_blender.py failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    data = np.load(out)
    b = data["heads"]
    return list(data["names"]), np.stack([b[..., 0], b[..., 2], -b[..., 1]], axis=-1)


@pytest.fixture(scope="module")
def reduction():
    anim = keyposes.sample("jumps")
    anim = anim.with_motion(anim.motion[:481])
    return keyposes.reduce(anim, np.linspace(0, 480, 17).astype(int))


def test_a_linear_glb_plays_in_blender_the_motion_reduce_reports(reduction, tmp_path):
    anim = reduction.animation
    glb = write_gltf(reduction, tmp_path / "linear.glb", interpolation="linear")
    names, heads = blender_heads(glb, anim.fps, reduction.frames.size, tmp_path)
    order = [anim.names.index(n) for n in names]
    assert sorted(order) == list(range(anim.n_joints))
    reported = reduction.reconstructed.positions[:, order]
    assert np.abs(heads - reported).max() < 1e-4 * anim.size()  # float32 storage


def test_a_cubic_glb_plays_differently_in_blender(reduction, tmp_path):
    # Why the command line's summary and docs/reduce.md send Blender users elsewhere: the
    # importer drops the tangents. If this starts failing, Blender honours them now.
    anim = reduction.animation
    glb = write_gltf(reduction, tmp_path / "cubic.glb")
    names, heads = blender_heads(glb, anim.fps, reduction.frames.size, tmp_path)
    reported = reduction.reconstructed.positions[:, [anim.names.index(n) for n in names]]
    keys = reduction.keyframes - reduction.frames[0]
    assert np.abs(heads[keys] - reported[keys]).max() < 1e-4 * anim.size()  # the key poses
    assert np.abs(heads - reported).max() > 0.01 * anim.size()  # not what is between them


def test_linear_keys_play_in_blender_nearly_as_reported(tmp_path):
    # A reduction with linear tangents (lerp, slerp) is written with LINEAR samplers at its
    # keys only. Blender's importer keys them as linear quaternion F-curves, which it plays
    # as a normalised lerp, not the spec's slerp: exact at the keys, close between them
    # (measured 0.21 units, 0.8% of the height, here); docs/reduce.md says so.
    anim = keyposes.sample("jumps")
    anim = anim.with_motion(anim.motion[:481])
    red = keyposes.reduce(anim, np.linspace(0, 480, 41).astype(int), tangents="linear")
    glb = write_gltf(red, tmp_path / "keys.glb")
    names, heads = blender_heads(glb, anim.fps, red.frames.size, tmp_path)
    reported = red.reconstructed.positions[:, [anim.names.index(n) for n in names]]
    keys = red.keyframes - red.frames[0]
    assert np.abs(heads[keys] - reported[keys]).max() < 1e-4 * anim.size()
    assert np.abs(heads - reported).max() < 0.02 * anim.size()
