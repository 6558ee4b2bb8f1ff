"""What a run says about itself: which method ran and why, near ties, failures in the
command line's words (options, not Python parameters)."""

from __future__ import annotations

from keyposes import _defaults
from keyposes.cli.errors import InputError, one_line


def resolved_method(m, settings):
    """The method that runs on m frames (the library's one "auto" rule)."""
    from keyposes import methods

    return methods.resolve(settings.method, m, settings.error)


def ordinal(n):
    """1st, 2nd, 3rd, 4th, ..., 11th, 12th, 13th, 21st, ..."""
    if n % 100 in (11, 12, 13):
        return f"{n}th"
    return f"{n}{ {1: 'st', 2: 'nd', 3: 'rd'}.get(n % 10, 'th') }"


def near_ties(rows):
    """A note naming the ranks that are near ties with the next one, or None."""
    from keyposes.diagram import NEAR_TIE

    tied = [r["rank"] for r in rows[:-1] if r["gap"] < NEAR_TIE]
    if not tied:
        return None
    pairs = ", ".join(f"{k} and {k + 1}" for k in tied)
    return (f"near ties: ranks {pairs} differ by less than {100 * NEAR_TIE:g}% in saliency; "
            "read their order as uncertain")


def method_used(result, settings, n):
    """``{"name", "requested", "reason", "parameters"}`` of one analysis of n frames.

    ``reason`` says why the method ran: the one asked for, the automatic rule (with the
    numbers it compared), or a fallback the library made (a window or band covering the
    take, or a take that fits the refined method's subsample, runs the exact method).
    ``parameters`` are the values the method ran with, the defaults filled in; an analysis
    that reports its own (``result.parameters``: the refined method's step and the k ranges
    of its parts) is believed.
    """
    ran = str(result.method)
    requested = settings.method
    if requested == "auto":
        from keyposes import methods

        chosen, why = methods.auto_choice(n, settings.error)
        reason = f"auto: {why}"
    else:
        chosen = resolved_method(n, settings)
        reason = f"--method {requested}"
    if ran != chosen:
        if chosen == "refined":
            reason += (f"; the take fits the refined method's subsample of "
                       f"{_defaults.REFINE_FRAMES} frames, so the exact method ran")
        else:
            what = "--window" if chosen == "segmented" else "--band"
            reason += f"; the {chosen} method's {what} covers the take, so the exact method ran"
    own = result.parameters
    if own is not None:
        parameters = dict(own)
    elif ran == "segmented":
        parameters = {"window": settings.window or _defaults.WINDOW,
                      "threshold": settings.threshold or _defaults.THRESHOLD}
    elif ran == "banded":
        parameters = {"band": settings.band or _defaults.BAND,
                      "uncertified": bool(settings.uncertified)}
    else:
        parameters = {}
    parameters["k_max"] = int(result.selections.k_max)
    return {"name": ran, "requested": requested, "reason": reason, "parameters": parameters}


def refined_parts(p):
    """The refined method's parts in words, from its parameters (see method_used)."""
    step = p["step"]
    parts = []
    if "refined_k" in p:
        lo, hi = p["refined_k"]
        parts.append(f"k {lo}..{hi} by the exact DP on every {ordinal(step)} frame, each "
                     f"keyframe then refined within +-{p['refine_window']} frames at full "
                     "resolution")
    if "subsample_k" in p:
        lo, hi = p["subsample_k"]
        dp = "that DP" if "refined_k" in p else f"the exact DP on every {ordinal(step)} frame"
        parts.append(f"k {lo}..{hi} by {dp} alone")
    if "segmented_k" in p:
        a, b = p["segmented_k"]
        parts.append(f"k {a}..{b} also by the segmented method (--window {p['window']}), "
                     "the better set kept")
    if "certified_k" in p:
        a, b = p["certified_k"]
        parts.append(f"the banded DP (--band {p['band']}) proves k {a}..{b} where certified")
    return "; ".join(parts) + "; every C_k is the true error of its set"


