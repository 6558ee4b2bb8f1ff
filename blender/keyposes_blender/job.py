"""The analysis as a job that leaves Blender's interface alive: sampling on Blender's thread a
few frames per step, then ``keyposes.analyze`` on a worker thread (its kernels release the
GIL), with progress and a cancel that leaves the scene as it was.

The modal operator (``operators.KEYPOSES_OT_analyze``) calls :meth:`AnalysisJob.step` on
each timer event and :meth:`AnalysisJob.cancel` on Esc; without a window (a script in the
background) :meth:`AnalysisJob.run` does the same steps in one call. Nothing in the scene
changes but its current frame until :meth:`AnalysisJob.finish` shows the result, and the
current frame is put back when the sampling ends or is cancelled.
"""

from __future__ import annotations

import threading
import time
import warnings

import numpy as np

from . import run, sampling

#: Seconds of sampling per step (Blender redraws and reads Esc between two steps).
SAMPLE_SECONDS = 0.05

#: Seconds Blender takes to set a frame and read the pose back (``frame_set`` and the
#: depsgraph; measured 1.6 ms for the bundled take's 31 bones), for the progress bar's split.
SECONDS_PER_SAMPLE = 1.6e-3


def _sampling_share(settings, n: int, n_rotation_bones: int) -> float:
    """The sampling's share of the estimated seconds (the analysis' from ``methods.work``)."""
    from keyposes import methods

    spheres = 0 if settings.mode == "TRANSLATION" else 2 * n_rotation_bones
    analysis = methods.SECONDS_PER_EVALUATION * methods.work(
        settings.method.lower(), n, positions=settings.mode != "ROTATION", spheres=spheres)
    sampling = SECONDS_PER_SAMPLE * n
    return float(np.clip(sampling / (sampling + analysis), 0.05, 0.95))


class Cancelled(Exception):
    """The analysis was cancelled (Esc); raised in the worker by the progress hook."""


