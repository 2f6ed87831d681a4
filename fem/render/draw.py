"""One call, both pictures: :func:`render` checks the output, reads the result, draws the
cross-section (image or animation) and the radial profiles beside it.

Files are written beside their target under a temporary name and moved into place when complete:
a failed drawing leaves no partial file, and an existing file of that name is replaced whole.
"""
import contextlib
from dataclasses import dataclass
from pathlib import Path

from base import outputs
from base.errors import InputError, RunFailed

from .fields import RenderError
from .profiles import render_profiles
from .reader import Result
from .reference import lumped_reference
from .section import render_cross_sections

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg")
ANIMATION_SUFFIXES = (".gif", ".mp4")
MAX_FRAMES = 200  # an animation without --times shows at most this many steps (evenly picked)
FPS_RANGE = (0.1, 100.0)  # frames per second of an animation (a GIF stores frame times in 1/100 s)


class RenderFailed(RunFailed):
    """The drawing itself failed (not the input): nothing was written (exit code 1)."""


def profiles_path(out):
    out = Path(out)
    return out.with_name(out.stem + "_profiles.png")


def check_out(out, profiles=True, result_dir=None):
    """``out`` as a Path if it can be written (suffix case-insensitive; the rules of every output
    file, :func:`base.outputs.output_file`: never a file of the result ``result_dir`` it draws),
    and its profiles file (a derived name: an existing file there is replaced only if the tool
    drew it, :func:`base.outputs.derived_file`), else :class:`RenderError`."""
    files = ("result.xdmf", "result.h5", "summary.json") if result_dir is not None else ()
    inputs = {f"the FE result's {f} being drawn": Path(result_dir) / f for f in files}
    try:
        out = outputs.output_file(out, "--out", inputs=inputs)
        if profiles:
            outputs.derived_file(profiles_path(out), f"--out '{out}': its profiles file", inputs=inputs)
    except InputError as err:
        raise RenderError(str(err)) from None
    suffix = out.suffix.lower()
    if suffix not in IMAGE_SUFFIXES + ANIMATION_SUFFIXES:
        raise RenderError(f"--out '{out}': unknown suffix '{out.suffix}'; use one of "
                          f"{', '.join(IMAGE_SUFFIXES + ANIMATION_SUFFIXES)} (any case)")
    if suffix == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            raise RenderError("an .mp4 needs the imageio-ffmpeg package (pip install imageio-ffmpeg); "
                              "or write a .gif") from None
    return out


def check_fps(fps):
    lo, hi = FPS_RANGE
    if not lo <= fps <= hi:  # also refuses NaN
        raise RenderError(f"--fps must lie in {lo:g}..{hi:g} frames per second (got {fps:g})")
    return fps


@dataclass(frozen=True)
class Rendered:
    out: Path
    profiles: Path | None
    note: str | None
    times: list


def render(result_dir, out, field="theta", times_us=None, window=None, clim=None, fps=8,
           profiles=True, reference=True):
    """Render ``result_dir`` to ``out`` (image or animation) and its radial profiles beside it.

    Returns a :class:`Rendered` (``out``, ``profiles`` path or None, ``note``: why the lumped
    reference is missing, or None; ``times``: the written steps' times shown, s). Bad input raises
    :class:`RenderError` before anything is drawn; a drawing that fails raises :class:`RenderFailed`
    (or the drawing library's error) and leaves no file behind.
    """
    out = check_out(out, profiles, result_dir)
    suffix = out.suffix.lower()
    animate = suffix in ANIMATION_SUFFIXES
    if animate:
        check_fps(fps)
    if suffix == ".mp4" and window and (window[0] % 2 or window[1] % 2):
        raise RenderError(f"an .mp4 needs an even window size (got {window[0]},{window[1]})")
    if clim is not None and not clim[0] < clim[1]:
        raise RenderError(f"--clim: MIN must be < MAX (got {clim[0]:g},{clim[1]:g})")
    result = Result(result_dir)
    try:
        result.check_field(field)
        steps = result.steps_for(times_us, MAX_FRAMES if animate else 4)
        if animate and times_us is None and len(steps) < 2:
            raise RenderError("an animation needs at least two written steps; this run has one")
        frames = result.frames(field, steps)
        note = None
        with contextlib.ExitStack() as stack:  # both files moved into place once both are drawn
            image = stack.enter_context(outputs.staged(out))
            render_cross_sections(result, field, frames, image, window=window, clim=clim, fps=fps,
                                  animate=animate)
            _drew(image, out)
            if profiles:
                ref = None
                if reference:
                    ref, note = lumped_reference(result.scene)
                staged = stack.enter_context(outputs.staged(profiles_path(out)))
                render_profiles(result, field, frames, staged, ref, note)
                _drew(staged, profiles_path(out))
        return Rendered(out, profiles_path(out) if profiles else None, note, [f.t for f in frames])
    finally:
        result.close()


def _drew(path, target):
    """Refuse (:class:`RenderFailed`) a drawing that wrote nothing to ``path``."""
    if not path.is_file() or path.stat().st_size == 0:
        raise RenderFailed(f"drawing '{target}' wrote nothing")
