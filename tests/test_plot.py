"""keyposes.plot with the Agg backend: every picture draws, is labelled and saves at its size."""

import struct
import sys
from types import SimpleNamespace

import numpy as np
import pytest

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")

import keyposes  # noqa: E402
from keyposes import plot  # noqa: E402

N = 60
FRAME_TIME = 1 / 30


def stick_animation(n=N, up=1):
    """A 5-joint figure that hops forward along x; ``up`` is the vertical world axis."""
    t = np.linspace(0, 1, n)
    rest = np.array(
        [[0, 10, 0], [0, 20, 0], [0, 25, 0], [2, 0, 0], [-2, 0, 0]], dtype=float
    )  # hips, chest, head, left foot, right foot (y up)
    pos = np.repeat(rest[None], n, axis=0)
    pos[:, :, 0] += 40 * t[:, None]
    hop = 3 * np.abs(np.sin(3 * np.pi * t))
    pos[:, :3, 1] += hop[:, None]
    pos[:, 3, 0] += 4 * np.sin(6 * np.pi * t)
    pos[:, 4, 0] -= 4 * np.sin(6 * np.pi * t)
    if up != 1:
        pos = pos[:, :, [0, 2, 1]] if up == 2 else pos[:, :, [1, 0, 2]]
    return SimpleNamespace(
        positions=pos,
        parents=np.array([-1, 0, 1, 0, 0]),
        names=("Hips", "Chest", "Head", "LeftFoot", "RightFoot"),
        frame_time=FRAME_TIME,
    )


@pytest.fixture(scope="module")
def anim():
    return stick_animation()


@pytest.fixture(scope="module")
def result(anim):
    return keyposes.analyze(anim.positions.reshape(N, -1), sigma=1.5)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


def bones(ax):
    """Each stick figure's bone segments, (B, 2, 2) arrays: one LineCollection a figure."""
    from matplotlib.collections import LineCollection

    return [np.asarray(c.get_segments()) for c in ax.collections
            if isinstance(c, LineCollection)]


def png_size(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", data[16:24])


def test_diagram_axes_are_labelled_and_spikes_numbered(result):
    ax = plot.plot_diagram(result, n=4, frame_time=FRAME_TIME, title="hop.bvh")
    assert ax.get_xlabel() == "time (s)" and ax.get_ylabel() == "saliency"
    assert ax.get_title() == "hop.bvh"
    ranks = [t.get_text() for t in ax.texts if t.get_text().isdigit()]
    assert ranks == [str(r) for r in range(1, len(result.keyposes(4)) + 1)]
    # The ends (in every keyframe set) are off the scale, and the picture says so.
    assert ax.get_ylim()[1] < result.diagram.values.max()
    assert any("end frames" in t.get_text() for t in ax.texts)
    x_end = (result.frames[-1]) * FRAME_TIME
    assert ax.get_xlim() == pytest.approx((0.0, x_end))
    # The secondary axis shows frame numbers.
    sec = [c for c in ax.get_children() if type(c).__name__ == "SecondaryAxis"]
    assert sec and sec[0].get_xlabel() == "frame"


def test_diagram_of_a_bare_diagram_uses_frames(result):
    ax = plot.plot_diagram(result.diagram, n=2, show_raw=False)
    assert ax.get_xlabel() == "frame"
    assert len(ax.figure.axes) == 1  # no twin axis for raw weights


def test_errors_curve_log_scale_when_it_helps(result):
    ax = plot.plot_errors(result, mark=[5])
    assert ax.get_yscale() == "log"  # C_k falls by decades on this curve
    assert ax.get_xlabel() == "number of keyframes k"
    assert any(t.get_text() == "k=5" for t in ax.texts)
    flat = SimpleNamespace(ks=np.arange(2, 6), errors=np.array([np.nan, np.nan, 4, 3, 2, 1.5]))
    ax = plot.plot_errors(flat)
    assert ax.get_yscale() == "linear" and ax.get_xscale() == "linear"


@pytest.mark.parametrize("up", [1, 2])
def test_poses_stand_upright_whatever_the_up_axis(up):
    anim = stick_animation(up=up)
    ax = plot.plot_poses(anim, [40, 10, 25], ranks=[1, 2, 3], frame_time=FRAME_TIME)
    labels = [t.get_text() for t in ax.texts]
    # Time order: frames 10, 25, 40 carry ranks 2, 3, 1.
    assert [s for s in labels if s.startswith("#")] == ["#2", "#3", "#1"]
    assert any("frame 25" in s and "0.83 s" in s for s in labels)
    # The head (joint 2) is drawn above the hips (joint 0) in every figure.
    neck = bones(ax)[0][1]  # the first figure's chest -> head segment
    assert neck[1, 1] > neck[0, 1]
    from keyposes.plot._view import view_basis

    up_vec, forward, _ = view_basis(anim.positions, anim.names)
    assert np.argmax(np.abs(up_vec)) == up
    assert forward[0] > 0.9  # the figure hops along +x: seen from the side, going right


def test_poses_draw_end_sites_rotated_with_their_joint():
    anim = stick_animation(n=3)
    quarter = np.array([0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4)])  # 90 deg about z
    anim.rotations = np.tile(quarter, (3, 5, 1))
    anim.end_sites = ((2, np.array([0.0, 4.0, 0.0])),)  # head top, 4 up in the head's frame
    pos, parents = plot.skeleton._skeleton_points(anim, np.array([0, 2]))
    assert pos.shape == (2, 6, 3) and parents.tolist() == [-1, 0, 1, 0, 0, 2]
    np.testing.assert_allclose(pos[:, 5] - pos[:, 2], [[-4.0, 0.0, 0.0]] * 2, atol=1e-12)
    ax = plot.plot_poses(anim, [0, 2])
    assert [len(figure) for figure in bones(ax)] == [5, 5]  # 4 bones + the head top
    segments = [ln for ln in ax.get_lines() if len(ln.get_xdata()) == 2]
    assert len(segments) == 1  # the ground line


