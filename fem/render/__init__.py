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
import importlib

_EXPORTS = {**dict.fromkeys(("add_render_parser", "main", "render_main"), "cli"),
            **dict.fromkeys(("ANIMATION_SUFFIXES", "FPS_RANGE", "IMAGE_SUFFIXES", "MAX_FRAMES", "Rendered",
                             "RenderFailed", "check_out", "profiles_path", "render"), "draw"),
            **dict.fromkeys(("FIELDS", "Field", "RenderError"), "fields"),
            **dict.fromkeys(("Frame", "Result"), "reader"),
            **dict.fromkeys(("Reference", "lumped_reference"), "reference"),
            **dict.fromkeys(("ROD_COLOUR", "SHELL_COLOUR", "Layout", "colour_limits", "compact_mean",
                             "default_window", "powder_cell_values"), "section")}
__all__ = sorted(_EXPORTS)


def __getattr__(name):
    """The names above, each loaded from its module when first used (so that ``python -m fem.render``
    installs its signal handlers before numpy, meshio and pyvista are imported: :mod:`base.startup`)."""
    if name in _EXPORTS:
        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module 'fem.render' has no attribute {name!r}")
