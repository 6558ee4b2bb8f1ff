"""The Blender extension in the real Blender (``bpy`` 4.5 from PyPI), headless.

Each test runs one command of in_blender.py in its own Blender process (blender_env.py). They
are skipped unless KEYPOSES_BLENDER_PYTHON names a Python with ``bpy``: ``bash
blender/make_venv.sh`` makes that environment (.venv-blender/: bpy 4.5 from PyPI, whose
numpy < 2 pin conflicts with the main environment); ``.ci/run`` sets the variable.
"""

import gzip
import json
import shutil
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from blender_env import ROOT, keyposes_cli, run_in_blender

import keyposes
from keyposes import methods

sys.path.insert(0, str(ROOT / "blender"))

from keyposes_blender.picture import diagram_pixels  # noqa: E402 - numpy only, no bpy

STEP, N_POSES = 4, 10
SAMPLE = ROOT / "src" / "keyposes" / "data" / "cmu_01_01_jumps.bvh.gz"  # sample("jumps")


@pytest.fixture(scope="session")
def jumps_bvh(tmp_path_factory):
    """The bundled CMU clip as a plain .bvh (Blender's importer does not read .gz)."""
    path = tmp_path_factory.mktemp("take") / "jumps.bvh"
    with gzip.open(SAMPLE) as gz, open(path, "wb") as dst:
        shutil.copyfileobj(gz, dst)
    return path




def test_markers_sit_on_the_command_lines_key_poses(jumps_bvh, tmp_path):
    out = tmp_path / "cli.json"
    keyposes_cli("diagram", jumps_bvh, "--step", STEP, "-n", N_POSES, "--json", out)
    cli = json.loads(out.read_text())
    # A tolerance half-way between two of the command line's C_k (none within rounding).
    ks, errors = np.array(cli["errors"]["k"]), np.array(cli["errors"]["error"])
    i = int(np.flatnonzero(errors < 10.0)[0])
    tolerance = (errors[i - 1] + errors[i]) / 2
    got = run_in_blender("analyze", jumps_bvh, STEP, N_POSES, tolerance, tmp_path=tmp_path)
    # Blender's importer puts file frame f at scene frame f + 1 and sets the scene's end one
    # past the take (the test analyzes the keyed range, as the command line does).
    n_file = keyposes.sample("jumps").n_frames
    offset = 1
    assert got["keyed_range"] == [offset, n_file - 1 + offset]
    assert got["scene_range"] == [offset, n_file + offset]
    assert got["frames"] == [f + offset for f in cli["frame"]]
    expected = [[f"KP{p['rank']}", p["frame"] + offset] for p in cli["keyposes"]]
    assert got["markers"] == expected  # same frames, same ranks
    assert got["poses"] == [[p["rank"], p["frame"] + offset] for p in cli["keyposes"]]
    # Blender's positions are float32, the file's float64: the diagrams agree closely.
    np.testing.assert_allclose(got["saliency"], cli["saliency"], rtol=0, atol=1e-6)
    assert got["image"] == [512, 160]
    # The fewest keyframes within the tolerance: the first k whose C_k is at most it.
    assert len(got["within"]) == ks[np.flatnonzero(errors <= tolerance)[0]]
    assert got["within_error"] <= tolerance
    # Rotation locators on two bones at the automatic step: the library's (the command
    # line's --step auto), said in a note; it marks five key poses.
    step = methods.auto_step("auto", n_file, positions=True, spheres=4)
    assert step > 1
    n_both = len(range(0, n_file, step))
    assert got["both"]["step"] == step and got["both"]["n_frames"] == n_both
    assert got["both"]["note"] == (f"analyzing 1 frame in {step} ({n_both} of {n_file}) to "
                                   "stay quick (the automatic Step); Step 1 analyzes all")
    assert [name for name, _ in got["both"]["markers"]] == [f"KP{r}" for r in range(1, 6)]


