"""``keyposes reduce FILE (-k K | --max-error VALUE[%]) --out OUT``: keep the optimal keyframes,
fit cubic in-betweens to every channel, write the reduced motion (BVH or glTF) and its keys."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from keyposes._defaults import (
    CURVE_MODE,
    ERROR,
    GLTF_INTERPOLATIONS,
    GLTF_ROTATION_KEYS,
    REDUCE_ERROR,
    REDUCE_REFINE,
    REDUCE_TANGENTS,
    ROTATION_FORMS,
    TANGENTS,
)
from keyposes.cli.errors import InputError, UsageError, one_line
from keyposes.cli.options import (
    Formatter,
    add_curve_options,
    add_input,
    add_keys_choice,
    int_at_least,
    tolerance,
    wrap,
)
from keyposes.cli.output import check_outputs, emit, save_figures, write_atomically
from keyposes.cli.run import load, settings_from
from keyposes.cli.select import chosen_keyframes, tolerance_in_units

OUT_SUFFIXES = (".bvh", ".bvh.gz", ".glb")  # .bvh.gz written gzip-compressed, as write_bvh

EPILOG = """\
examples:
  keyposes reduce walk.bvh -k 40 --out walk_40.bvh
  keyposes reduce walk.bvh --max-error 2% --out walk.glb --keys walk_keys.json --plot walk.png
  keyposes reduce walk.bvh -k 40 --error interp --out walk_40.bvh    # select's own keys
  keyposes reduce walk.bvh -k 40 --breakdowns 0.5 --tangents continuous --out walk_40.bvh
