"""The reduction picture: what it draws and what it refuses."""

import os

import numpy as np
import pytest

import keyposes

os.environ.setdefault("MPLBACKEND", "Agg")
pytest.importorskip("matplotlib")
from keyposes.plot import plot_reduction, save_figure  # noqa: E402

pytestmark = pytest.mark.filterwarnings("ignore::keyposes.GimbalLockWarning")


def test_plot_reduction_draws_the_errors_keys_and_worst_joint(tmp_path):
    anim = keyposes.sample("jumps")
    keys = np.linspace(0, 2751, 30).astype(int)
    red = keyposes.reduce(anim, keys, breakdowns=3.0, rotations="euler")  # gimbal lock shown
    fig = plot_reduction(red, title="jumps", frame_time=anim.frame_time)
    ax = fig.axes[0]
    lines = {line.get_label(): line for line in ax.get_lines()}
    np.testing.assert_allclose(lines["fitted cubics"].get_ydata(), red.frame_errors)
    assert lines["30 keys"].get_xdata().size == 30
    assert lines[f"{red.breakdowns.size} breakdowns"].get_xdata().size == red.breakdowns.size
    assert ax.get_xlabel() == "time (s)"
    assert any(red.worst_joint in t.get_text() for t in ax.texts)
    assert ax.get_title().startswith("jumps: ")
    labels = [h.get_label() for h in ax.get_legend().legend_handles]
    assert "Hips near gimbal lock" in labels
    path = save_figure(fig, tmp_path / "r.png")
    assert path.stat().st_size > 1000


def test_plot_reduction_title_of_a_skeleton_without_height_has_no_nan(tmp_path):
    anim = keyposes.sample("jumps")
    red = keyposes.reduce(anim, [0, 500, 1000])
    assert "% of height)" in plot_reduction(red).axes[0].get_title()
    text = ("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition"
            "\n End Site\n {\n  OFFSET 0 0 0\n }\n}\nMOTION\nFrames: 40\nFrame Time: 0.04\n"
            + "".join(f"{f} {np.sin(f / 5):.5f} 0\n" for f in range(40)))
    flat = keyposes.reduce(keyposes.io.parse_bvh(text.encode()), [0, 20, 39])
    assert flat.size == 0
    title = plot_reduction(flat).axes[0].get_title()
    assert "nan" not in title and "height" not in title and title.startswith("3 keys, max ")


def test_plot_reduction_refuses_other_things():
    with pytest.raises(TypeError, match="reduction must be a Reduction"):
        plot_reduction(np.zeros(3))
