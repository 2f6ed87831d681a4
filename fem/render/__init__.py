"""Off-screen rendering of an FE result directory (``python -m fem render``).

Two pictures come out of one call to :func:`render`:

* the cross-section (:mod:`.section`, pyvista): the radial solution revolved about the axis at the
  current radii, the powder coloured by a field, several times side by side or an animation;
* the radial profiles (:mod:`.profiles`, matplotlib): the field against the current radius, with
  the lumped model's uniform compaction of the same scene (:mod:`.reference`) as a dashed line.

:mod:`.reader` reads the result (meshio's public XDMF time-series reader, only the steps asked
for; the written ``region`` field splits powder and shell; the summary's scene is checked against
the mesh), :mod:`.fields` names the fields and their human units, :mod:`.cli` is the command line.
SI units inside; mm, us, %, g/cm^3 and GPa only at the edges (labels, ``--times``, ``--clim``).
"""
from .cli import add_render_parser, main, render_main
from .draw import (
                   ANIMATION_SUFFIXES,
                   FPS_RANGE,
                   IMAGE_SUFFIXES,
                   MAX_FRAMES,
                   Rendered,
                   RenderFailed,
                   check_out,
                   profiles_path,
                   render,
)
from .fields import FIELDS, Field, RenderError
from .reader import Frame, Result
from .reference import Reference, lumped_reference
from .section import (
                   ROD_COLOUR,
                   SHELL_COLOUR,
                   Layout,
                   colour_limits,
                   compact_mean,
                   default_window,
                   powder_cell_values,
)

__all__ = ["ANIMATION_SUFFIXES", "FIELDS", "FPS_RANGE", "Field", "Frame", "IMAGE_SUFFIXES", "Layout",
           "MAX_FRAMES", "ROD_COLOUR", "Reference", "RenderError", "RenderFailed", "Rendered", "Result",
           "SHELL_COLOUR", "add_render_parser", "check_out", "colour_limits", "compact_mean",
           "default_window", "lumped_reference", "main", "powder_cell_values", "profiles_path", "render",
           "render_main"]