def test_select_and_reduce_to_a_new_action(jumps_bvh, tmp_path):
    k = 8
    got = run_in_blender("reduce", jumps_bvh, k, tmp_path=tmp_path)
    assert len(got["keyframes"]) == k
    n_channels = got["n_channels"][0]
    assert got["n_channels"] == [n_channels, n_channels] and n_channels == 96
    assert got["new_keys"] == [k] * n_channels  # k keys on every channel
    assert got["new_key_frames"] == got["keyframes"]
    assert got["interpolation"] == ["BEZIER"]
    assert got["modifiers"] == [1, 0]  # the original keeps its noise; the fit has it baked
    assert got["new_name"] != got["original_name"] and got["original_still_there"]
    assert got["original_keys_after"] == got["original_keys_before"]  # original kept
    # Blender plays back the fitted curves: F-curves and the evaluated object, to float32.
    assert got["fcurve_vs_fit"] < 1e-4, got["worst_channel"]
    assert got["depsgraph_vs_fit"] < 1e-4
    assert got["fit_vs_original"] > 1e-3  # eight keys do not reproduce mocap: a real fit
    # Reduced again (k + 4 keys, broken tangents): fitted from the analyzed action again, so
    # its keys sit on the original's values, not on the first reduction's curve.
    assert len(got["second_keyframes"]) == k + 4
    assert got["second_vs_original"] < 1e-4
    assert got["second_vs_first_reduction"] > 1e-3
    # Saved and opened again: the original and both reductions are in the file, the
    # original and the first reduction kept by a fake user, the object playing the second.
    reopened = got["reopened"]
    assert set(reopened) == {got["original_name"], got["new_name"], got["second_name"],
                             got["third_name"]}
    assert reopened[got["original_name"]]["keys"] == sorted(set(got["original_keys_before"]))
    assert reopened[got["new_name"]]["keys"] == [k]
    assert reopened[got["second_name"]]["keys"] == [k + 4]
    assert reopened[got["original_name"]]["fake_user"]
    assert reopened[got["new_name"]]["fake_user"]
    assert got["reopened_plays"] == got["third_name"]
    assert reopened[got["second_name"]]["fake_user"]
    # Reduced to quaternion curves (k + 6 keys): every keyed bone switched to QUATERNION
    # mode, no Euler curve left on them, four quaternion curves each with the keys.
    assert len(got["third_keyframes"]) == k + 6
    assert got["n_turned"] == got["n_bones"] == 31
    assert got["modes"] == ["QUATERNION"] and got["euler_left"] == []
    assert got["n_quaternion_curves"] == 4 * 31 and got["quaternion_keys"] == [k + 6]
    # The keys moved as keyposes reduce moves them (its default refinement), every F-curve
    # keyed at the moved frames, not at the selected ones.
    assert got["moved"] > 0 and got["refined_keyframes"] != got["third_keyframes"]
    assert got["third_key_frames"] == got["refined_keyframes"]
    # The armature as a keyposes Animation has Blender's heads (float32: 1e-6 of the
    # height); Blender plays the Reduction's motion (float32 keys and handles); which is a
    # real reduction (k + 2 keys do not reproduce mocap).
    assert got["animation_vs_blender"] < 1e-5
    assert got["played_vs_reduction"] < 1e-5
    assert got["played_vs_original"] > 1e-3
    assert got["played_vs_original"] <= got["reduction_max_error"] * (1 + 1e-3) + 1e-4


def test_errors_are_reports_that_name_the_problem(jumps_bvh, tmp_path):
    got = run_in_blender("errors", jumps_bvh, tmp_path=tmp_path)
    assert "run Analyze first" in got["select_first"]
    assert got["bad_bone"].startswith("Error: bones must") and "'Hed'" in got["bad_bone"]
    assert "did you mean 'Head'" in got["bad_bone"]
    assert "bones must not list a bone twice, got 'Head' twice" in got["bone_twice"]
    assert "positions only" in got["line_rotation"]
    assert "select keyframes" in got["reduce_first"]
    assert "need at least 3" in got["short"]
    assert "k" in got["k_too_big"] and "1000" in got["k_too_big"]
    assert "no active object" in got["no_object"]
    assert "'Bare' has no bones" in got["no_bones"]
    # A negative tolerance is refused, naming it (it was taken as "not given", silently).
    assert "max_error" in got["negative_tolerance"] and "-0.5" in got["negative_tolerance"]
    assert "not both" in got["both_given"]
    assert "k must be" in got["k_one"] and "got 1" in got["k_one"]
    # No "pass positions.T" advice for a short take of many bones: rows are frames here.
    assert got["step_40_frames"] == 5
    assert got.pop("step_40_warnings") == []
    for message in got.values():
        assert "Traceback" not in str(message)


def test_any_animated_object(tmp_path):
    got = run_in_blender("empty", tmp_path=tmp_path)
    # Where it stops and turns (it stands nearly still for a frame around each key).
    assert np.abs(np.sort([f for _, f in got["markers"]]) - [21, 41]).max() <= 1, got
    keyframes = [f for _, f in got["keyframes"]]
    assert keyframes[0] == 1 and keyframes[-1] == 61
    assert np.abs(np.array(keyframes[1:3]) - [21, 41]).max() <= 1, got
    assert 0 < got["error"] < 0.5  # eased, not linear, between the keys (path length 12)
    # The panel (drawn into a recording layout): the operators, the picture and the list.
    drawn = got["panel"]["panel"]
    operators = [args[0] for name, args, _ in drawn if name == "operator"]
    assert operators == ["keyposes.analyze", "keyposes.select_keyframes", "keyposes.reduce",
                         "keyposes.clear"]
    # (A headless Blender makes no icons, so the picture's icon id is 0 here.)
    assert any(name == "template_icon" and "icon_value" in kw for name, _, kw in drawn)
    assert any(name == "template_list" and args[0] == "KEYPOSES_UL_poses"
               for name, args, _ in drawn)
    # Constraints and parents count: the follower has no action, yet moves like the mover.
    follower = got["follower"]
    assert not follower["animation"]
    assert np.abs(np.sort([f for _, f in follower["markers"]]) - [21, 41]).max() <= 1, got
    assert "select keyframes" in follower["reduce"]
    assert "'Follower' has no action to reduce" in follower["reduce_no_action"]
    item = got["panel"]["item"]
    assert ["operator", ["keyposes.jump"], {"text": "", "icon": "TIME"}] in item


