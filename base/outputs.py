"""Where results go: the one set of rules for every ``--out`` (and every other output path) of the
three CLIs, and the one way every result file is written (docs/guarantees.md, "Output paths").

Checked before anything is written (each refusal an :class:`base.errors.InputError`, exit 2,
naming the option and the path):

- An output path is never empty (an unset shell variable, ``--out "$DIR"``), never the current
  directory or one above it, and never a symbolic link loop (:func:`check_path`).
- An output is never what the same command reads: its store (and the store's ``-wal``/``-shm``/
  ``-journal`` files), spec, scene or result (``inputs``), never an existing SQLite file (a store)
  unless asked, never a result directory's marker nor a file its marker records as written by the
  tool; a name the command derives (``fem render``'s ``NAME_profiles.png``) replaces only a file
  the tool wrote (:func:`output_file`, :func:`derived_file`).
- A result directory (:func:`check_result_dir`, then :func:`make_result_dir`; both:
  :func:`result_dir`) is new, empty, or one that the same command wrote before, recognised by the
  marker file :data:`MARKER` it writes first; the marker records every file the tool writes there
  (``"files"``). A directory holding anything else is refused.
- A directory is replaced (``fem run --force``, :func:`check_replaceable`) only when it holds a
  result of that command and nothing else: its marker and the regular files the command writes
  (a directory or a link of the user's where a result file was is refused); it is then removed
  file by file (:func:`remove_result`), never as a tree; a symbolic link is never followed into a
  replacement.

Written: every result file goes through :func:`staged` (or :func:`write_text`): written beside its
target under a temporary name and moved into place when complete, so that a full disk, a
file-size limit (``ulimit -f``) or an interruption never leaves half a file; a full disk is
:class:`base.errors.WriteFailed` (a failed run, exit 1) naming the file. :func:`check_space`
refuses a large write the file system (or the file-size limit) has no room for, before it starts.
"""
import contextlib
import errno
import json
import os
import resource
import stat
from pathlib import Path

from .errors import InputError, PulsecompactError, WriteFailed
from .versions import utc_now, versions

#: The marker file of a result directory: ``{"tool": TOOL, "command": ..., "files": [...]}`` (JSON).
MARKER = ".pulsecompact-result"
TOOL = "pulsecompact"
#: What a full disk looks like: no space, the user's quota, the file-size limit (``ulimit -f``).
DISK_FULL = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG)
SQLITE_MAGIC = b"SQLite format 3\x00"
#: True once a library was left unable to close a file it failed to write (HDF5 crashes the
#: process when it closes such a file at exit): :func:`base.startup.main` then ends the process at
#: once, after its last line.
EXIT_AT_ONCE = False
#: The files SQLite keeps beside a database.
SQLITE_SIDECARS = ("-wal", "-shm", "-journal")


def is_disk_full(err):
    """Whether ``err`` says the disk, the quota or the file-size limit is full: an ``OSError`` of
    :data:`DISK_FULL`, or a library's ``OSError`` / ``RuntimeError`` that quotes the C library's
    message (h5py: "file write failed: ... errno = 28")."""
    if isinstance(err, OSError) and err.errno in DISK_FULL:
        return True
    if not isinstance(err, (OSError, RuntimeError)) or isinstance(err, PulsecompactError):
        return False
    text = str(err)
    return any(os.strerror(code) in text for code in DISK_FULL) or "errno = 28" in text


def disk_full_error(err, path):
    """The :class:`WriteFailed` of a full disk while writing ``path``."""
    why = err.strerror if isinstance(err, OSError) and err.strerror else os.strerror(errno.ENOSPC)
    return WriteFailed(f"cannot write '{path}': {why}; nothing of it was kept (free some space and run "
                       f"the command again)")


def resolve(path, name="--out"):
    """``path`` with its links resolved (a missing tail is kept as given); a symbolic link loop is
    :class:`InputError`."""
    try:
        return Path(path).resolve()
    except (RuntimeError, OSError) as err:  # Python 3.11: RuntimeError("Symlink loop from ...")
        if isinstance(err, OSError) and err.errno != errno.ELOOP:
            raise
        raise InputError(f"{name} '{path}' is (or goes through) a symbolic link loop: give another path") \
            from None


