"""The optional packages of each extra of ``pyproject.toml``: a command that needs one which is not
installed says which extra to install (exit 2, :func:`base.cli.missing_extra_exit`), instead of a
traceback."""

#: The optional packages of each extra (top-level import name -> extra).
EXTRAS = {"skfem": "fem", "meshio": "fem", "h5py": "fem", "pyvista": "render", "imageio": "render",
          "imageio_ffmpeg": "render", "dask": "dask", "distributed": "dask"}


def missing_extra(err: ImportError) -> str | None:
    """The install hint for ``err`` when it is an optional package of :data:`EXTRAS` missing, else None."""
    top = (getattr(err, "name", None) or "").split(".")[0]
    extra = EXTRAS.get(top)
    if extra is None:
        return None
    return (f"this command needs the optional package '{top}', which is not installed: "
            f"pip install -e \".[{extra}]\" (or \".[all]\")")