def test_packaged_extension_installs_and_runs(tmp_path):
    sys.path.insert(0, str(ROOT / "blender"))
    import build

    zip_path = build.build(["linux-x64"], tmp_path / "dist")
    with zipfile.ZipFile(zip_path) as z:
        names = z.namelist()
        manifest = z.read("blender_manifest.toml").decode()
    assert "blender_manifest.toml" in names and "__init__.py" in names
    wheels = [n for n in names if n.startswith("wheels/")]
    for dist in ("keyposes", "numba", "llvmlite", "scipy"):
        assert any(Path(w).name.startswith(dist + "-") for w in wheels), dist
        assert f'"./wheels/{dist}-' in manifest
    assert not any(Path(w).name.startswith("numpy-") for w in wheels)  # Blender's own

    user = tmp_path / "fresh-user"
    got = run_in_blender("install", zip_path, tmp_path=tmp_path, dev=False,
                         env={"BLENDER_USER_RESOURCES": str(user)})
    assert got["enabled"] == ["bl_ext.user_default.keyposes"]
    assert got["keyposes_file"].startswith(str(user))  # from the bundled wheel
    assert {"keyposes", "numba", "llvmlite", "scipy"} <= set(got["wheel_packages"])
    assert [f for _, f in got["markers"]] == [16]


def test_picture_marks_spikes_and_keyframes():
    values = np.zeros(101)
    values[30] = 1.0
    img = diagram_pixels(values, keyposes=[30], keyframes=[0, 100], width=104, height=40)
    assert img.shape == (40, 104, 4) and img.dtype == np.float32
    column = 4 + round(30 * 95 / 100)
    drawn = (img[:, :, :3] != img[0, 0, :3]).any(axis=2)
    assert drawn[4:36, column].all()  # the spike reaches the top
    assert not drawn[10:30, 60].any()  # flat elsewhere
    with pytest.raises(ValueError, match="values"):
        diagram_pixels([1.0])
    with pytest.raises(ValueError, match="frames to mark"):
        diagram_pixels(values, keyposes=[101])


def test_analysis_runs_as_a_job_that_can_be_cancelled(jumps_bvh, tmp_path):
    got = run_in_blender("modal", jumps_bvh, tmp_path=tmp_path)
    n_frames = len(range(1, keyposes.sample("jumps").n_frames + 1, 4))
    # Driven to the end by timer events: the same key poses as the operator run in one call,
    # the progress never going back, the status bar saying what runs, other events swallowed.
    assert got["finished"] == ["FINISHED"]
    assert got["after_modal"]["markers"] == got["after_execute"]["markers"]
    assert len(got["after_modal"]["markers"]) == 6
    assert got["after_modal"]["frame"] == 37  # the current frame put back after sampling
    progress = [p for _, p in got["progress"]]
    assert progress == sorted(progress) and 0 < progress[0] and progress[-1] <= 1
    # The bar is split by estimated seconds: 688 frames of positions are quick to analyze
    # (methods.work), so the sampling takes most of it.
    share = got["sampling_share"]
    assert 0.5 < share <= 0.95
    assert all(p <= share for phase, p in got["progress"] if phase == "sampling")
    assert all(p >= share for phase, p in got["progress"] if phase == "analyzing")
    assert {phase for phase, _ in got["progress"]} == {"sampling", "analyzing"}
    sampled = [s for s in got["status"] if "sampling" in s]
    assert len(sampled) == -(-n_frames // 100) - 1  # 100 frames a step; the last one starts
    assert sampled[0] == f"keyposes: sampling jumps: frame 100 of {n_frames} (Esc to cancel)"
    assert any(s.startswith(f"keyposes: analyzing {n_frames} frames of") for s in got["status"])
    assert set(map(tuple, got["swallowed"])) == {("RUNNING_MODAL",)}
    assert got["reports"][-1][0] == "INFO" and "6 key poses" in got["reports"][-1][1]
    before = got["before"]
    assert before["frame"] == 37
    # Esc while sampling (the scene stood at a sampled frame): all as it was, no worker.
    assert got["sampling_frame"] != 37
    assert got["cancel_sampling"] == ["CANCELLED"]
    assert got["after_cancel_sampling"] == before
    assert not got["sampling_thread"]
    assert got["cancel_sampling_reports"] == [
        ["WARNING", "keyposes: analysis cancelled; the scene is as it was"]]
    # Esc while the worker runs the kernels: it ends by the cancel, nothing shown.
    assert got["phase_before_esc"] == "analyzing"
    assert got["cancel_analysis"] == ["CANCELLED"]
    assert got["worker_error"] == "Cancelled" and not got["worker_outcome"]
    assert got["after_cancel_analysis"] == before
    # A failure on the worker thread: an error report, the scene as it was.
    assert got["failure"] == ["CANCELLED"]
    assert got["failure_reports"] == [["ERROR", "sigma must be > 0, got -1 (raised by a test)"]]
    assert got["after_failure"] == before
