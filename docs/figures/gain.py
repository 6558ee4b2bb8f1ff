"""docs/gain.png: the uniform and the gain-weighted saliency diagram of the bundled clip.

    pip install -e ".[plot]" && python docs/figures/gain.py
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import keyposes  # noqa: E402

OUT = Path(__file__).resolve().parent.parent / "gain.png"
N_KEYPOSES = 8
EDGE = 8  # frames at each end left out of the y range


def main() -> None:
    anim = keyposes.sample("jumps")
    curve = keyposes.curve_from_animation(anim, mode="translation", step=2)
    res = keyposes.analyze(curve, method="exact")
    gain = keyposes.saliency_diagram(res.selections, weighting="gain", table=res.table)
    t = curve.frames * anim.frame_time
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(10, 4.8), constrained_layout=True)
    for ax, diag, name in ((axes[0], res.diagram, "uniform (1/k per keyframe)"),
                           (axes[1], gain, "gain (what each keyframe buys)")):
        ax.plot(t, diag.values, lw=1.0, color="0.2")
        kp = diag.keyposes(N_KEYPOSES)
        ax.plot(t[kp], diag.values[kp], "o", ms=4, color="C3")
        for rank, f in enumerate(kp, 1):
            ax.annotate(str(rank), (t[f], diag.values[f]), textcoords="offset points",
                        xytext=(0, 4), ha="center", fontsize=7, color="C3")
        ax.set_ylabel("saliency")
        ax.set_title(f"{name}: top {N_KEYPOSES} key poses", fontsize=9, loc="left")
        # the clip's first frame jumps away from the second (a capture artefact), so frame 1
        # is in nearly every set and buys much: the axis is scaled to the frames after it
        ax.set_ylim(0, 1.15 * float(diag.values[EDGE:-EDGE].max()))
    axes[1].set_xlabel("time (s)")
    fig.suptitle(f"CMU 01_01 (bundled), translation, every 2nd frame (N = {curve.n_frames}),"
                 f" sigma = {res.diagram.sigma:g}", fontsize=10)
    fig.savefig(OUT, dpi=110)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
