"""Keep numba's on-disk cache honest, and possible wherever the package is installed.

numba keys a cached kernel to its own source file only, yet compiled functions here call compiled
functions of other files (the kernel compiles in the laws of porosity.py, copper.py, ...). A
package calls :func:`refresh` on import with every source its kernels compile in: when any of them
changed, the package's cached kernels are dropped and numba compiles afresh.

Where the cache goes (:func:`cache_dir`, decided before the first kernel is compiled): numba's own
choice (``NUMBA_CACHE_DIR`` if set and writable, else the package's ``__pycache__``, else the
user's cache directory) when one of them can be written; on a read-only install run without a
writable home (a system-wide or container install run by another user, a read-only
``NUMBA_CACHE_DIR``) a private directory of the user's in the temporary directory (created mode
0700 and used only if the user owns it and nobody else can write it: the cache holds pickles);
and if nothing at all can be written, numba compiles in memory (no cache). The kernels then
compile once per process instead of failing with numba's "cannot cache function ...: no locator
available".

Deciding imports nothing heavy while the package's own ``__pycache__`` (or ``NUMBA_CACHE_DIR``) is
writable: a package's import stays light, so that a command line installs its signal handlers
first (:mod:`base.startup`).
"""
import hashlib
import os
import stat
import sys
import tempfile
from pathlib import Path

#: The private cache directory in the temporary directory, per user (``{uid}``).
PRIVATE = "pulsecompact-numba-cache-{uid}"


def _writable(directory):
    """Whether ``directory`` exists (or can be made) and a file can be created in it."""
    try:
        os.makedirs(directory, exist_ok=True)
        tempfile.TemporaryFile(dir=directory).close()
        return True
    except OSError:
        return False


def cache_subpath(package_dir):
    """numba's subdirectory of a cache directory for the sources in ``package_dir``
    (``numba.core.caching._CacheLocator.get_suitable_cache_subpath``: the directory's name and the
    SHA-1 of its path; a test holds the two equal)."""
    path = os.path.abspath(package_dir)
    return "_".join([os.path.split(path)[-1], hashlib.sha1(path.encode()).hexdigest()])


def _user_cache():
    """numba's user-wide cache directory (its ``AppDirs("numba").user_cache_dir``)."""
    if sys.platform.startswith("linux"):
        return Path(os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache")) / "numba"
    from numba.misc.appdirs import AppDirs

    return Path(AppDirs(appname="numba", appauthor=False).user_cache_dir)


def _set_cache_dir(path):
    """Make ``path`` numba's cache directory: the environment (numba reads it when imported, and
    worker processes inherit it) and, if numba is imported already, its configuration."""
    os.environ["NUMBA_CACHE_DIR"] = str(path)
    config = sys.modules.get("numba.core.config")
    if config is not None:
        config.CACHE_DIR = str(path)


def private_dir(pattern=PRIVATE):
    """The user's private directory ``pattern`` (``{uid}`` filled in) in the temporary directory,
    created mode 0700; None if it cannot be made or is not safe (a link, another user's, writable
    by others: a cache there could be planted)."""
    try:
        root = Path(tempfile.gettempdir()) / pattern.format(uid=os.geteuid())
    except (OSError, FileNotFoundError):
        return None
    try:
        root.mkdir(mode=0o700, exist_ok=True)
        st = os.lstat(root)
    except OSError:
        return None
    if not stat.S_ISDIR(st.st_mode) or st.st_uid != os.geteuid() or st.st_mode & 0o022:
        return None  # a link, or another user's: its pickles would run as us
    return root if _writable(root) else None


def cache_dir(package_dir):
    """The directory numba caches ``package_dir``'s kernels in, choosing one if numba has none
    (see the module docstring); None when nothing can be written (numba then compiles without a
    cache: :func:`_compile_in_memory`)."""
    config = sys.modules.get("numba.core.config")
    configured = config.CACHE_DIR if config is not None else os.environ.get("NUMBA_CACHE_DIR", "")
    if configured and _writable(configured):
        return Path(configured) / cache_subpath(package_dir)
    if _writable(Path(package_dir) / "__pycache__"):
        return Path(package_dir) / "__pycache__"
    user = _user_cache() / cache_subpath(package_dir)
    if _writable(user):
        return user
    private = private_dir()
    if private is not None:
        _set_cache_dir(private)
        return private / cache_subpath(package_dir)
    _compile_in_memory()
    return None


def _compile_in_memory():
    """Nothing can be written anywhere: numba's kernels are compiled without a cache (``cache=True``
    becomes a no-op in this process)."""
    from numba.core.dispatcher import Dispatcher

    Dispatcher.enable_caching = lambda self: None


def refresh(package_dir, sources):
    """Choose the cache directory (:func:`cache_dir`), then drop its ``*.nbi|*.nbc`` unless
    ``sources`` (paths) are unchanged since the last call (a SHA-256 stamp beside them)."""
    digest = hashlib.sha256(b"".join(Path(p).read_bytes() for p in sources if Path(p).exists())).hexdigest()
    try:
        cache = cache_dir(package_dir)
    except ImportError:  # no numba: nothing is compiled
        return
    if cache is None:
        return
    stamp = cache / "numba-sources.sha256"
    try:
        if stamp.exists() and stamp.read_text() == digest:
            return
        for f in list(cache.glob("*.nbi")) + list(cache.glob("*.nbc")):
            f.unlink(missing_ok=True)
        cache.mkdir(parents=True, exist_ok=True)
        stamp.write_text(digest)
    except OSError:  # the cache became unwritable meanwhile: numba then recompiles
        pass
