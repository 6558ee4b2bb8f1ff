"""One analysis run: the file loaded, the settings checked, the frames chosen, the work done."""

from __future__ import annotations

import dataclasses
import time
import warnings
from pathlib import Path

import numpy as np

from keyposes import _defaults, values
from keyposes._defaults import MIN_FRAMES
from keyposes.cli.errors import InputError, UsageError, one_line
from keyposes.cli.explain import (
    analysis_failed,
    check_exact_fits,
    method_note,
    method_used,
    ordinal,
    out_of_memory,
)

# The reader's rate for the reading line's estimate (bytes per second; measured 9-13 MB/s on a
# 67 MB take of 100,000 frames, this project's 2-core machine): a file expected to take at
# least a second shows the line from the start, others once they take that long.
READ_BYTES_PER_SECOND = 10e6


def load(path, max_bytes=_defaults.MAX_BVH_BYTES, console=None):
    """The animation in the file at ``path``, reading at most ``max_bytes`` (--max-read);
    every failure is an InputError of one line. With a ``console``, a progress line says
    the file is being read (a long take takes seconds)."""
    import contextlib
    import stat

    from keyposes.exceptions import BVHError, BVHSizeError
    from keyposes.io.bvh import load_bvh

    p = Path(path)
    try:
        mode = p.stat().st_mode
    except FileNotFoundError:
        raise InputError(f"no such file: {path}") from None
    except OSError as e:  # no search permission on a folder, a name too long, ...
        raise InputError(f"{path}: cannot read: {e.strerror or one_line(e)}") from e
    if stat.S_ISDIR(mode):
        raise InputError(f"{path} is a folder, expected a .bvh or .bvh.gz file")
    if not stat.S_ISREG(mode):  # a FIFO would block in open() forever, a device never end
        raise InputError(f"{path} is not a regular file (a pipe, device or socket); "
                         "expected a .bvh or .bvh.gz file")
    line = contextlib.nullcontext() if console is None else console.phase(
        f"reading {p.name}", expected=p.stat().st_size / READ_BYTES_PER_SECOND)
    try:
        with line:
            return load_bvh(p, max_bytes=max_bytes)
    except BVHSizeError as e:
        raise InputError(
            f"{path}: larger than --max-read {_size(e.max_bytes)} (or inflates past it); give "
            "a larger --max-read (e.g. --max-read 4G) if it really is a motion file") from e
    except BVHError as e:
        text = one_line(e)  # the reader names the file and the line
        where = "" if str(path) in text else f"{path}: "
        raise InputError(f"not a readable BVH file: {where}{text}") from e
    except (OSError, EOFError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: cannot read: {e.strerror or one_line(e)}") from e
    except MemoryError:
        raise InputError(f"{path}: out of memory while reading it (is it a motion file?)") \
            from None


def _size(n):
    """Bytes as --max-read spells them: 1G, 500M, 1536K or 1000."""
    for unit, factor in (("T", 2**40), ("G", 2**30), ("M", 2**20), ("K", 2**10)):
        if n >= factor and n % factor == 0:
            return f"{n // factor}{unit}"
    return f"{n:,} bytes"


def check_joint(anim, name, what="joint"):
    """The index of the joint an option names (the library's matcher, case ignored when no
    joint has the exact name: -j head finds Head), or an InputError in the options' words."""
    from keyposes.animation import find_joint
    from keyposes.exceptions import JointNameError

    names = list(anim.names)
    try:
        return find_joint(names, name, what, ignore_case=True)
    except JointNameError as e:
        if e.hits:  # the options pick joints by name: which one is meant is unknown
            raise InputError(
                f"{what} {name!r} is ambiguous: {len(e.hits)} joints of the file have that "
                f"name ({', '.join(repr(names[i]) for i in e.hits)}: joints "
                f"{', '.join(map(str, e.hits))} in file order); rename one in the file, or "
                "pick it by index in Python (curve_from_animation(anim, joints=[...]))"
            ) from None
        hint = (f"; did you mean {', '.join(e.close)}?" if e.close else
                f"; the file has {len(names)} joints: {', '.join(names[:6])}"
                + (", ..." if len(names) > 6 else ""))
        raise InputError(f"unknown {what} {name!r}{hint}") from None


def _joint_names(anim, joints):
    if not joints:
        return None
    return [anim.names[check_joint(anim, j)] for j in joints]


@dataclasses.dataclass
class Settings:
    """Everything that decides one run (what the JSON's "settings" records)."""

    mode: str = _defaults.CURVE_MODE
    error: str = _defaults.ERROR
    joints: list | None = None
    rotation_joints: list | None = None
    sigma: float = _defaults.SIGMA
    weighting: str = _defaults.WEIGHTINGS[0]
    step: int = 1
    frames: tuple = (None, None)
    fixed: tuple = ()
    method: str = _defaults.METHODS[0]
    window: int | None = None
    band: int | None = None
    threshold: float | None = None
    uncertified: bool = False
    refine_k: int | None = None
    certify: bool = False
    min_distance: tuple | None = None  # ("frames" or "seconds", value); None: the library's

    def label(self, *, sigma=True):
        parts = [self.mode]
        if self.error != "interp":
            parts.append(f"{self.error} error")
        if self.joints:
            shown = ", ".join(self.joints[:4]) + (", ..." if len(self.joints) > 4 else "")
            parts.append(f"joints {shown}")
        if self.rotation_joints and self.mode != "translation":
            shown = ", ".join(self.rotation_joints[:4])
            shown += ", ..." if len(self.rotation_joints) > 4 else ""
            parts.append(f"locators on {shown}")
        if sigma:
            parts.append(f"sigma {self.sigma:g}")
        if self.weighting != "uniform":
            parts.append(f"{self.weighting} weighting")
        if self.step != 1:
            parts.append(f"step {self.step}")
        if self.method not in ("auto", "exact"):
            parts.append(f"{self.method} method")
        return ", ".join(parts)


def _full_curve(anim, settings):
    from keyposes.curve import curve_from_animation

    rotation_joints = settings.rotation_joints if settings.mode != "translation" else None
    try:
        return curve_from_animation(
            anim, joints=settings.joints, mode=settings.mode, rotation_joints=rotation_joints
        )
    except (ValueError, TypeError) as e:
        raise InputError(one_line(e)) from e


def _frame_indices(all_frames, settings, n_parts, console):
    """Indices into the file's frames: the range, every step-th frame, plus pinned frames."""
    all_frames = np.asarray(all_frames)
    lo = all_frames[0] if settings.frames[0] is None else settings.frames[0]
    hi = all_frames[-1] if settings.frames[1] is None else settings.frames[1]
    inside = np.flatnonzero((all_frames >= lo) & (all_frames <= hi))
    given = ":".join("" if f is None else str(f) for f in settings.frames)
    if inside.size < MIN_FRAMES:
        raise InputError(
            f"--frames {given} selects {inside.size} of the file's frames "
            f"{all_frames[0]}..{all_frames[-1]}; need at least {MIN_FRAMES} frames"
        )
    if hi > all_frames[-1]:  # said (once per command), not silently cut
        warnings.warn(f"--frames {given} goes past the file's last frame {all_frames[-1]}; "
                      f"analysing frames {all_frames[inside[0]]}..{all_frames[inside[-1]]}",
                      UserWarning, stacklevel=2)
    for f in settings.fixed:
        if not (all_frames[inside[0]] <= f <= all_frames[inside[-1]]):
            raise InputError(
                f"pinned frame {f} is outside the analysed frames "
                f"{all_frames[inside[0]]}..{all_frames[inside[-1]]}"
            )
    auto = settings.step is None
    if auto:
        from keyposes import methods

        settings.step = methods.auto_step(settings.method, inside.size,
                                          positions=bool(n_parts[0]), spheres=n_parts[1],
                                          window=settings.window, band=settings.band,
                                          refine_k=settings.refine_k,
                                          certify=settings.certify,
                                          error=settings.error)
    # As curve_from_animation(start=, stop=, step=): range(first, last + 1, step).
    idx = inside[:: settings.step]
    if settings.fixed:
        pins = np.searchsorted(all_frames, np.asarray(settings.fixed))
        bad = [f for f, p in zip(settings.fixed, pins, strict=True)
               if p >= all_frames.size or all_frames[p] != f]
        if bad:
            raise InputError(f"pinned frame {bad[0]} is not a frame of the file")
        idx = np.union1d(idx, pins)
    if idx.size < MIN_FRAMES:
        raise InputError(
            f"--step {settings.step} leaves {idx.size} of the {inside.size} frames; need at "
            f"least {MIN_FRAMES} frames (give a smaller --step)"
        )
    if auto and settings.step > 1:
        console.note(
            f"analysing every {ordinal(settings.step)} frame ({idx.size} of {inside.size}) "
            "to stay quick; --step 1 analyses all"
        )
    return idx


def band_of(settings):
    if settings.band is not None:
        return settings.band
    from keyposes._defaults import BAND

    return BAND


def _work(m, n_parts, settings):
    """methods.work of the run's method on m frames of a curve with n_parts parts."""
    from keyposes import methods

    return methods.work(settings.method, m, positions=bool(n_parts[0]), spheres=n_parts[1],
                        window=settings.window, band=settings.band,
                        refine_k=settings.refine_k, certify=settings.certify,
                        error=settings.error)


def _take(curve, idx):
    """The curve restricted to the frames at ``idx``."""
    from keyposes.curve import Curve

    positions = None if curve.positions is None else np.ascontiguousarray(curve.positions[idx])
    spheres = [np.ascontiguousarray(s[idx]) for s in curve.spheres]
    return Curve(
        positions,
        spheres,
        weights=curve.weights,
        frames=np.asarray(curve.frames)[idx],
        labels=curve.labels,
    )


def _n_parts(curve):
    return (0 if curve.positions is None else 1), len(curve.spheres)


class Run:
    """One analysed curve: the file, the settings, the analysis and the times."""

    def __init__(self, source, anim, settings, curve, result, elapsed):
        self.source = source
        self.anim = anim
        self.settings = settings
        self.curve = curve
        self.result = result
        self.elapsed = elapsed
        self.frames = np.asarray(result.frames)
        self.frame_time = float(anim.frame_time)
        self.first_frame = 0  # a BVH file's frames are numbered from 0

    def method_used(self):
        """The method that ran, why, and the parameters it ran with (for stderr and JSON)."""
        return method_used(self.result, self.settings, self.frames.size)

    def time_of(self, frames):
        return (np.asarray(frames) - self.first_frame) * self.frame_time

    def min_distance(self):
        """--min-distance in analysed frames (rows of the diagram), or None (the default)."""
        if self.settings.min_distance is None:
            return None
        unit, value = self.settings.min_distance
        frames = value / self.frame_time if unit == "seconds" else value
        return frames / self.settings.step

    def moves(self):
        """Whether some C_k is above rounding (otherwise no frame matters more than another,
        and analyze warned so)."""
        return not self.result.still

    def keypose_rows(self, n):
        """The n most salient key poses: rank, frame, time, saliency, prominence and gap
        (the rank's margin over the next, a near tie below ``NEAR_TIE``)."""
        spikes = self.result.diagram.spikes(n, min_distance=self.min_distance())
        return [
            {
                "rank": r + 1,
                "frame": int(self.frames[i]),
                "time": round(float(self.time_of(self.frames[i])), 6),
                "saliency": float(height),
                "prominence": float(prominence),
                "gap": float(gap),
            }
            for r, (i, height, prominence, gap) in enumerate(
                zip(spikes.frames, spikes.heights, spikes.prominences, spikes.gaps, strict=True))
        ]


def _check_length(anim):
    """The file has enough frames to analyse (said in frames, not in library words)."""
    n = len(anim.positions)
    if n < MIN_FRAMES:
        raise InputError(
            f"{anim.source} has {n} frame(s); need at least "
            f"{MIN_FRAMES} frames to analyse"
        )


def check_locator_joints(rotation_joints, modes):
    """--rotation-joints only with a mode that has rotation locators (the library refuses
    rotation_joints with mode='translation')."""
    if rotation_joints and set(modes) == {"translation"}:
        raise UsageError(
            "--rotation-joints places rotation locators, which --mode translation does not "
            "use; give --mode rotation or both, or drop --rotation-joints"
        )


def prepare(anim, settings, console, *, curve_cache=None):
    """Check the settings against the file, build the curve and subsample it."""
    _check_length(anim)
    settings.joints = _joint_names(anim, settings.joints)
    settings.rotation_joints = _joint_names(anim, settings.rotation_joints)
    check_locator_joints(settings.rotation_joints, [settings.mode])
    if not values.get(settings.error).spheres and settings.mode != "translation":
        raise UsageError(
            f"--error {settings.error} works on joint positions only; use it with --mode "
            "translation"
        )
    key = (settings.mode, tuple(settings.joints or ()), tuple(settings.rotation_joints or ()))
    if curve_cache is not None and key in curve_cache:
        full = curve_cache[key]
    else:
        full = _full_curve(anim, settings)
        if curve_cache is not None:
            curve_cache[key] = full
    idx = _frame_indices(full.frames, settings, _n_parts(full), console)
    return _take(full, idx)


def compute(source, anim, settings, curve, console, *, k_max=None):
    """Run the analysis of a prepared curve, inside a progress phase."""
    from keyposes import analyze

    n = len(curve.frames)
    check_exact_fits(n, settings, k_max)
    fixed = tuple(int(i) for i in np.searchsorted(curve.frames, settings.fixed))
    t0 = time.perf_counter()
    label = f"analysing {n} frames"
    from keyposes.methods import SECONDS_PER_EVALUATION

    expected = _work(n, _n_parts(curve), settings) * SECONDS_PER_EVALUATION
    extra = {}
    if settings.method != "auto":
        extra["method"] = settings.method
    if settings.window is not None:
        extra["window"] = settings.window
    if settings.band is not None:
        extra["band"] = settings.band
    if settings.threshold is not None:
        extra["threshold"] = settings.threshold
    if settings.uncertified:
        extra["uncertified"] = True
    if settings.refine_k is not None:
        extra["refine_k"] = settings.refine_k
    if settings.certify:
        extra["certify"] = True
    with console.phase(label, expected) as phase, phase.watch_compiling():
        if settings.method in ("segmented", "banded", "refined", "auto"):
            extra["progress"] = phase.hook
        try:
            result = analyze(
                curve, error=settings.error, sigma=settings.sigma, fixed=fixed, k_max=k_max,
                weighting=settings.weighting, **extra
            )
        except (ValueError, TypeError, ArithmeticError) as e:
            raise analysis_failed(e, k_option=k_max is not None) from e
        except MemoryError:
            raise InputError(out_of_memory(n, settings)) from None
    done = Run(source, anim, settings, curve, result, time.perf_counter() - t0)
    note = method_note(done.method_used())
    if note:
        console.note_at_end(note)
    return done


def analyze_take(source, anim, settings, console, *, curve_cache=None, k_max=None):
    curve = prepare(anim, settings, console, curve_cache=curve_cache)
    return compute(source, anim, settings, curve, console, k_max=k_max)


def settings_from(args):
    """The run's Settings from the command line; a UsageError for a long-take option that the
    --method asked for does not use (with --method auto they wait for a long take)."""
    method = args.method
    if method != "auto":
        from keyposes import methods

        given = {name: getattr(args, name, None) for name in methods.METHOD_SETTINGS}
        for name, users in methods.unused_settings(method, **given):
            raise UsageError(f"--{name.replace('_', '-')} is an option of the "
                             f"{' and '.join(users)} methods; "
                             f"--method {method} does not use it")
    unset = Settings()  # an option a command lacks takes the run's default (_defaults)

    def given(name):
        value = getattr(args, name, None)
        return getattr(unset, name) if value is None else value

    return Settings(
        mode=given("mode"),
        error=given("error"),
        joints=args.joints,
        rotation_joints=args.rotation_joints,
        sigma=given("sigma"),
        weighting=given("weighting"),
        step=args.step,
        frames=args.frames or unset.frames,
        fixed=tuple(sorted(set(args.fixed))),
        method=args.method,
        window=args.window,
        band=args.band,
        threshold=given("threshold"),
        uncertified=bool(given("uncertified")),
        refine_k=given("refine_k"),
        certify=bool(given("certify")),
        min_distance=given("min_distance"),
    )
