"""Where results go: the one set of rules for every ``--out`` (and every other output path) of the
three CLIs (docs/guarantees.md, "Output paths").

- An output path is never empty (an unset shell variable, ``--out "$DIR"``) and never the current
  directory or one above it (:func:`check_path`).
- A result directory (:func:`result_dir`) is new, empty, or one that the same command wrote before,
  recognised by the marker file :data:`MARKER` it writes first: a directory holding anything else
  is refused, so a command never writes over files it did not create.
- A directory is replaced (``fem run --force``, :func:`check_replaceable`) only when it holds a
  result of that command and nothing else: its marker and the files the command writes; a symbolic
  link is never followed into a replacement.
- An output file (:func:`output_file`) is written in an existing, writable directory and is never a
  directory.

Each refusal is an :class:`base.errors.InputError` (exit 2) naming the option and the path.
"""
import json
import os
from pathlib import Path

from .errors import InputError

#: The marker file of a result directory: ``{"tool": TOOL, "command": ...}`` (JSON).
MARKER = ".pulsecompact-result"
TOOL = "pulsecompact"


def check_path(path, name="--out"):
    """``path`` as a :class:`Path`, refusing an empty one and the current directory or any directory
    above it (where a result would mix with, or replace, what the user works in)."""
    text = "" if path is None else str(path)
    if not text.strip():
        raise InputError(f"{name} is empty (an unset variable?): give a path")
    p = Path(text)
    here = Path.cwd().resolve()
    target = p.resolve()
    if target == here or target in here.parents:
        what = "the current directory" if target == here else "a directory above the current one"
        raise InputError(f"{name} '{text}' is {what}: give a directory of its own (e.g. out/NAME)")
    return p


def marker_command(directory):
    """The command recorded in ``directory``'s marker, or None (no marker, or not ours)."""
    try:
        data = json.loads((Path(directory) / MARKER).read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or data.get("tool") != TOOL or not isinstance(data.get("command"), str):
        return None
    return data["command"]


def write_marker(directory, command):
    """Mark ``directory`` as a result of ``command``."""
    from .provenance import utc_now, versions

    text = json.dumps({"tool": TOOL, "command": command, "versions": versions(), "created": utc_now()})
    (Path(directory) / MARKER).write_text(text + "\n")


def _entries(directory):
    return sorted(e.name for e in os.scandir(directory))


def result_dir(path, command, name="--out"):
    """Create (or reuse) the directory ``command`` writes its result files into; returns its Path.

    Accepted: a new directory (created, parents too), an empty one, or one holding this command's
    marker (an earlier result, whose files the command may overwrite). Refused
    (:class:`InputError`): an empty path, the current directory or one above it, a file, a
    directory that holds other files, or a result of another command. A symbolic link to a
    directory is followed (files are written into it, nothing is deleted).
    """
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
    try:
        p.mkdir(parents=True, exist_ok=True)
        if marker_command(p) is None:
            write_marker(p, command)
    except OSError as err:
        raise InputError(f"{name} '{path}': cannot write there ({err.strerror or err})") from None
    if not os.access(p, os.W_OK | os.X_OK):
        raise InputError(f"{name} '{path}': directory is not writable")
    return p


def check_replaceable(path, command, files, name="--out"):
    """Refuse (:class:`InputError`) to replace the existing directory ``path`` as a whole unless it
    is a result of ``command`` holding nothing but its marker and ``files`` (the names the command
    writes) and is not a symbolic link."""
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
    other = [e for e in _entries(p) if e != MARKER and e not in files]
    if other:
        shown = ", ".join(f"'{e}'" for e in other[:3])
        shown += f" and {len(other) - 3} more" if len(other) > 3 else ""
        raise InputError(f"{name} '{path}' also holds {shown}, which '{command}' did not write: it is not "
                         f"replaced; move them away or choose another directory")


def output_file(path, name="--out", suffixes=None):
    """Check an output file path before any work: not empty, its directory exists and is writable,
    it is not a directory, and (if ``suffixes`` is given) its suffix is one of them (any case)."""
    text = "" if path is None else str(path)
    if not text.strip():
        raise InputError(f"{name} is empty (an unset variable?): give a file name")
    p = Path(text)
    if p.is_dir() or text.endswith(os.sep):
        raise InputError(f"{name} '{path}' is a directory, not a file")
    if suffixes is not None and p.suffix.lower() not in suffixes:
        raise InputError(f"{name} '{path}' must end in one of {', '.join(suffixes)}")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(f"{name} '{path}': directory '{parent}' does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"{name} '{path}': directory '{parent}' is not writable")
    return p
