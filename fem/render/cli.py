"""``python -m fem render RESULT_DIR --out FILE [...]``: the command line of the renderer.

Exit codes (:mod:`base.cli`, the convention of all three CLIs): 0 written; 2 bad input (one
``error:`` line naming the argument and what is allowed, nothing written); 1 the drawing failed
(nothing written); 130 interrupted.
"""
import argparse
import math

from base.cli import ArgumentParser, run_command

from .draw import FPS_RANGE, MAX_FRAMES, RenderFailed, render
from .fields import FIELDS, RenderError


def _pair(text, kind, what):
    parts = text.split(",")
    try:
        vals = [kind(p) for p in parts]
    except ValueError:
        vals = []
    if len(vals) != 2:
        raise argparse.ArgumentTypeError(f"{what} must be two numbers 'A,B' (got {text!r})")
    return tuple(vals)


def _window(text):
    w, h = _pair(text, int, "--window")
    if not (64 <= w <= 8192 and 64 <= h <= 8192):
        raise argparse.ArgumentTypeError(f"--window sizes must lie in 64..8192 pixels (got {text!r})")
    return w, h


def _clim(text):
    lo, hi = _pair(text, float, "--clim")
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise argparse.ArgumentTypeError(f"--clim must be finite (got {text!r})")
    return lo, hi


def _times(text):
    """Times in us; ``end`` is the last written frame (``math.inf``)."""
    try:
        vals = [math.inf if p.strip() == "end" else float(p) for p in text.split(",") if p.strip()]
    except ValueError:
        vals = None
    if not vals or not all(math.isfinite(v) or v == math.inf for v in vals):
        raise argparse.ArgumentTypeError(f"--times must be a comma-separated list of times in us or 'end' "
                                          f"(got {text!r})")
    return vals


def _configure(parser):
    parser.add_argument("result_dir", metavar="RESULT_DIR", help="FE result dir (result.xdmf, summary.json)")
    parser.add_argument("--out", required=True, metavar="FILE",
                        help="image (.png/.jpg: the times side by side) or animation (.gif/.mp4); "
                             "the radial profiles go to FILE's stem + '_profiles.png'")
    parser.add_argument("--field", default="theta", metavar="NAME",
                        help=f"field colouring the powder: {', '.join(FIELDS)} (default theta, in %%)")
    parser.add_argument("--times", type=_times, metavar="T1,T2,...",
                        help="times in us, or 'end' for the last frame (the nearest written step is shown); "
                             "default: 4 evenly spread steps for an image, every step (at most "
                             f"{MAX_FRAMES}) for an animation")
    parser.add_argument("--window", type=_window, metavar="W,H",
                        help="image size in pixels (default: 300 a time side by side x 520, at least "
                             "600 wide; 640,600 for an animation)")
    parser.add_argument("--clim", type=_clim, metavar="MIN,MAX",
                        help="colour range in the field's human unit (default: the data's range)")
    parser.add_argument("--fps", type=float, default=8.0,
                        help=f"animation frames per second, {FPS_RANGE[0]:g}..{FPS_RANGE[1]:g} (default 8)")
    parser.add_argument("--no-profiles", action="store_true", help="skip the radial-profile PNG")
    parser.add_argument("--quiet", "--no-progress", action="store_true",
                        help="accepted as by every command (render draws no progress bar)")
    parser.add_argument("--no-reference", action="store_true",
                        help="skip the lumped model's reference line (saves its run)")
    parser.set_defaults(fn=render_main)
    return parser


def add_render_parser(subparsers):
    """Add the ``render`` subcommand to an argparse subparsers object (for ``python -m fem``)."""
    p = subparsers.add_parser("render", help="draw an FE result off-screen (cross-sections, radial profiles)",
                              description="Draw an FE result dir off-screen: revolved cross-sections "
                                          "coloured by a field, and the field's radial profiles against the "
                                          "lumped model.")
    return _configure(p)


def render_main(args):
    """Run the parsed ``render`` arguments; returns the exit code (2 bad input, 1 failed drawing)."""
    return run_command(_render, args, input_errors=(RenderError,), run_errors=(RenderFailed,),
                       interrupted="interrupted: nothing written")


def _render(args):
    done = render(args.result_dir, args.out, field=args.field, times_us=args.times,
                  window=args.window, clim=args.clim, fps=args.fps,
                  profiles=not args.no_profiles, reference=not args.no_reference)
    shown = ", ".join(f"{t * 1e6:.4g}" for t in done.times[:12]) + (", ..." if len(done.times) > 12 else "")
    print(f"wrote {done.out} ({len(done.times)} step(s) at t = {shown} us: the written steps nearest "
          f"to the times asked)" if args.times
          else f"wrote {done.out} ({len(done.times)} step(s), t = {shown} us)")
    if done.profiles is not None:
        print(f"wrote {done.profiles}" + (f" (no lumped reference: {done.note})" if done.note else ""))
    return 0


def main(argv=None):
    parser = _configure(ArgumentParser(prog="python -m fem.render",
                                        description="Draw an FE result dir off-screen."))
    return render_main(parser.parse_args(argv))