def check_path(path, name="--out"):
    """``path`` as a :class:`Path`, refusing an empty one, a symbolic link loop, and the current
    directory or any directory above it (where a result would mix with, or replace, what the user
    works in)."""
    text = "" if path is None else str(path)
    if not text.strip():
        raise InputError(f"{name} is empty (an unset variable?): give a path")
    p = Path(text)
    here = Path.cwd().resolve()
    target = resolve(p, name)
    if target == here or target in here.parents:
        what = "the current directory" if target == here else "a directory above the current one"
        raise InputError(f"{name} '{text}' is {what}: give a directory of its own (e.g. out/NAME)")
    return p


# -- the marker ------------------------------------------------------------------------------------
def _marker(directory):
    try:
        data = json.loads((Path(directory) / MARKER).read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or data.get("tool") != TOOL or not isinstance(data.get("command"), str):
        return None
    return data


def marker_command(directory):
    """The command recorded in ``directory``'s marker, or None (no marker, or not ours)."""
    data = _marker(directory)
    return None if data is None else data["command"]


def marker_files(directory):
    """The files ``directory``'s marker records as written by the tool (a set of names; empty
    without a marker or a record)."""
    data = _marker(directory)
    files = data.get("files") if data is not None else None
    return {f for f in files if isinstance(f, str)} if isinstance(files, list) else set()


def _write_marker_data(directory, data):
    path = Path(directory) / MARKER
    tmp = path.with_name(f"{MARKER}.part-{os.getpid()}")
    try:
        tmp.write_text(json.dumps(data) + "\n")
        os.replace(tmp, path)
    except BaseException as err:
        tmp.unlink(missing_ok=True)
        if isinstance(err, OSError) and is_disk_full(err):
            raise disk_full_error(err, path) from None
        raise


def write_marker(directory, command, files=()):
    """Mark ``directory`` as a result of ``command`` that holds ``files`` (names the tool wrote)."""
    _write_marker_data(directory, {"tool": TOOL, "command": command, "versions": versions(),
                                   "created": utc_now(), "files": sorted(set(files))})


def record_file(path):
    """Record ``path`` in the marker of its directory if this process writes that directory's result
    (it made or reused it for its command, :func:`make_result_dir`): a file another command puts
    there (``fem render R --out R/pic.png``) stays the user's, never one ``--force`` removes."""
    path = Path(path)
    if os.path.realpath(path.parent) not in _OWN_DIRS:
        return
    data = _marker(path.parent)
    if data is None or path.name == MARKER:
        return
    files = data.get("files") if isinstance(data.get("files"), list) else []
    if path.name not in files:
        data["files"] = sorted({*files, path.name})
        _write_marker_data(path.parent, data)


# -- result directories --------------------------------------------------------------------------
def _entries(directory):
    return sorted(e.name for e in os.scandir(directory))


def check_result_dir(path, command, name="--out"):
    """Check, writing nothing, that ``command`` may write its result files into ``path``; returns its
    Path. Accepted: a new directory, an empty one, or one holding this command's marker (an earlier
    result, whose files the command may overwrite). Refused (:class:`InputError`): an empty path, a
    link loop, the current directory or one above it, a file, a directory that holds other files, a
    result of another command, a directory that cannot be created or written."""
    p = check_path(path, name)
    if p.exists() and not p.is_dir():
        raise InputError(f"{name} '{path}' is a file, not a directory")
    if p.is_dir():
        entries = _entries(p)
        owner = marker_command(p)
        if entries and owner is None:
            raise InputError(f"{name} '{path}' holds files that are not a result of this tool (no "
                             f"{MARKER} marker): choose a new or empty directory")
        if owner is not None and owner != command:
            raise InputError(f"{name} '{path}' holds a result of '{owner}', not of '{command}': choose "
                             f"another directory")
        if not os.access(p, os.W_OK | os.X_OK):
            raise InputError(f"{name} '{path}': directory is not writable")
    else:
        parent = resolve(p, name).parent
        while not parent.exists():
            parent = parent.parent
        if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
            raise InputError(f"{name} '{path}': cannot create it ('{parent}' is not a writable directory)")
    return p


#: The result directories this process created (:func:`make_result_dir`), so that a run ended by a
#: full disk leaves none of them behind (:func:`discard_new_dirs`), and those it writes its result
#: into (made or reused), whose markers record the files it writes (:func:`record_file`): the
#: process's record of what it made, for those two only.
_NEW_DIRS = []
_OWN_DIRS = set()


def discard_new_dirs():
    """Remove the result directories this process created, file by file (:func:`remove_result`:
    what the tool wrote, then the directory); called when a full disk ended the run
    (:func:`base.cli.run_command`), so that a failed run leaves nothing where nothing was."""
    while _NEW_DIRS:
        leaf, *parents = _NEW_DIRS.pop()
        with contextlib.suppress(OSError):
            if not remove_result(leaf, ()):
                for d in parents:  # the parents it made, if nothing else is in them now
                    d.rmdir()


def make_result_dir(path, command, name="--out"):
    """Create ``path`` (parents too) if new and mark it as ``command``'s; after
    :func:`check_result_dir`. A full disk is :class:`WriteFailed`."""
    p = Path(path)
    try:
        if not p.exists():
            made = [p.absolute(), *(a for a in p.absolute().parents if not a.exists())]
            p.mkdir(parents=True)
            _NEW_DIRS.append(made)
        _OWN_DIRS.add(os.path.realpath(p))
        if marker_command(p) is None:
            write_marker(p, command)
    except WriteFailed:
        raise
    except OSError as err:
        if is_disk_full(err):
            raise disk_full_error(err, p / MARKER) from None
        raise InputError(f"{name} '{path}': cannot write there ({err.strerror or err})") from None
    return p


def result_dir(path, command, name="--out"):
    """Check (:func:`check_result_dir`), then create and mark (:func:`make_result_dir`) the
    directory ``command`` writes its result files into; returns its Path. A command with several
    outputs checks them all before it creates any."""
    check_result_dir(path, command, name)
    return make_result_dir(path, command, name)


def _regular(path):
    try:
        return stat.S_ISREG(os.lstat(path).st_mode)
    except OSError:
        return False


def check_replaceable(path, command, files, name="--out"):
    """Refuse (:class:`InputError`) to replace the existing directory ``path`` as a whole unless it
    is a result of ``command`` holding nothing but its marker and regular files among ``files``
    (the names the command writes, and those its marker records) and is not a symbolic link."""
    p = Path(path)
    if p.is_symlink():
        raise InputError(f"{name} '{path}' is a symbolic link: a result is never replaced through a link; "
                         f"give the directory it points to, or another one")
    owner = marker_command(p)
    if owner != command:
        what = (f"a result of '{owner}'" if owner is not None
                else f"not a result of this tool (no {MARKER} marker)")
        raise InputError(f"{name} '{path}' is {what}: only a result of '{command}' is replaced; choose "
                         f"another directory or move it away")
    allowed = set(files) | marker_files(p)
    other = [e for e in _entries(p) if e != MARKER and e not in allowed]
    if other:
        shown = ", ".join(f"'{e}'" for e in other[:3])
        shown += f" and {len(other) - 3} more" if len(other) > 3 else ""
        raise InputError(f"{name} '{path}' also holds {shown}, which '{command}' did not write: it is not "
                         f"replaced; move them away or choose another directory")
    for e in _entries(p):
        if not _regular(p / e):
            kind = "a symbolic link" if (p / e).is_symlink() else "a directory" if (p / e).is_dir() else \
                "not a regular file"
            raise InputError(f"{name} '{path}': '{e}' is {kind}, not the file '{command}' wrote there: "
                             f"it is not replaced; move it away or choose another directory")


def remove_result(directory, files):
    """Remove a result directory the tool wrote, file by file: the regular files among ``files`` and
    those its marker records, then the marker, then the directory if it is empty. Anything else (a
    user's file or directory) is kept, and so is the directory then. Returns the names left."""
    d = Path(directory)
    if d.is_symlink() or not d.is_dir():
        return []
    names = set(files) | marker_files(d)
    for n in sorted(names) + [MARKER]:
        if n and "/" not in n and _regular(d / n):
            (d / n).unlink(missing_ok=True)
    left = _entries(d)
    if not left:
        with contextlib.suppress(OSError):
            d.rmdir()
    return left


# -- output files ----------------------------------------------------------------------------------
def is_sqlite(path):
    """Whether ``path`` is an existing regular file that starts as an SQLite database does (a
    device, a pipe or a terminal is never read)."""
    try:
        if not stat.S_ISREG(os.stat(path).st_mode):
            return False
        with open(path, "rb") as f:
            return f.read(16) == SQLITE_MAGIC
    except OSError:
        return False


def _same(a, b):
    """Whether paths ``a`` and ``b`` name the same file (an existing one, or the same resolved path)."""
    try:
        if os.path.exists(a) and os.path.exists(b):
            return os.path.samefile(a, b)
        return Path(a).resolve() == Path(b).resolve()
    except (OSError, RuntimeError):
        return False


def _special(p):
    """Whether ``p`` exists and is not a regular file or a directory (a terminal, a pipe, a device)."""
    try:
        mode = os.stat(p).st_mode
    except OSError:
        return False
    return not stat.S_ISREG(mode) and not stat.S_ISDIR(mode)


def check_not_input(p, inputs, name="--out"):
    """Refuse (:class:`InputError`) an output ``p`` that is one of the command's ``inputs``
    (``{what: path}``, e.g. ``{"the store": ...}``; a store's SQLite files count as the store)."""
    for what, path in (inputs or {}).items():
        if path is None or not str(path).strip():
            continue
        candidates = [Path(path)]
        if "store" in what:
            candidates += [Path(f"{path}{s}") for s in SQLITE_SIDECARS]
        if any(_same(p, c) for c in candidates):
            raise InputError(f"{name} '{p}' is {what}, which this command reads: it would be overwritten; "
                             f"give another file")


def output_file(path, name="--out", suffixes=None, inputs=None, sqlite_ok=False):
    """Check an output file path before any work; returns it as a Path. Refused
    (:class:`InputError`): an empty path, a link loop, a directory, a suffix not among
    ``suffixes`` (any case), a directory that does not exist or cannot be written, one of the
    command's ``inputs`` (:func:`check_not_input`), an existing SQLite file (a store; unless
    ``sqlite_ok``), a result directory's marker or a file its marker records. A terminal, a pipe or
    a device (``/dev/stdout``) is written in place and never read."""
    text = "" if path is None else str(path)
    if not text.strip():
        raise InputError(f"{name} is empty (an unset variable?): give a file name")
    p = Path(text)
    resolve(p, name)
    if p.is_dir() or text.endswith(os.sep):
        raise InputError(f"{name} '{path}' is a directory, not a file")
    if suffixes is not None and p.suffix.lower() not in suffixes:
        raise InputError(f"{name} '{path}' must end in one of {', '.join(suffixes)}")
    check_not_input(p, inputs, name)
    if _special(p):
        return p
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(f"{name} '{path}': directory '{parent}' does not exist")
    target = resolve(p, name)
    if not os.access(target.parent, os.W_OK | os.X_OK):
        raise InputError(f"{name} '{path}': directory '{target.parent}' is not writable")
    if not sqlite_ok and is_sqlite(target):
        raise InputError(f"{name} '{path}' is an SQLite file (a store?): it is not overwritten; give "
                         f"another file")
    if target.name == MARKER or (target.exists() and target.name in marker_files(target.parent)):
        owner = marker_command(target.parent) or "this tool"
        raise InputError(f"{name} '{path}' is a file of a result of '{owner}' in '{target.parent}': it is "
                         f"not overwritten; give another file")
    return p


def stamp(command):
    """The PNG/PDF metadata that marks an image as written by ``command`` of the tool
    (:func:`written_by_tool` reads it back)."""
    return {"Software": f"{TOOL} {command}"}


def written_by_tool(path):
    """Whether the image ``path`` carries the tool's :func:`stamp` (a PNG's ``Software`` text)."""
    try:
        with open(path, "rb") as f:
            head = f.read(1 << 16)
    except OSError:
        return False
    return b"tEXtSoftware\x00" + TOOL.encode() in head


def derived_file(path, name, inputs=None):
    """Check a file whose name the command derives (not named by the user): the rules of
    :func:`output_file`, and an existing file there is replaced only if the tool wrote it
    (:func:`written_by_tool`); returns the Path."""
    p = output_file(path, name, inputs=inputs)
    if p.exists() and not _special(p) and not written_by_tool(p):
        raise InputError(f"{name}: '{p}' exists and was not written by this tool: it is not replaced; move "
                         f"it away")
    return p


# -- writing ---------------------------------------------------------------------------------------
@contextlib.contextmanager
def staged(path):
    """Yield a temporary path beside ``path`` (same suffix, lower case) to write the whole file to;
    when the block ends without an error the file is moved onto ``path`` (through a link: onto the
    file it points to) and recorded in the directory's marker if it is a result directory of the
    tool (:func:`record_file`). On an error the temporary file is removed and ``path`` is left as it
    was; a full disk is :class:`WriteFailed` naming ``path``. A terminal, a pipe or a device is
    written in place."""
    path = Path(path)
    if _special(path):
        try:
            yield path
        except OSError as err:
            if is_disk_full(err):
                raise disk_full_error(err, path) from None
            raise
        return
    target = resolve(path)
    tmp = target.with_name(f".{target.stem}.part-{os.getpid()}-{os.urandom(3).hex()}{target.suffix.lower()}")
    try:
        yield tmp
        if not tmp.exists():
            raise WriteFailed(f"writing '{path}' wrote nothing")
        if target.exists():
            with contextlib.suppress(OSError):
                os.chmod(tmp, stat.S_IMODE(os.stat(target).st_mode))
        os.replace(tmp, target)
        record_file(target)
    except BaseException as err:
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)
        if is_disk_full(err) and not isinstance(err, WriteFailed):
            raise disk_full_error(err, path) from None
        raise