def test_trail_marks_key_poses_by_rank(anim):
    ax = plot.plot_trail(anim, [30, 10], joint="Hips")
    assert ax.get_title().startswith("trail of Hips")
    assert [t.get_text() for t in ax.texts] == ["1", "2"]
    assert ax.get_xlabel() == "forward (file units)"
    assert ax.get_ylabel() == "height (file units)"
    with pytest.raises(ValueError, match="joint"):
        plot.plot_trail(anim, joint="Tail")


def test_summary_has_the_diagram_on_top_and_saves_at_its_size(result, anim, tmp_path):
    fig = plot.plot_summary(result, anim, title="hop.bvh (translation)")
    assert fig._suptitle.get_text() == "hop.bvh (translation)"
    tops = {ax.get_title(): ax.get_position().y1 for ax in fig.axes if ax.get_title()}
    diagram_top = next(v for k, v in tops.items() if k.startswith("saliency diagram"))
    assert diagram_top == max(tops.values())
    out = plot.save_figure(fig, tmp_path / "sub" / "summary.png")
    w, h = fig.get_size_inches() * 100
    assert png_size(out) == (int(round(w)), int(round(h)))


def test_summary_layout_has_no_overlapping_panels(result, anim, tmp_path):
    fig = plot.plot_summary(result, anim)
    fig.draw_without_rendering()  # places every artist (the fixed margins)
    boxes = [ax.get_tightbbox() for ax in fig.axes if ax.get_label() != "<colorbar>"]
    main = [b for ax, b in zip(fig.axes, boxes, strict=True) if ax.get_title()]
    for i, a in enumerate(main):
        for b in main[i + 1 :]:
            overlap_w = min(a.x1, b.x1) - max(a.x0, b.x0)
            overlap_h = min(a.y1, b.y1) - max(a.y0, b.y0)
            assert overlap_w <= 1 or overlap_h <= 1


def test_summary_titles_sit_just_above_their_panels(result, anim):
    # plot_summary places the titles itself (figures.TITLE_OFFSET, FRAME_AXIS_TITLE_OFFSET):
    # the diagram's just above its frame-number axis, the others just above their axes.
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = plot.plot_summary(result, anim, title="hop.bvh")
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    for ax in fig.axes:
        if not ax.get_title():
            continue
        title = ax.title.get_window_extent(renderer)
        below = ax.get_window_extent(renderer).y1
        if ax.get_title().startswith("saliency diagram"):
            (frame_axis,) = ax.child_axes
            assert frame_axis.xaxis.get_label_text() == "frame"
            below = frame_axis.xaxis.get_tightbbox(renderer).y1
        assert 0 < title.y0 - below < 10, ax.get_title()
        assert title.y1 < fig._suptitle.get_window_extent(renderer).y0