"""


def add_parser(sub):
    p = sub.add_parser(
        "reduce",
        help="keep the optimal keyframes, fit cubic in-betweens, write the reduced motion",
        description=wrap(
            "Keep the keyframes 'keyposes select' chooses (the same analysis options give "
            "the same frames), fit a cubic through them on every channel of the file "
            "(tangents by least squares against the frames between), rebuild the motion "
            "and report how far every joint strays from the original. With joint positions "
            "(--mode translation) the keys are scored by --error cubic unless --error says "
            "otherwise: the cubic fitted to each interval, what the reduction plays between "
            "two keys ('keyposes select --error cubic' prints the same frames). "
            "Then each key moves by up to --refine frames where the reduction plays closer. "
            "--max-error VALUE "
            "takes the fewest keyframes with C_k <= VALUE, or, refined, fewer whose refined "
            "keys play within VALUE (a bisection over k), and then adds breakdown keys "
            "until the rebuilt motion is within VALUE too. VALUE is in the file's length "
            "unit, or with % in percent of the skeleton's height."),
        epilog=EPILOG,
        formatter_class=Formatter,
    )
    add_input(p)
    add_keys_choice(p, many=False)
    add_curve_options(p)
    p.set_defaults(error=None)  # REDUCE_ERROR for joint positions, else the analysis default
    g = p.add_argument_group("reduction")
    g.add_argument("--tangents", choices=TANGENTS, default=REDUCE_TANGENTS,
                   help="one slope per key shared by both sides, or independent in/out "
                        "slopes (default: broken, the closer fit)")
    g.add_argument("--rotations", choices=ROTATION_FORMS, default=ROTATION_FORMS[0],
                   help="fit each joint's rotation as a quaternion curve (no gimbal lock), "
                        "or each Euler channel on its own (for rigs keyed in Euler angles)")
    g.add_argument("--refine", type=int_at_least(0), metavar="FRAMES",
                   help="move each key by up to FRAMES frames where that lowers the "
                        "reduction's own error (its max, then its mean under that max; "
                        "exact among those moves with broken tangents); 0 keeps the "
                        f"selection's keys (default: {REDUCE_REFINE} with broken tangents, "
                        "0 otherwise)")
    g.add_argument("--breakdowns", type=tolerance, metavar="VALUE[%]",
                   help="add keys where the rebuilt motion misses by more than VALUE "
                        "(file units, or %% of the skeleton's height)")
    g = p.add_argument_group("output")
    g.add_argument("--out", required=True, metavar="OUT.bvh|OUT.glb",
                   help="the reduced motion: a BVH file (.bvh.gz: compressed), or glTF "
                        "binary with the keys (needs pygltflib: pip install "
                        "\"keyposes[gltf]\")")
    g.add_argument("--gltf-rotations", choices=GLTF_ROTATION_KEYS,
                   default=GLTF_ROTATION_KEYS[0],
                   help="glTF: rotations keyed at the keys (tangents fitted to the take's "
                        "quaternions) or at every frame (reproduces the rebuilt motion)")
    g.add_argument("--gltf-samplers", choices=GLTF_INTERPOLATIONS,
                   help="glTF: CUBICSPLINE samplers with the fitted curves (three.js and "
                        "Babylon.js play them as reported; Blender's importer ignores their "
                        "tangents), or LINEAR, which plays alike everywhere: at the keys "
                        "with --tangents linear, else at every frame (default: cubic, "
                        "linear with --tangents linear)")
    g.add_argument("--keys", metavar="KEYS.json",
                   help="write the keys as JSON: per channel frame, value, in/out tangents")
    g.add_argument("--plot", metavar="PATH",
                   help="picture of the per-frame error with the keys (.png, .svg, .pdf)")
    g.add_argument("-q", "--quiet", action="store_true",
                   help="print nothing on stderr (no progress, notes)")
    p.set_defaults(run=run)
    return p


def _check_paths(args):
    out = Path(args.out)
    if not out.name.lower().endswith(OUT_SUFFIXES):
        raise UsageError(f"--out must be a .bvh, .bvh.gz or .glb file name (the extension "
                         f"picks the format), got {args.out!r}")
    if args.keys is not None and Path(args.keys).suffix.lower() != ".json":
        raise UsageError(f"--keys must be a .json file name, got {args.keys!r}")
    if out.suffix.lower() == ".glb":
        try:
            import pygltflib  # noqa: F401
        except ModuleNotFoundError:
            raise UsageError('--out .glb needs pygltflib: pip install "keyposes[gltf]"') \
                from None
    if args.refine and args.tangents != "broken":
        raise UsageError(f"--refine needs --tangents broken (an interval's curves then depend "
                         f"on its two keys only), got --tangents {args.tangents}")
    check_outputs(args, [args.file])


def run(args, console):
    _check_paths(args)
    if args.error is None:
        translation = getattr(args, "mode", CURVE_MODE) == "translation"
        args.error = REDUCE_ERROR if translation else ERROR
    anim = load(args.file, args.max_read, console)
    settings = settings_from(args)
    result, k, keyframes, tol = chosen_keyframes(args, anim, settings, console)
    refine = args.refine
    if refine is None:
        refine = REDUCE_REFINE if args.tangents == "broken" else 0
    breakdowns = None
    if args.breakdowns is not None:
        breakdowns = tolerance_in_units(args.breakdowns, anim, "--breakdowns")
    elif tol is not None:
        breakdowns = tol  # --max-error holds for the rebuilt motion too
    import keyposes

    k_tol = k
    if tol is not None and refine and args.breakdowns is None:
        k, keyframes = _fewer_keys(result, anim, k, keyframes, tol, refine, args, console)
    with console.phase(f"fitting {len(keyframes)} keys"):
        try:
            red = keyposes.reduce(anim, keyframes, tangents=args.tangents,
                                  breakdowns=breakdowns, rotations=args.rotations,
                                  refine=refine)
        except (ValueError, TypeError) as e:
            raise InputError(one_line(e)) from e
    _write(args, red, console)
    if args.plot:
        from keyposes.plot import plot_reduction

        with console.phase("drawing the picture", expected=1.5):
            fig = plot_reduction(red, title=Path(args.file).name)
        save_figures([(fig, Path(args.plot))], console)
    emit(_summary(red, k, result, args, k_tol))
    return 0


def _fewer_keys(result, anim, k, keyframes, tol, refine, args, console):
    """(k, keyframes): with --max-error and the refinement, fewer keys than the k with
    C_k <= tol may play within tol once refined; a bisection over the selection's k <= k
    (refine.fewest_within) finds such a k, or keeps k."""
    from keyposes.reduction.refine import Playback, fewest_within

    sel = result.result.selections
    first, last = int(keyframes[0]), int(keyframes[-1])

    def frames(kk):
        return np.asarray(result.frames[np.asarray(sel.keyframes(kk), dtype=np.int64)])

    ks = [int(kk) for kk in sel.ks if 2 <= kk <= k and np.isfinite(sel.error(kk))]
    ks = [kk for kk in ks if frames(kk)[0] == first and frames(kk)[-1] == last]
    with console.phase(f"looking for fewer than {k} keys within the tolerance"):
        play = Playback.of(anim, first, last, args.rotations)
        best = fewest_within(play, lambda kk: frames(kk) - first, ks, tol, refine)
    if best is None or best >= k:
        return k, keyframes
    return best, frames(best)


def _write(args, red, console):
    from keyposes.io import format_bvh, keys_dict
    from keyposes.io.gltf import gltf_bytes

    if Path(args.out).suffix.lower() == ".glb":
        try:
            data = gltf_bytes(red, rotation_keys=args.gltf_rotations,
                              interpolation=args.gltf_samplers)
        except ValueError as e:  # values beyond glTF's float32
            raise InputError(f"--out {args.out}: {one_line(e)}") from e
        write_atomically(args.out, lambda f: f.write(data), binary=True)
    elif Path(args.out).suffix.lower() == ".gz":
        import gzip

        data = gzip.compress(format_bvh(red.reconstructed).encode("utf-8"), mtime=0)
        write_atomically(args.out, lambda f: f.write(data), binary=True)
    else:
        text = format_bvh(red.reconstructed)
        write_atomically(args.out, lambda f: f.write(text))
    if args.keys:
        obj = keys_dict(red)
        write_atomically(args.keys, lambda f: f.write(json.dumps(obj, indent=1) + "\n"))
        console.note(f"wrote {args.keys}")


def _summary(red, k, result, args, k_tol=None):
    n = red.animation.n_frames
    span = "" if red.frames.size == n else f" (frames {red.frames[0]}..{red.frames[-1]})"
    extra = f" + {red.breakdowns.size} breakdowns" if red.breakdowns.size else ""
    c_k = result.result.selections.error(k)
    fewer = ("" if k_tol is None or k_tol == k else
             f"; fewer than the {k_tol} with C_k within --max-error: refined, these play "
             "within it")
    return (f"kept {k} of {n} frames{span} (C_k = {c_k:.4g}, {args.error} error{fewer}){extra}, "
            f"{red.fitted_as}: "
            f"{red.error_text()}; wrote {args.out}{_glb_note(args, red)}")


def _glb_note(args, red):
    """Who plays a written .glb as reported."""
    if Path(args.out).suffix.lower() != ".glb":
        return ""
    linear = red.curves.tangents == "linear"
    if linear:
        return " (LINEAR samplers at the keys: plays alike in every glTF client)"
    if args.gltf_samplers == "linear":
        return " (LINEAR samplers at every frame: plays alike in every glTF client)"
    return (" (CUBICSPLINE: three.js and Babylon.js play it as reported; Blender's importer "
            "ignores its tangents: use --gltf-samplers linear, or reduce in Blender with the "
            "keyposes extension)")
