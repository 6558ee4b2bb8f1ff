"""A measure of key poses: how close the top-n key poses fall to physical events.

    PYTHONPATH=src python benchmarks/bench_events.py [--quick]

Takes: the bundled CMU clip (events detected from its joints by keyposes.detect_events) and
three synthetic BVH takes with known events: a bouncing ball (contacts, apexes), a pendulum
(the two extremes of each swing, the lowest passes) and a scripted jump (crouch, take-off,
apex, landing, absorb). For each take and curve (translation; rotation locators), the n
most salient key poses of the uniform and the gain-weighted diagram, with n = the number of
events, against two baselines: n evenly spaced frames, and the n deepest local minima of the
overall joint speed. Scores: precision and recall under a one-to-one matching within a
tolerance (keyposes.event_scores). Prints a Markdown table (benchmarks/README.md has it).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import keyposes
from keyposes.events import event_scores, speed_minima
from keyposes.io.bvh import parse_bvh

FPS = 60
TOLERANCES = (0.05, 0.1)  # seconds
ROT6 = "Xposition Yposition Zposition Zrotation Xrotation Yrotation"


def bvh_text(joints, motion, fps):
    """BVH text: joints = [(name, parent index or -1, offset, channels str, end offset)]."""
    lines = ["HIERARCHY"]
    children = {i: [j for j, jt in enumerate(joints) if jt[1] == i] for i in range(len(joints))}

    def emit(i, depth):
        name, parent, off, chans, end = joints[i]
        pad = "  " * depth
        lines.append(f"{pad}{'ROOT' if parent < 0 else 'JOINT'} {name}")
        lines.append(pad + "{")
        lines.append(f"{pad}  OFFSET {off[0]:g} {off[1]:g} {off[2]:g}")
        lines.append(f"{pad}  CHANNELS {len(chans.split())} {chans}")
        for c in children[i]:
            emit(c, depth + 1)
        if end is not None:
            lines.extend([f"{pad}  End Site", pad + "  {", f"{pad}    OFFSET {end[0]:g} "
                          f"{end[1]:g} {end[2]:g}", pad + "  }"])
        lines.append(pad + "}")

    emit(0, 0)
    lines += ["MOTION", f"Frames: {motion.shape[0]}", f"Frame Time: {1.0 / fps:.10g}"]
    lines += [" ".join(f"{v:.6f}" for v in row) for row in motion]
    return "\n".join(lines) + "\n"


def bouncing_ball(fps=FPS, period=1.0, bounces=6, restitution=0.85, height=10.0,
                  radius=1.0, speed=6.0):
    """Bounces that lose energy: each flight is ``restitution`` times shorter than the last
    (so the events are not evenly spaced). Events: the inner contacts and every apex."""
    periods = period * restitution ** np.arange(bounces)
    starts = np.r_[0.0, np.cumsum(periods)]
    t = np.arange(int(starts[-1] * fps) + 1) / fps
    q = np.minimum(np.searchsorted(starts, t, side="right") - 1, bounces - 1)
    u = (t - starts[q]) / periods[q]
    y = radius + 4 * height * (periods[q] / period) ** 2 * u * (1 - u)
    x = speed * t
    roll = -np.degrees(x / radius)
    zero = np.zeros_like(t)
    motion = np.column_stack([x, y, zero, roll, zero, zero])
    joints = [("Ball", -1, (0, 0, 0), ROT6, (0, radius, 0))]
    contact = np.round(starts[1:-1] * fps).astype(int)
    apex = np.round((starts[:-1] + periods / 2) * fps).astype(int)
    events = np.unique(np.r_[contact, apex])
    return parse_bvh(bvh_text(joints, motion, fps).encode(), source="ball"), events


def pendulum(fps=FPS, period=1.2, duration=2.6, phase=1.0, amplitude=50.0, length=10.0):
    """A swinging pendulum started at ``phase`` (radians into its cycle). Events: the
    extremes (the bob stops) and the lowest passes (it is fastest)."""
    t = np.arange(int(round(duration * fps)) + 1) / fps
    w = 2 * np.pi / period
    theta = amplitude * np.cos(w * t + phase)
    zero = np.zeros_like(t)
    motion = np.column_stack([zero, zero, zero, theta, zero, zero, zero, zero, zero])
    joints = [("Pivot", -1, (0, 0, 0), ROT6, None),
              ("Bob", 0, (0, -length, 0), "Zrotation Xrotation Yrotation", (0, -1, 0))]
    m = np.arange(0, 20)
    extremes = (m * np.pi - phase) / w
    lowest = ((m + 0.5) * np.pi - phase) / w
    ev = np.round(np.r_[extremes, lowest] * fps).astype(int)
    ev = ev[(ev > 0) & (ev < t.size - 1)]
    return parse_bvh(bvh_text(joints, motion, fps).encode(), source="pendulum"), np.unique(ev)


def _ease(t, keys):
    """Piecewise cosine-eased interpolation through (time, value) keys."""
    kt, kv = np.array(keys, dtype=float).T
    out = np.empty_like(t)
    for q in range(kt.size - 1):
        m = (t >= kt[q]) & (t <= kt[q + 1])
        s = (t[m] - kt[q]) / (kt[q + 1] - kt[q])
        out[m] = kv[q] + (kv[q + 1] - kv[q]) * (1 - np.cos(np.pi * s)) / 2
    out[t > kt[-1]] = kv[-1]
    return out


def scripted_jump(fps=FPS, thigh=4.0, shin=4.0, apex_gain=3.0):
    """Stand, crouch (lowest 0.9 s), take off (1.2 s), apex (1.5 s), land (1.8 s), absorb
    (lowest 2.1 s), stand (2.5 s), hold to 3 s."""
    t = np.arange(int(3.0 * fps) + 1) / fps
    bend = _ease(t, [(0, 0), (0.5, 0), (0.9, 70), (1.2, 0), (1.5, 40), (1.8, 0), (2.1, 70),
                     (2.5, 0), (3.0, 0)])
    legs = thigh * np.cos(np.radians(bend / 2)) + shin * np.cos(np.radians(bend / 2))
    h = legs + 0.5
    flight = (t > 1.2) & (t < 1.8)
    tau = t[flight] - 1.2
    g = 2 * apex_gain / 0.3**2
    h[flight] = thigh + shin + 0.5 + g * 0.3 * tau - 0.5 * g * tau**2
    zero = np.zeros_like(t)
    cols = [zero, h, zero, zero, zero, zero]
    for _side in (0, 1):  # hip flexion, knee, ankle (Zrotation Xrotation Yrotation each)
        cols += [zero, bend / 2, zero, zero, -bend, zero, zero, bend / 2, zero]
    cols += [zero, zero, zero, zero, zero, zero]  # spine, head
    motion = np.column_stack(cols)
    r3 = "Zrotation Xrotation Yrotation"
    joints = [("Hips", -1, (0, 0, 0), ROT6, None)]
    for side, x in (("Left", 1.0), ("Right", -1.0)):
        base = len(joints)
        joints += [(f"{side}UpLeg", 0, (x, 0, 0), r3, None),
                   (f"{side}Leg", base, (0, -thigh, 0), r3, None),
                   (f"{side}Foot", base + 1, (0, -shin, 0), r3, (0, -0.5, 1.0))]
    joints += [("Spine", 0, (0, 1, 0), r3, None), ("Head", len(joints), (0, 5, 0), r3,
                                                     (0, 1, 0))]
    events = np.round(np.array([0.9, 1.2, 1.5, 1.8, 2.1]) * fps).astype(int)
    return parse_bvh(bvh_text(joints, motion, fps).encode(), source="jump"), events


def bundled(step):
    anim = keyposes.sample("jumps")
    ev = keyposes.detect_events(anim)
    keep = {k: v for k, v in ev.items() if k != "all"}
    return anim, ev["all"], keep


def _rows(name, anim, events, step, curves, tolerances):
    rows = []
    for label, opts in curves:
        curve = keyposes.curve_from_animation(anim, step=step, **opts)
        t0 = time.perf_counter()
        res = keyposes.analyze(curve, method="exact")
        gain = keyposes.saliency_diagram(res.selections, weighting="gain", curve=curve)
        secs = time.perf_counter() - t0
        frames = curve.frames
        inner = events[(events > frames[0]) & (events < frames[-1])]
        n = inner.size
        N = frames.size
        picks = {
            "uniform diagram": frames[res.diagram.keyposes(n)],
            "gain diagram": frames[gain.keyposes(n)],
            "even spacing": frames[np.round(np.linspace(0, N - 1, n + 2)[1:-1]).astype(int)],
            "speed minima": frames[speed_minima(
                anim.positions[frames].reshape(N, -1), n)],
        }
        for method, kp in picks.items():  # a diagram may have fewer spikes than n
            scores = [event_scores(kp, inner, tol / anim.frame_time) for tol in tolerances]
            rows.append((name, label, method, n, kp.size, scores, secs))
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="bundled clip at step 8, "
                    "translation only")
    args = ap.parse_args(argv)
    trans = [("translation", {"mode": "translation"})]
    rot = [("rotation", {"mode": "rotation"})]
    rows = []
    for name, (anim, ev) in (("bouncing ball", bouncing_ball()), ("pendulum", pendulum()),
                             ("scripted jump", scripted_jump())):
        rows += _rows(name, anim, ev, 1, trans + rot, TOLERANCES)
    anim, ev, kinds = bundled(4)
    joints8 = ["Hips", "LeftLeg", "RightLeg", "LeftFoot", "RightFoot", "LeftForeArm",
               "RightForeArm", "Head"]
    curves = trans if args.quick else trans + [
        ("rotation (8 joints)", {"mode": "rotation", "rotation_joints": joints8,
                                 "joints": joints8})]
    step = 8 if args.quick else 4
    rows += _rows(f"CMU 01_01 (step {step})", anim, ev, step, curves, TOLERANCES)
    print("events on the bundled clip:", {k: int(v.size) for k, v in kinds.items()})
    tol_head = " | ".join(f"P / R at {int(tol * 1000)} ms" for tol in TOLERANCES)
    print(f"\n| take | curve | frames chosen by | events | chosen | {tol_head} |")
    print("|---|---|---|---|---|" + "---|" * len(TOLERANCES))
    for name, label, method, n, m, scores, _ in rows:
        cells = " | ".join(f"{p:.2f} / {r:.2f}" for p, r in scores)
        print(f"| {name} | {label} | {method} | {n} | {m} | {cells} |")


if __name__ == "__main__":
    main()
