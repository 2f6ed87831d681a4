"""A package's public face loaded lazily (PEP 562): each public name imports the module that
defines it when first used, so that importing the package stays light.

    _EXPORTS = {"solve": "solver", ...}           # public name -> the package's module defining it
    __all__ = list(_EXPORTS)
    __getattr__, __dir__ = lazy_face(__name__, _EXPORTS, globals())
"""
import importlib


def lazy_face(package, exports, namespace):
    """``(__getattr__, __dir__)`` for the package ``package`` (its ``__name__``) whose public names
    are the keys of ``exports``, each defined in the submodule its value names; ``namespace`` the
    package's ``globals()`` (what ``dir`` lists beside the public names)."""
    def __getattr__(name):
        if name in exports:
            return getattr(importlib.import_module(f".{exports[name]}", package), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__():
        return sorted(set(namespace) | set(exports))

    return __getattr__, __dir__
