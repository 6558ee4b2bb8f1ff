"""What users meet first (issue 14): files that are not files, huge inputs, odd arrays, key
poses worth their rank. Each test fails on the code before the fix."""

import gzip
import os
import time
import warnings

import numpy as np
import pytest

import keyposes
from keyposes import methods
from keyposes.io import BVHError, load_bvh, parse_bvh

TINY = b"""HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 3 Xposition Yposition Zposition
  JOINT Arm
  {
    OFFSET @OFF@ 0 0
    CHANNELS 1 Zrotation
    End Site
    {
      OFFSET 0 1 0
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.5
0 0 0 0
@ROW@
1 0 0 30
"""


def _tiny(off=b"1", row=b"0.5 0 0 10"):
    return TINY.replace(b"@OFF@", off).replace(b"@ROW@", row)


# ----------------------------------------------------------------------------- files


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_a_fifo_is_refused_at_once(tmp_path):
    fifo = tmp_path / "x.bvh"
    os.mkfifo(fifo)
    t0 = time.monotonic()
    with pytest.raises(OSError, match="named pipe"):
        load_bvh(fifo)  # blocked in open() forever before
    assert time.monotonic() - t0 < 5


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="no /dev/zero")
def test_a_device_is_refused():
    with pytest.raises(OSError, match="device"):
        load_bvh("/dev/zero")


def test_a_folder_is_an_oserror(tmp_path):
    with pytest.raises(IsADirectoryError):
        load_bvh(tmp_path)


def test_reads_are_size_limited(tmp_path):
    path = tmp_path / "big.bvh"
    path.write_bytes(_tiny())
    with pytest.raises(BVHError, match="larger than max_bytes=100 bytes"):
        load_bvh(path, max_bytes=100)
    sparse = tmp_path / "sparse.bvh"
    with open(sparse, "wb") as fh:
        fh.truncate(2**31)  # 2 GiB of nothing: refused before reading
    with pytest.raises(BVHError, match="max_bytes"):
        load_bvh(sparse)
    assert load_bvh(path).n_frames == 3


def test_a_gzip_bomb_is_refused():
    bomb = gzip.compress(b"0 " * (8 * 2**20))  # 16 MiB inflated, a few KB compressed
    with pytest.raises(BVHError, match="inflates to more than max_bytes"):
        parse_bvh(bomb, max_bytes=2**20)
    assert parse_bvh(gzip.compress(_tiny())).n_frames == 3


def test_max_bytes_is_checked():
    with pytest.raises(TypeError, match="max_bytes"):
        parse_bvh(_tiny(), max_bytes=1.5)
    with pytest.raises(ValueError, match="max_bytes"):
        parse_bvh(_tiny(), max_bytes=0)


def test_forward_kinematics_overflow_is_a_bvh_error_with_the_line():
    data = _tiny(off=b"1e308", row=b"1e308 0 0 0")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy overflow warnings leak
        with pytest.raises(BVHError, match=r"line 20: expected joint positions within"):
            parse_bvh(data)


def test_messages_quote_short_excerpts():
    # CR line ends plus one LF: the rest of the file was one line, the joint name in the message
    body = _tiny().replace(b"\n", b"\r").replace(b"ROOT Hips\r", b"ROOT Hips\n")
    body = body.replace(b"End Site", b"Endx Site " * 4000)
    with pytest.raises(BVHError) as info:
        parse_bvh(body)
    assert len(str(info.value)) < 200
    assert "line 10" in str(info.value)


def test_cr_line_ends_with_a_stray_lf_parse():
    body = _tiny().replace(b"\n", b"\r").replace(b"ROOT Hips\r", b"ROOT Hips\n")
    np.testing.assert_array_equal(parse_bvh(body).motion, parse_bvh(_tiny()).motion)


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0,
                    reason="root reads any file")
def test_no_permission_is_an_oserror(tmp_path):
    folder = tmp_path / "locked"
    folder.mkdir()
    (folder / "a.bvh").write_bytes(_tiny())
    folder.chmod(0)
    try:
        with pytest.raises(PermissionError):
            load_bvh(folder / "a.bvh")
    finally:
        folder.chmod(0o755)


# ----------------------------------------------------------------------------- arrays


def test_k_range_is_checked_arithmetically():
    t = np.linspace(0, 4 * np.pi, 60)
    sel = keyposes.salient_poses(keyposes.error_table(np.column_stack([t, np.sin(t)])))
    t0 = time.monotonic()
    with pytest.raises(ValueError, match="k_range holds k=61"):
        keyposes.saliency_diagram(sel, k_range=range(2, 10**12))
    assert time.monotonic() - t0 < 5  # built a list of 10**12 ks before (MemoryError)
    with pytest.raises(ValueError, match="k_range holds k=0"):
        keyposes.saliency_diagram(sel, k_range=range(0, 10))
    d = keyposes.saliency_diagram(sel, k_range=range(40, 1, -3))
    np.testing.assert_array_equal(d.ks, sorted(range(40, 1, -3)))


def test_one_dimensional_signal_is_one_column():
    x = np.sin(np.linspace(0, 6, 40))
    np.testing.assert_array_equal(keyposes.error_table(x), keyposes.error_table(x[:, None]))
    assert keyposes.analyze(x).keyposes(2).tolist() == keyposes.analyze(x[:, None]).keyposes(
        2).tolist()