def write_text(path, text):
    """Write ``text`` to ``path`` whole (:func:`staged`); returns the Path."""
    with staged(path) as tmp, open(tmp, "w", newline="") as f:
        f.write(text)
    return Path(path)


def save_figure(fig, path, command=None, **kw):
    """``fig.savefig`` to ``path`` whole (:func:`staged`), the format from ``path``'s suffix, and
    with ``command`` the tool's :func:`stamp` in a PNG's metadata; returns the Path."""
    fmt = kw.pop("format", None) or Path(path).suffix.lstrip(".").lower() or None
    if command is not None and fmt == "png":
        kw["metadata"] = {**stamp(command), **kw.get("metadata", {})}
    with staged(path) as tmp:
        fig.savefig(tmp, format=fmt, **kw)
    return Path(path)


def free_bytes(directory):
    """Bytes a new file in ``directory`` may still take: the file system's free space for the user
    and the file-size limit (``ulimit -f``), whichever is smaller."""
    st = os.statvfs(directory)
    free = st.f_bavail * st.f_frsize
    soft = resource.getrlimit(resource.RLIMIT_FSIZE)[0]
    return free if soft == resource.RLIM_INFINITY else min(free, soft)


def check_space(directory, nbytes, what, margin=1 << 20):
    """Refuse (:class:`WriteFailed`) to write ``nbytes`` (of ``what``) into ``directory`` when the
    file system or the file-size limit has not that much room and ``margin`` bytes to spare."""
    try:
        free = free_bytes(directory)
    except OSError:
        return
    if nbytes + margin > free:
        raise WriteFailed(f"not enough space for {what} in '{directory}': it needs about "
                          f"{(nbytes + margin) / 1e6:.4g} MB, {free / 1e6:.4g} MB are free (or allowed by "
                          f"the file-size limit); nothing was written")