def test_summary_of_a_diagram_without_spikes_says_so(anim):
    flat = keyposes.analyze(anim.positions.reshape(N, -1), sigma=30)
    assert flat.keyposes(5).size == 0
    fig = plot.plot_summary(flat, anim)
    texts = [t.get_text() for ax in fig.axes for t in ax.texts]
    assert any("no key poses" in t for t in texts)


def test_summary_without_animation_keeps_the_number_panels(result):
    fig = plot.plot_summary(result, frame_time=FRAME_TIME)
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    assert len(titles) == 2
    with pytest.raises(ValueError, match="panels"):
        plot.plot_summary(result, panels=("poses",))
    with pytest.raises(ValueError, match="panels"):
        plot.plot_summary(result, panels=("histogram",))


def test_compare_stacks_diagrams_on_one_time_axis(anim, tmp_path):
    X = anim.positions.reshape(N, -1)
    runs = [keyposes.analyze(X, sigma=s) for s in (1.0, 3.0)]
    fig = plot.plot_compare(runs, ["sigma 1", "sigma 3"], frame_time=FRAME_TIME, title="hop")
    axes = [ax for ax in fig.axes if ax.get_title(loc="left")]
    assert [ax.get_title(loc="left") for ax in axes] == ["sigma 1", "sigma 3"]
    assert axes[0].get_shared_x_axes().joined(axes[0], axes[1])
    out = plot.save_figure(fig, tmp_path / "c.svg")
    assert out.read_text().lstrip().startswith("<?xml")


def test_selections_figure(result, tmp_path):
    fig = plot.plot_selections(result, [3, 6], frame_time=FRAME_TIME, title="hop")
    ax_sets = fig.axes[1]
    assert [t.get_text() for t in ax_sets.get_yticklabels()] == ["k=3", "k=6"]
    plot.save_figure(fig, tmp_path / "s.pdf")
    assert (tmp_path / "s.pdf").read_bytes()[:5] == b"%PDF-"


def test_save_refuses_unknown_formats(result, tmp_path):
    fig = plot.plot_compare([result, result])
    with pytest.raises(ValueError, match=r"\.png"):
        plot.save_figure(fig, tmp_path / "x.gif")


def test_missing_matplotlib_names_the_extra(monkeypatch, result):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    monkeypatch.setitem(sys.modules, "matplotlib.figure", None)
    with pytest.raises(ImportError, match=r'pip install "keyposes\[plot\]"'):
        plot.plot_compare([result, result])


# ---------------------------------------------------------------------------------------------
# bad arguments: a clear error naming the argument