def test_transposed_array_warns():
    X = np.random.default_rng(0).normal(size=(3, 300))
    with pytest.warns(UserWarning, match=r"pass positions\.T"):
        keyposes.analyze(X)


def test_curve_with_frames_is_not_taken_for_transposed():
    # A short take of many columns whose rows are known to be frames (a Curve given its
    # frame numbers, as curve_from_animation and the Blender extension build it): no advice
    # to transpose, neither when building the Curve nor when analysing it.
    X = np.random.default_rng(0).normal(size=(4, 93))
    with warnings.catch_warnings():
        warnings.filterwarnings("error", message=".*pass positions")
        curve = keyposes.Curve(X, frames=np.arange(4))
        keyposes.analyze(curve)
    with pytest.warns(UserWarning, match=r"pass positions\.T"):
        keyposes.Curve(X)  # no frames: the arrays alone, the guess as for analyze(X)


def test_masked_values_are_refused():
    X = np.ma.masked_array(np.ones((10, 2)), mask=False)
    X.mask[3, 1] = True
    with pytest.raises(ValueError, match="masked"):
        keyposes.error_table(X)
    np.testing.assert_array_equal(keyposes.error_table(np.ma.masked_array(np.eye(5))),
                                  keyposes.error_table(np.eye(5)))


# ----------------------------------------------------------------------------- key poses


def _bumps():
    """A diagram with two spikes 4 frames apart and one far away."""
    raw = np.full(100, 1e-3)
    raw[[30, 34, 70]] = [0.30, 0.25, 0.20]
    raw /= raw.sum()
    from keyposes.diagram import SaliencyDiagram

    return SaliencyDiagram(raw, raw.copy(), 2.0, np.arange(2, 5))


def test_min_distance_drops_near_duplicates():
    diag = _bumps()
    assert diag.keyposes().tolist() == [30, 70]  # default 3 sigma = 6 frames
    assert diag.keyposes(min_distance=0).tolist() == [30, 34, 70]
    assert diag.keyposes(min_distance=4).tolist() == [30, 34, 70]
    assert diag.keyposes(min_distance=5).tolist() == [30, 70]
    assert diag.keyposes(min_distance=1e300).tolist() == [30]  # wider than the take: one
    with pytest.raises(ValueError, match="min_distance"):
        diag.keyposes(min_distance=-1)


def test_spikes_report_prominence_and_gaps():
    sp = _bumps().spikes(min_distance=0)
    assert sp.frames.tolist() == [30, 34, 70]
    assert np.all(sp.prominences > 0) and np.all(sp.gaps > 0)
    np.testing.assert_allclose(sp.gaps[0], (sp.heights[0] - sp.heights[1]) / sp.heights[0])


def test_analysis_keyposes_takes_the_options_by_name():
    t = np.linspace(0, 4 * np.pi, 200)
    res = keyposes.analyze(np.column_stack([t, np.sin(t)]))
    assert res.keyposes(3, min_distance=0).tolist() == res.keyposes(3).tolist()
    with pytest.raises(TypeError):
        res.keyposes(3, distance=5)


# ----------------------------------------------------------------------------- registry


def test_registry_resolves_and_costs(monkeypatch):
    limit = keyposes._defaults.AUTO_EXACT_MAX
    assert limit >= 20_000  # issue 10: the exact method up to 20,000 frames
    monkeypatch.setattr(methods, "available_memory", lambda: 64 * 2.0**30)
    assert methods.resolve("auto", limit) == "exact"
    assert methods.resolve("auto", limit + 1) == "refined"
    # a machine without the exact method's memory: auto runs the refined method, and says why
    monkeypatch.setattr(methods, "available_memory", lambda: 2.0**30)
    assert methods.resolve("auto", 1000) == "exact"
    method, why = methods.auto_choice(limit)
    assert method == "refined" and "GiB of memory and 1.0 GiB is available" in why
    assert methods.resolve("banded", 10) == "banded"
    with pytest.raises(ValueError, match="method must be one of"):
        methods.resolve("fast", 10)
    assert methods.cost("exact", 600) == methods.exact_needs(600)[1] / 0.7e-9
    assert methods.cost("segmented", 10**5) < methods.cost("exact", 10**5)
    assert methods.cost("refined", 10**5) < methods.cost("exact", 10**5)
    assert set(methods.REGISTRY) == {"exact", "segmented", "banded", "refined"}


def test_with_motion_reruns_forward_kinematics():
    anim = parse_bvh(_tiny())
    again = anim.with_motion(anim.motion[::-1])
    np.testing.assert_allclose(again.positions, anim.positions[::-1])
    with pytest.raises(ValueError, match="motion must have one column per channel"):
        anim.with_motion(np.zeros((3, 5)))


def test_a_long_take_setting_the_named_method_does_not_use_is_said(recwarn):
    # method="exact" with window= (or band=, threshold=, uncertified=) ignored them silently
    X = np.cumsum(np.random.default_rng(0).normal(size=(80, 2)), axis=0)
    with pytest.warns(UserWarning, match=r"method='exact' does not use window= \(a setting "
                      r"of the segmented and refined methods\)"):
        keyposes.analyze(X, method="exact", window=30)
    with pytest.warns(UserWarning, match=r"method='segmented' does not use band="):
        keyposes.analyze(X, method="segmented", window=30, band=20)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        keyposes.analyze(X, window=30, band=20)  # auto: for when a take is long
        keyposes.analyze(X, method="banded", band=20, uncertified=True)
