"""Compiled functions that import numba only when compiled code is needed (:func:`njit`).

Importing numba takes about 0.1 s and loading the first cached kernel of a process a few tenths
more (numba's compiler and its CPU target come up): more than a whole lumped run takes
interpreted (tens of steps, milliseconds). A module marks its compiled functions with this
:func:`njit` (numba's options, ``cache=True`` and the rest) instead of numba's; each becomes a
:class:`Kernel`:

- called from Python it runs compiled, as an ``@numba.njit`` function would: numba is imported
  and the function compiled (or loaded from the cache) at its first call;
- within ``with interpreted():`` every kernel called from Python runs its plain Python definition
  (numpy on arrays, Python floats on scalars), and so do the kernels it calls: no numba at all;
- compiled code that calls it (a kernel of this package or of ``fem``) sees its numba dispatcher
  (numba's ``_numba_type_`` protocol; inlining reads ``targetoptions`` and ``py_func`` as on a
  dispatcher), so the compiled kernels are exactly those ``@numba.njit`` makes.

The interpreted definition is the same source: one definition of each equation, two ways to run
it. They agree to rounding (numba turns ``x ** 0.5`` into ``sqrt`` and ``x ** 4`` into products,
Python calls ``pow``). Where they differ beyond it is where numba's ``error_model="numpy"`` gives
``inf`` or ``nan`` and Python raises (``ZeroDivisionError``, ``ValueError`` of ``math.sqrt(-1)``,
``OverflowError``): a caller that runs interpreted catches :data:`INTERPRETER_ERRORS` and runs
compiled instead (:mod:`lumped.kernel`).
"""
import contextlib
import contextvars
import functools
import sys

#: What interpreted code raises where numba's ``error_model="numpy"`` returns ``inf`` or ``nan``
#: (and numpy's own warnings, raised as errors by the warning policy, :mod:`base.warning_policy`).
INTERPRETER_ERRORS = (ArithmeticError, ValueError, RuntimeWarning)

_interpreted = contextvars.ContextVar("interpreted", default=False)


@contextlib.contextmanager
def interpreted(on=True):
    """Within the block, kernels called from Python run interpreted (``on=False``: compiled)."""
    token = _interpreted.set(bool(on))
    try:
        yield
    finally:
        _interpreted.reset(token)


def is_interpreted():
    """Whether kernels called from Python run interpreted here (:func:`interpreted`)."""
    return _interpreted.get()


def numba_loaded():
    """Whether numba is imported in this process (then compiled code costs little more to use)."""
    return "numba" in sys.modules


class Kernel:
    """A function compiled by numba when first needed (see the module docstring):
    ``kernel(*args)`` runs compiled (interpreted within :func:`interpreted`), ``kernel.py_func``
    is the Python definition, ``kernel.dispatcher`` numba's dispatcher (made on first use)."""

    def __init__(self, py_func, options):
        self.py_func = py_func
        self.targetoptions = dict(options)  # what numba's inlining reads on a dispatcher
        self._dispatcher = None
        functools.update_wrapper(self, py_func)

    @property
    def dispatcher(self):
        if self._dispatcher is None:
            from numba import njit

            self._dispatcher = njit(**self.targetoptions)(self.py_func)
        return self._dispatcher

    @property
    def compiled(self):
        """Whether this process has made the dispatcher (compiled or loaded the kernel) already."""
        return self._dispatcher is not None

    @property
    def _numba_type_(self):  # compiled code calling this kernel calls its dispatcher
        from numba.core import types

        return types.Dispatcher(self.dispatcher)

    def __call__(self, *args, **kwargs):
        if _interpreted.get():
            return self.py_func(*args, **kwargs)
        return self.dispatcher(*args, **kwargs)

    def __get__(self, obj, objtype=None):  # a kernel kept as a class attribute stays a function
        return self if obj is None else functools.partial(self, obj)

    def __reduce__(self):  # pickled by reference, as a function is (worker processes import it)
        return _kernel_of, (self.py_func.__module__, self.py_func.__qualname__)

    def __repr__(self):
        return f"<compiled kernel {self.py_func.__module__}.{self.py_func.__qualname__}>"


def _kernel_of(module, qualname):
    import importlib

    obj = importlib.import_module(module)
    for part in qualname.split("."):
        obj = getattr(obj, part)
    return obj


def njit(*args, **options):
    """``@njit(cache=True, error_model="numpy", ...)``: numba's options, numba imported when first
    needed; returns a :class:`Kernel`."""
    if args and callable(args[0]) and len(args) == 1 and not options:
        return Kernel(args[0], {})
    if args:
        raise TypeError("njit: options by keyword (numba's), e.g. @njit(cache=True)")
    return lambda f: Kernel(f, options)