def method_note(used):
    """The stderr line about the method, or None when it says nothing new (the exact method
    on a take short enough for it, as asked)."""
    if used["name"] == "exact" and "so the exact method ran" not in used["reason"]:
        return None
    p = used["parameters"]
    if used["name"] == "refined":
        return f"method: refined ({used['reason']}): {refined_parts(p)}"
    shown = ", ".join(f"{k} {v}" for k, v in p.items() if k != "k_max")
    return f"method: {used['name']} ({used['reason']}{'; ' + shown if shown else ''})"


def method_title(run):
    """What the picture's title says about the method: "" for the exact method, else e.g.
    "refined method, approximate" (the status of the k shown where one is given)."""
    ran = str(run.result.method)
    if ran == "exact":
        return ""
    if ran == "refined":
        p = run.result.parameters
        proven = " or certified" if "certified_k" in p else ""
        return f"refined method (subsample step {p['step']}; C_k approximate{proven})"
    return f"{ran} method" + (", approximate" if ran == "segmented" else "")


def check_exact_fits(n, settings, k_max=None, d=None):
    """Before any work: an InputError saying what the exact method would need when it would
    run on n frames and this machine lacks the memory."""
    from keyposes import methods

    if resolved_method(n, settings) != "exact":
        return
    nbytes, seconds = methods.exact_needs(n, k_max, d, settings.error)
    avail = methods.available_memory()
    if avail is not None and nbytes > methods.MEMORY_SHARE * avail:
        asked = "--method exact" if settings.method == "exact" else "the exact method"
        raise InputError(
            f"{asked} on {n} analysed frames needs about {methods.gib(nbytes)} of memory and "
            f"about {methods.duration(seconds)}; this machine has {methods.gib(avail)} "
            "available. Use --method refined (every k; small k close to the optimum) or "
            "auto, or fewer frames (--step, --frames), or a smaller largest -k")


def out_of_memory(n, settings):
    what = f"out of memory analysing {n} frames"
    if resolved_method(n, settings) == "exact":
        from keyposes import methods

        nbytes, _ = methods.exact_needs(n, error=settings.error)
        what += f" (the exact method needs about {methods.gib(nbytes)})"
    return what + "; analyse fewer frames (--step, --frames) or use --method refined"


# The library's parameters that the analysing commands offer as options.
OPTIONS = {"band": "--band", "window": "--window", "threshold": "--threshold",
           "sigma": "--sigma", "uncertified": "--uncertified", "refine_k": "--refine-k",
           "certify": "--certify"}


def option_words(*, k_option):
    """How the command line spells a library parameter in a ParameterError or
    ParameterWarning (``spell`` of their ``words``): ``band=300`` is ``--band 300``.

    ``k_option``: the largest -k is the library's k_max (select); elsewhere no option sets
    it, and it is left out of "raise k_max or band".
    """

    def spell(name, value, form):
        if name == "k_max":
            if form == "name":
                return "the largest -k" if k_option else ""
            return f"-k {value}" if k_option else f"the largest k ({value})"
        option = OPTIONS.get(name)
        if option is None:
            return None  # not an option: the library's own spelling
        return option if form in ("name", "set") else f"{option} {value}"

    return spell


def cli_words(e, *, k_option):
    """A library error or warning as one line in the command line's words: a
    ParameterError/ParameterWarning spelt with the options (no wording is read); the
    segmented method's cuts also point to the methods that give every k."""
    from keyposes.exceptions import ParameterError, ParameterWarning

    if not isinstance(e, ParameterError | ParameterWarning):
        return one_line(e)
    text = " ".join(e.words(option_words(k_option=k_option)).split())
    if e.kind == "segmented_cuts":
        text += "; --method refined or auto gives every k"
    return text


def analysis_failed(e, *, k_option):
    """The InputError for an error the library raised while analysing."""
    if isinstance(e, ArithmeticError):  # a numerical failure, not a refusal: say so
        return InputError(f"the analysis failed with these settings ({type(e).__name__}: "
                          f"{one_line(e)}); try other values, e.g. of --sigma")
    return InputError(cli_words(e, k_option=k_option))