class AnalysisJob:
    """One analysis of `obj` over the scene's frame range with `settings` (``run.Settings``).

    Checks the settings and the frames at once (ValueError). ``phase`` goes "sampling" ->
    "analyzing" -> "done", or ends "cancelled" or "failed". ``analyze`` replaces
    ``keyposes.analyze`` (tests); ``sample_frames`` samples that many frames per step instead
    of ``SAMPLE_SECONDS`` worth.
    """

    def __init__(self, context, obj, settings, *, analyze=None):
        bones, rot = run.check_settings(obj, settings)
        scene = context.scene
        self.frames, self.frame_step = run.analysis_frames(scene, settings, len(rot))
        self.auto_step = settings.step == 0
        first, last = sampling.frame_range(scene)
        self.n_range = last - first + 1
        self.sampling_share = _sampling_share(settings, len(self.frames), len(rot))
        self.obj, self.settings = obj, settings
        self.object_name = obj.name
        ad = obj.animation_data
        self.action = None if ad is None else ad.action
        names = [b.name for b in obj.pose.bones] if obj.type == "ARMATURE" else [obj.name]
        self.labels = ([names[i] for i in bones], [names[i] for i in rot])
        self.sampler = sampling.Sampler(obj, self.frames, bones, rot)
        self.saved_frame = (scene.frame_current, scene.frame_subframe)
        self.analyze = analyze
        self.sample_frames = None
        self.phase = "sampling"
        self.fraction = 0.0  # of the analysis, set by the worker's progress hook
        self.n_locators = 0
        self.outcome = self.error = None
        self.warnings: list[str] = []
        self._stop = threading.Event()
        self._thread = None

    # -- the steps ---------------------------------------------------------------------

    def step(self, context) -> bool:
        """Do the next piece of work; True once the analysis is done (then :meth:`finish`).
        Raises what the analysis raised (phase "failed")."""
        if self.phase == "sampling":
            self._sample(context)
            return False
        if self.phase == "analyzing":
            if self._thread.is_alive():
                return False
            self._thread.join()
            if self.error is not None:
                self.phase = "failed"
                raise self.error
            self.phase = "done"
            return True
        return self.phase == "done"

    def run(self, context):
        """Every step in this call (no window to come back to): sample all, wait for the
        worker; then :meth:`finish` shows the result."""
        self.sample_frames = len(self.frames)
        while not self.step(context):
            self.wait()

    def wait(self, timeout=None):
        """Wait for the worker to end (at most `timeout` seconds); nothing while sampling."""
        if self._thread is not None:
            self._thread.join(timeout)

    def cancel(self, context):
        """Stop: the sampling at once (the current frame put back), the worker at its next
        progress report (keyposes' kernels poll for it). Nothing of the analysis is shown."""
        self._stop.set()
        if self.phase == "sampling":
            self._restore_frame(context)
        if self.phase in ("sampling", "analyzing"):
            self.phase = "cancelled"

    def note(self) -> str | None:
        """What the automatic step did, when it skipped frames (as the command line says)."""
        if not (self.auto_step and self.frame_step > 1):
            return None
        return (f"analyzing 1 frame in {self.frame_step} ({len(self.frames)} of {self.n_range}) "
                "to stay quick (the automatic Step); Step 1 analyzes all")

    def finish(self, context) -> run.Result:
        """Keep and show the result (markers, list, diagram); the analysis' warnings are in
        ``warnings``."""
        if self.phase != "done":
            raise RuntimeError(f"the analysis is not done (it is {self.phase})")
        scene = context.scene
        result = run.Result(self.outcome, self.frames[0] + np.asarray(self.outcome.frames),
                            self.object_name)
        run.RESULTS[scene.name] = result
        run.show_analysis(scene, result, self.settings.n_poses, action=self.action)
        return result

    # -- what the user sees ----------------------------------------------------------------

    @property
    def progress(self) -> float:
        """The work done, 0..1: the sampling and the analysis in proportion to their
        estimated seconds (:attr:`sampling_share` of the bar is the sampling's)."""
        share = self.sampling_share
        if self.phase == "sampling":
            return share * self.sampler.done / len(self.frames)
        return share + (1.0 - share) * min(max(self.fraction, 0.0), 1.0)

    def status(self) -> str:
        """A line for the status bar."""
        n = len(self.frames)
        if self.phase == "sampling":
            what = f"sampling {self.object_name}: frame {self.sampler.done} of {n}"
        else:
            locators = f", {self.n_locators} rotation locators" if self.n_locators else ""
            what = f"analyzing {n} frames of {self.object_name}{locators}: " \
                   f"{100 * self.fraction:.0f}%"
        return f"keyposes: {what} (Esc to cancel)"

    # -- inside ------------------------------------------------------------------------

    def _sample(self, context):
        if self.sample_frames is not None:
            self.sampler.sample(context, self.sample_frames)
        else:
            end = time.perf_counter() + SAMPLE_SECONDS
            while not self.sampler.finished and time.perf_counter() < end:
                self.sampler.sample(context, 1)
        if self.sampler.finished:
            self._restore_frame(context)
            self._start_worker()

    def _restore_frame(self, context):
        frame, subframe = self.saved_frame
        context.scene.frame_set(frame, subframe=subframe)

    def _start_worker(self):
        positions, rotations = self.sampler.motion()
        if np.ptp(positions, axis=0).max() == 0 and np.ptp(rotations, axis=0).max() == 0:
            self.phase = "failed"
            raise ValueError(f"{self.object_name!r} does not move in frames "
                             f"{self.frames[0]}..{self.frames[-1]}: nothing to analyze")
        s = self.settings
        try:
            curve = sampling.build_curve(positions, rotations, self.frames, mode=s.mode,
                                         labels=self.labels)
        except Exception:
            self.phase = "failed"
            raise
        self.n_locators = len(curve.spheres)
        self.phase = "analyzing"
        self._thread = threading.Thread(target=self._work, args=(curve,), daemon=True,
                                        name="keyposes-analysis")
        self._thread.start()

    def _work(self, curve):
        """The worker thread: keyposes.analyze, its warnings recorded (not printed)."""
        import keyposes

        s = self.settings
        analyze = self.analyze or keyposes.analyze
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                self.outcome = analyze(curve, error=s.error.lower(), sigma=s.sigma,
                                       method=s.method.lower(), progress=self._progress)
            self.warnings = [str(w.message) for w in caught]
        except BaseException as e:  # noqa: BLE001 - handed to Blender's thread by step()
            self.error = e

    def _progress(self, done, total):
        if self._stop.is_set():
            raise Cancelled("the analysis was cancelled")
        if total:
            self.fraction = done / total