@pytest.mark.parametrize(
    ("call", "error", "words"),
    [
        (lambda a, r: plot.plot_poses(a, [500]), ValueError, "frames must be .*got 500"),
        (lambda a, r: plot.plot_poses(a, [-1]), ValueError, "frames must be among .*got -1"),
        (lambda a, r: plot.plot_poses(a, [N]), ValueError, f"frames must be among .*got {N}"),
        (lambda a, r: plot.plot_poses(a, [1.5]), TypeError, "frames"),
        (lambda a, r: plot.plot_poses(a, ["10"]), TypeError, "frames"),
        (lambda a, r: plot.plot_poses(a, [[1, 2]]), ValueError, "frames"),
        (lambda a, r: plot.plot_poses(a, [1, 2], ranks=[1]), ValueError, "ranks"),
        (lambda a, r: plot.plot_poses(np.zeros(3), [1]), TypeError, "animation"),
        (lambda a, r: plot.plot_trail(a, [500]), ValueError, "frames must be .*got 500"),
        (lambda a, r: plot.plot_trail(a, [-1]), ValueError, "frames"),
        (lambda a, r: plot.plot_trail(a, [5], frame_range=(10, 20)), ValueError, "frames"),
        (lambda a, r: plot.plot_trail(a, [5], ranks=[1, 2]), ValueError, "ranks"),
        (lambda a, r: plot.plot_trail(a, joint=9), ValueError, "joint"),
        (lambda a, r: plot.plot_trail(a, joint=1.0), TypeError, "joint"),
        (lambda a, r: plot.plot_trail(a, frame_range=(20, 10)), ValueError, "frame_range"),
        (lambda a, r: plot.plot_errors(r, mark=[1]), ValueError, "mark: k=1"),
        (lambda a, r: plot.plot_errors(r, mark=[500]), ValueError, "mark: k=500"),
        (lambda a, r: plot.plot_errors(r, mark=[2.5]), TypeError, "mark"),
        (lambda a, r: plot.plot_errors(np.zeros(4)), TypeError, "result"),
        (lambda a, r: plot.plot_compare([], []), ValueError, "results"),
        (lambda a, r: plot.plot_compare([r, r], ["a"]), ValueError, "labels"),
        (lambda a, r: plot.plot_compare([r, r], "ab"), TypeError, "labels"),
        (lambda a, r: plot.plot_compare([r, np.zeros(3)]), TypeError, r"results\[1\]"),
        (lambda a, r: plot.plot_diagram(np.zeros(5)), TypeError, "result"),
        (lambda a, r: plot.plot_diagram(r, keyposes=[N]), ValueError, "keyposes"),
        (lambda a, r: plot.plot_summary(np.zeros(5)), TypeError, "result"),
        (lambda a, r: plot.plot_summary(r, np.zeros((3, 3))), TypeError,
         "animation must be an Animation"),
        (lambda a, r: plot.plot_summary(r, r), TypeError, "animation must be an Animation"),
    ],
)
def test_bad_arguments_name_themselves(call, error, words, anim, result):
    with pytest.raises(error, match=words):
        call(anim, result)


def test_frames_are_file_frame_numbers(anim, result):
    # Whole floats are whole frame numbers; the pose drawn is the one asked for.
    ax = plot.plot_poses(anim, np.array([10.0, 40.0]))
    assert [t.get_text() for t in ax.texts if t.get_text().startswith("frame")] == [
        "frame 10", "frame 40"]
    ax = plot.plot_trail(anim, [10], frame_range=(10, 20))
    assert [t.get_text() for t in ax.texts] == ["1"]
    ax = plot.plot_errors(result, mark=np.array([4]))
    assert any(t.get_text() == "k=4" for t in ax.texts)


def test_save_figure_leaves_no_half_file(result, tmp_path, monkeypatch):
    import matplotlib.figure

    fig = plot.plot_compare([result, result])
    out = plot.save_figure(fig, tmp_path / "c.png")
    good = out.read_bytes()

    def full_disk(self, fh, **kwargs):
        fh.write(b"\x89PNG half")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", full_disk)
    with pytest.raises(OSError, match="No space"):
        plot.save_figure(fig, tmp_path / "c.png")
    assert out.read_bytes() == good  # the earlier picture is kept
    with pytest.raises(OSError):
        plot.save_figure(fig, tmp_path / "new.svg")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.png"]  # no temporary files
    with pytest.raises(TypeError, match="fig"):
        plot.save_figure(None, tmp_path / "x.png")


def test_trail_legend_keeps_off_the_path():
    # a root that climbs to the upper right: the legend takes another corner
    n = 50
    t = np.linspace(0, 1, n)
    anim = stick_animation(n)
    anim.positions = anim.positions.copy()
    anim.positions[:, :3, 1] += 30 * t[:, None] ** 3
    ax = plot.plot_trail(anim, [10, 40])
    corner = ax.get_legend()._loc
    assert corner != 1  # matplotlib's code for "upper right"
    fig = ax.get_figure()
    fig.draw_without_rendering()
    box = ax.get_legend().get_window_extent()
    path = ax.transData.transform(np.concatenate(ax.collections[0].get_segments()))
    inside = ((path[:, 0] >= box.x0) & (path[:, 0] <= box.x1) & (path[:, 1] >= box.y0)
              & (path[:, 1] <= box.y1))
    assert not inside.any()
