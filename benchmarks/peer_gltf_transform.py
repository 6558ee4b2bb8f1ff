"""glTF Transform's ``resample`` against keyposes' glb at equal keys and at equal bytes
(benchmark only; needs pygltflib and the npm package ``@gltf-transform/cli``).

    python benchmarks/peer_gltf_transform.py --cli PATH/gltf-transform TAKE.bvh [...]

For each take: the original keyed at every frame (LINEAR samplers, ``write_gltf(...,
interpolation="linear")`` of a reduction keeping every frame) is resampled with
``gltf-transform resample --tolerance T`` for several T (per-value key removal on LINEAR
samplers, the usual way to shrink glTF animation); its keys (summed over samplers), bytes and
the max / mean joint-position error of the resampled file's playback (glTF spec: lerp, slerp,
Hermite for CUBICSPLINE; evaluated here, node tree forward kinematics) are set beside
keyposes' default reduction (the keys ``keyposes reduce`` keeps: refined) written as a cubic
glb with the same number of keys (k = keys / samplers) and with at most the same bytes.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

import keyposes
from keyposes.io.gltf import write_gltf

sys.path.insert(0, str(Path(__file__).parent))
from bench_reduce import default_reduction, default_selection  # noqa: E402

TOLERANCES = (1e-4, 1e-3, 3e-3, 1e-2, 3e-2)


def _accessor(g, index):
    acc = g.accessors[index]
    view = g.bufferViews[acc.bufferView]
    width = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}[acc.type]
    start = (view.byteOffset or 0) + (acc.byteOffset or 0)
    data = np.frombuffer(g.binary_blob(), dtype=np.float32, count=acc.count * width,
                         offset=start)
    return data.reshape(acc.count, width).astype(np.float64)


def _sample(times, out, t, how, rotation):
    k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, max(len(times) - 2, 0))
    if len(times) == 1:
        return np.repeat(out[-1:] if how != "CUBICSPLINE" else out[1:2], t.size, axis=0)
    s = np.clip((t - times[k]) / (times[k + 1] - times[k]), 0, 1)[:, None]
    if how == "CUBICSPLINE":
        a, v, b = out[0::3], out[1::3], out[2::3]
        td = (times[k + 1] - times[k])[:, None]
        return ((2 * s**3 - 3 * s**2 + 1) * v[k] + td * (s**3 - 2 * s**2 + s) * b[k]
                + (-2 * s**3 + 3 * s**2) * v[k + 1] + td * (s**3 - s**2) * a[k + 1])
    if how == "STEP":
        return out[k]
    a, b = out[k], out[k + 1]
    if not rotation:
        return (1 - s) * a + s * b
    dot = np.einsum("ij,ij->i", a, b)[:, None]
    b = np.where(dot < 0, -b, b)
    theta = np.arccos(np.clip(np.abs(dot), 0, 1))
    sin = np.where(theta < 1e-6, 1.0, np.sin(theta))
    wa = np.where(theta < 1e-6, 1 - s, np.sin((1 - s) * theta) / sin)
    wb = np.where(theta < 1e-6, s, np.sin(s * theta) / sin)
    return wa * a + wb * b


def glb_playback(path, names, n_frames, frame_time):
    """Joint positions (n_frames, J, 3) of the joints `names` playing a .glb by the spec;
    its keys summed over samplers."""
    import pygltflib
    from scipy.spatial.transform import Rotation

    g = pygltflib.GLTF2().load(str(path))
    t = np.arange(n_frames) * frame_time
    nodes = g.nodes
    trans = [np.tile(np.array(n.translation or [0, 0, 0], float), (n_frames, 1)) for n in nodes]
    rot = [np.tile(np.array(n.rotation or [0, 0, 0, 1], float), (n_frames, 1)) for n in nodes]
    keys = 0
    for ch in g.animations[0].channels:
        smp = g.animations[0].samplers[ch.sampler]
        times, out = _accessor(g, smp.input)[:, 0], _accessor(g, smp.output)
        keys += times.size
        value = _sample(times, out, t, smp.interpolation, ch.target.path == "rotation")
        if ch.target.path == "rotation":
            rot[ch.target.node] = value / np.linalg.norm(value, axis=1, keepdims=True)
        elif ch.target.path == "translation":
            trans[ch.target.node] = value
    parent = {c: j for j, n in enumerate(nodes) for c in (n.children or [])}
    order, seen = [], set()

    def visit(j):
        if j in seen:
            return
        if j in parent:
            visit(parent[j])
        seen.add(j)
        order.append(j)

    for j in range(len(nodes)):
        visit(j)
    pos, glob = {}, {}
    for j in order:
        local = Rotation.from_quat(rot[j])
        if j in parent:
            p = parent[j]
            pos[j] = pos[p] + glob[p].apply(trans[j])
            glob[j] = glob[p] * local
        else:
            pos[j], glob[j] = trans[j], local
    index = {n.name: j for j, n in enumerate(nodes)}
    return np.stack([pos[index[name]] for name in names], axis=1), keys


def rows_for(anim, name, cli, tmp):
    full = keyposes.reduce(anim, np.arange(anim.n_frames))
    dense = write_gltf(full, tmp / f"{name}_dense.glb", interpolation="linear")
    selection, _ = default_selection(anim)
    rows = []
    for tol in TOLERANCES:
        out = tmp / f"{name}_{tol:g}.glb"
        subprocess.run([cli, "resample", str(dense), str(out), "--tolerance", repr(tol)],
                       check=True, capture_output=True, text=True)
        pos, keys = glb_playback(out, anim.names, anim.n_frames, anim.frame_time)
        err = np.linalg.norm(pos - anim.positions, axis=-1)
        samplers = 0
        cells = []
        for how in ("keys", "bytes"):
            k = max(2, round(keys / (1 + sum(1 for c in anim.channels if c))))
            while True:
                red = default_reduction(anim, selection.keyframes(min(k, anim.n_frames)))
                ours = write_gltf(red, tmp / f"{name}_kp.glb")
                kpos, kkeys = glb_playback(ours, anim.names, anim.n_frames, anim.frame_time)
                size = ours.stat().st_size
                if how == "keys" or size <= out.stat().st_size or k <= 2:
                    break
                k = max(2, int(k * 0.9))
            kerr = np.linalg.norm(kpos - anim.positions, axis=-1)
            samplers = kkeys // red.keyframes.size
            cells.append((kkeys, size, float(kerr.max()), float(kerr.mean())))
        rows.append((name, tol, keys, out.stat().st_size, float(err.max()), float(err.mean()),
                     samplers, cells))
    return rows


def table(rows) -> str:
    out = ["| take | resample tolerance | resample keys / bytes | resample max / mean | "
           "keyposes at equal keys: keys / bytes, max / mean | keyposes at equal bytes: "
           "keys / bytes, max / mean |", "|---|---|---|---|---|---|"]
    for name, tol, keys, size, mx, mean, _s, cells in rows:
        c = [f"{k} / {b}, {a:.3g} / {m:.3g}" for k, b, a, m in cells]
        out.append(f"| {name} | {tol:g} | {keys} / {size} | {mx:.3g} / {mean:.3g} | {c[0]} | "
                   f"{c[1]} |")
    return "\n".join(out)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cli", required=True, help="the gltf-transform executable")
    p.add_argument("takes", nargs="+", metavar="BVH")
    args = p.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for path in args.takes:
            rows += rows_for(keyposes.load_bvh(path), Path(path).stem, args.cli, Path(tmp))
            print(table(rows), flush=True)


if __name__ == "__main__":
    main()
