"""Output of a run (the contract the rendering helper reads; keep it exactly).

``DIR/result.xdmf`` (+ ``result.h5``), a :class:`meshio.xdmf.TimeSeriesWriter` series:
points = initial nodal radii as ``(r0, 0, 0)`` (the powder/shell interface has two points, one
per body, at the same initial radius: the contact may open); one cell block ``"line"`` (powder
elements first, then shell); point data ``u`` (radial displacement, m), ``v`` (m/s); cell data ``theta``,
``rho`` (``m_e / V_e``, under load, kg/m^3), ``rho_unloaded`` (``rho_max (1 - theta)`` in the
powder, the reference density in the shell; kg/m^3), ``sigma_r``, ``sigma_theta``, ``sigma_z`` (Pa),
``Gamma0`` (0 in the shell), ``plastic`` (1 if the element yielded since the previous frame), ``region``
(0 powder, 1 shell);
times in seconds. ``DIR/summary.json``: the run's JSON keys, ``"scene"`` (the resolved
``scene.to_dict()``) and ``"times"`` (the written frame times).

A result directory is replaced as one unit (:class:`ResultDir`): the run writes beside it and the
finished result is moved into place; one run at a time may write to a directory (a lock), a
directory holding files is replaced only when asked (``force``), and a run that failed or was
interrupted never replaces an older result (it goes to ``DIR.incomplete`` then).
"""
import contextlib
import fcntl
import os
import resource
import sys
from pathlib import Path

import h5py
import meshio
import numpy as np

from base import outputs
from base.errors import InputError, WriteFailed
from base.interrupt import deferred_interrupt
from base.strict_json import dumps

#: The files a run writes into its result directory (besides the marker, :data:`base.outputs.MARKER`).
FILES = ("result.xdmf", "result.h5", "summary.json")
COMMAND = "fem run"  # the command a result directory's marker names
#: The cell data of a frame (:meth:`FrameWriter._write`).
CELL_FIELDS = ("theta", "rho", "rho_unloaded", "sigma_r", "sigma_theta", "sigma_z", "Gamma0", "plastic",
               "region")


class ResultDir:
    """Where a run's result goes, written beside ``out`` and moved into place as one unit.

    ``dir``: where to write now (a fresh ``.NAME.partial-PID`` next to ``out``, marked as a result of
    ``fem run`` from the start, :mod:`base.outputs`). The lock is an ``flock`` on ``.NAME.lock``
    next to ``out`` (the system releases it when the process dies, also by ``kill -9``; a partial
    directory left by a killed run is removed by the next run). Raises :class:`InputError` if
    ``out`` is empty, the current directory or one above it, a file, a symbolic link, cannot be
    created, is being written by another run, or holds files and ``force`` is false; with
    ``force``, ``out`` (and ``out.incomplete``, where a failed run would go) are replaced only if they
    hold a result of ``fem run`` and nothing else (:func:`base.outputs.check_replaceable`).
    """

    def __init__(self, out, force=False, name="--out"):
        self.out = str(out)
        given = outputs.check_path(out, name)
        if given.is_symlink():
            raise InputError(f"{name} '{out}' is a symbolic link: a result directory is replaced as a whole, "
                             f"never through a link; give the directory it points to")
        final = Path(os.path.normpath(given.absolute()))
        final = final.parent.resolve() / final.name  # the link-free directory it names (not itself a link)
        self._check(final, force, out, name)  # before anything is written (the lock file too)
        parent = final.parent
        try:
            parent.mkdir(parents=True, exist_ok=True)
            lock = open(parent / f".{final.name}.lock", "a")
        except OSError as err:
            if outputs.is_disk_full(err):
                raise outputs.disk_full_error(err, parent / f".{final.name}.lock") from None
            raise InputError(f"{name} '{out}': cannot write there ({err.strerror})") from None
        try:
            fcntl.flock(lock.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            lock.close()
            raise InputError(f"{name} '{out}': another run is writing to it (lock {lock.name}); wait for "
                             f"it or choose another directory") from None
        self._lock, self.final, self.dir = lock, final, None
        try:
            self._check(final, force, out, name)  # again, under the lock
            for stale in parent.glob(f".{final.name}.partial-*"):  # left by a killed run (we hold the lock)
                if not stale.is_symlink() and stale.is_dir() and outputs.marker_command(stale) == COMMAND:
                    outputs.remove_result(stale, FILES)  # file by file: only what a run wrote
            self.dir = parent / f".{final.name}.partial-{os.getpid()}"
            self.dir.mkdir()
            outputs.write_marker(self.dir, COMMAND, files=FILES)  # what it writes, for a later --force
        except BaseException as err:
            if getattr(self, "dir", None) is not None:
                outputs.remove_result(self.dir, FILES)
            self._release()
            if isinstance(err, OSError) and outputs.is_disk_full(err):
                raise outputs.disk_full_error(err, self.dir) from None
            raise

    @staticmethod
    def _check(final, force, out, name):
        """Refuse a target that is a file, or holds files and is not ``force``-replaceable (nor its
        ``.incomplete``, where a failed run would go)."""
        if final.exists() and not final.is_dir():
            raise InputError(f"{name} '{out}' is a file, not a directory")
        if final.is_dir() and any(final.iterdir()):
            outputs.check_replaceable(final, COMMAND, FILES, name)
            if not force:
                raise InputError(f"{name} '{out}' already holds a result of fem run; give --force to "
                                 f"replace it when the new run is complete, or choose another directory")
        aside = final.with_name(final.name + ".incomplete")
        if aside.exists() or aside.is_symlink():  # where a failed run would go: replaced then
            outputs.check_replaceable(aside, COMMAND, FILES, f"{name} (its '.incomplete' beside it)")

    def _release(self):
        if self._lock is not None:
            self._lock.close()  # releases the flock
            self._lock = None

    def finish(self, complete):
        """Move what was written into place and release the lock; returns the directory it is in:
        ``out`` (a complete run, or an incomplete one where no older result was), else
        ``out.incomplete`` (the older result in ``out`` is kept)."""
        with deferred_interrupt():  # one unit: a Ctrl-C now waits until it is done
            try:
                final = self.final
                older = final.is_dir() and any(final.iterdir())
                target = final if complete or not older else final.with_name(final.name + ".incomplete")
                if target.exists():
                    aside = target.with_name(f".{target.name}.old-{os.getpid()}")
                    os.rename(target, aside)
                    os.rename(self.dir, target)
                    left = outputs.remove_result(aside, FILES)  # file by file: only what a run wrote
                    if left:  # appeared since the check (under our lock): kept, and said so
                        print(f"note: '{aside}' keeps {', '.join(left)}, which fem run did not write",
                              file=sys.stderr)
                else:
                    os.rename(self.dir, target)
                return target
            finally:
                self._release()

    def abandon(self):
        """Remove what was written (nothing to keep: file by file, :func:`base.outputs.remove_result`)
        and release the lock; ``out`` keeps what it held."""
        try:
            outputs.remove_result(self.dir, FILES)
        finally:
            self._release()


#: Bytes to keep free beside a frame's arrays: the HDF5 metadata of its datasets, and some room.
FRAME_SLACK = 64 * 1024
#: Bytes of the XDMF text (written when the file is closed) and of ``summary.json``, per frame.
TEXT_PER_FRAME = 3 * 1024
#: Room kept free on the file system in any case (the marker, the lock, what others write).
MARGIN = 256 * 1024


@contextlib.contextmanager
def _hdf5_errors(path, writer=None):
    """Within the block, a write of h5py/meshio that fails on a full disk is
    :class:`base.errors.WriteFailed` naming ``path``, raised at the block's end: h5py reports a
    failed write of a dataset not as an exception but as an "Exception ignored" message (with its
    traceback) when the dataset's handle is released, and then goes on writing; those messages are
    taken here instead of printed, from then on (the file is broken, each later release says so
    again)."""
    failed, hook, excepthook = [], sys.unraisablehook, sys.excepthook

    def take(unraisable):
        if outputs.is_disk_full(unraisable.exc_value):
            failed.append(unraisable.exc_value)
        else:
            hook(unraisable)

    def take_printed(kind, value, tb):  # Cython prints the traceback through sys.excepthook first
        if outputs.is_disk_full(value):
            failed.append(value)
        else:
            excepthook(kind, value, tb)

    def restore():
        sys.unraisablehook, sys.excepthook = hook, excepthook

    sys.unraisablehook, sys.excepthook = take, take_printed
    try:
        yield
    except (OSError, RuntimeError) as err:
        if outputs.is_disk_full(err):
            failed.append(err)
        else:
            restore()
            raise
    if not failed:
        restore()
        return
    # the file is broken: the rest of its handles' messages are taken too, and its objects are kept
    # (releasing one makes HDF5 close the file, which crashes the process)
    if writer is not None:
        writer.failed = True
        _BROKEN.append(writer._writer)
    raise outputs.disk_full_error(failed[0], path) from None


#: HDF5 writers left broken by a full disk, kept until the process ends (:meth:`FrameWriter.discard`).
_BROKEN = []


class FrameWriter:
    """Writes frames as they come; :meth:`close` finishes the XDMF file (also after an error,
    so that what was written stays readable).

    A full disk never reaches HDF5 (whose writer crashes the process when a write fails: "No
    space left on device", then a segmentation fault): before each frame the room for it and for
    the text written at the end is checked (:meth:`check_room`: the file system's free space and
    the file-size limit, ``ulimit -f``) and a frame that would not fit is
    :class:`base.errors.WriteFailed` (the run then writes nothing more and leaves nothing,
    :func:`fem.scene_run.run`)."""

    def __init__(self, out, r0, region, left=None):
        self.dir = Path(out)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.times = []
        self.h5 = self.dir / "result.h5"
        n_cells, n_points = region.size, r0.size
        self.frame_bytes = 8 * (len(CELL_FIELDS) * n_cells + 2 * n_points)
        self._open, self.failed = False, False  # failed: an HDF5 write failed (the disk filled)
        self.check_room(8 * (5 * n_points + 2 * n_cells), "the mesh")
        try:
            self._writer = meshio.xdmf.TimeSeriesWriter(str(self.dir / "result.xdmf"))
            # meshio's __enter__ opens the .h5 in the working directory; open it next to the .xdmf
            # (the XDMF refers to it by base name)
            self._writer.h5_filename = str(self.h5)
            self._writer.h5_file = h5py.File(self._writer.h5_filename, "w")
            self._open = True
            pts = np.zeros((r0.size, 3))
            pts[:, 0] = r0
            left = np.arange(region.size) if left is None else np.asarray(left)
            cells = [("line", np.c_[left, left + 1])]
            with _hdf5_errors(self.h5, self):
                self._writer.write_points_cells(pts, cells)
        except (OSError, RuntimeError) as err:
            if outputs.is_disk_full(err):
                raise outputs.disk_full_error(err, self.h5) from None
            raise
        self._region = region.astype(np.int64)
        self.last = None  # (t, u, theta) of the last frame written
        self.interrupt = None

    def check_room(self, nbytes, what):
        """Refuse (:class:`base.errors.WriteFailed`) to write ``nbytes`` more into ``result.h5`` when
        the file system, or the file-size limit, has not room for them, the HDF5 metadata and the text
        files written at the end."""
        text = TEXT_PER_FRAME * (len(self.times) + 2)
        need = nbytes + FRAME_SLACK + text
        try:
            st = os.statvfs(self.dir)
            free = st.f_bavail * st.f_frsize
            size = self.h5.stat().st_size if self.h5.exists() else 0
        except OSError:
            return
        soft = resource.getrlimit(resource.RLIMIT_FSIZE)[0]
        why = None
        if need + MARGIN > free:
            why = f"{free / 1e6:.4g} MB are free on its file system"
        elif soft != resource.RLIM_INFINITY and max(size + nbytes + FRAME_SLACK, text) > soft:
            why = f"the file-size limit (ulimit -f) is {soft / 1e6:.4g} MB"
        if why is not None:
            raise WriteFailed(f"cannot write {what} of the FE result into '{self.h5}': it needs about "
                              f"{(need + MARGIN) / 1e6:.4g} MB more and {why}; the run is stopped and its "
                              f"files removed (free some space, or raise fem.output_every)")

    def write(self, t, u, v, theta, rho, rho_unloaded, sig, Gamma0, plastic):
        """Write one frame; a Ctrl-C waits until the frame is whole. ``interrupt`` (a
        :class:`base.interrupt.deferred_interrupt` around the whole run, set by
        :func:`fem.scene_run.run`) is checked after each frame: a Ctrl-C during the compiled steps
        surfaces here, between frames."""
        self.check_room(self.frame_bytes, f"frame {len(self.times) + 1}")
        with deferred_interrupt(), _hdf5_errors(self.h5, self):
            self._write(t, u, v, theta, rho, rho_unloaded, sig, Gamma0, plastic)
        if self.interrupt is not None:
            self.interrupt.check()

    def _write(self, t, u, v, theta, rho, rho_unloaded, sig, Gamma0, plastic):
        cd = {"theta": theta, "rho": rho, "rho_unloaded": rho_unloaded, "sigma_r": sig[:, 0],
              "sigma_theta": sig[:, 1], "sigma_z": sig[:, 2], "Gamma0": Gamma0,
              "plastic": plastic.astype(np.int64), "region": self._region}
        self._writer.write_data(float(t),
                                point_data={"u": np.array(u, dtype=float), "v": np.array(v, dtype=float)},
                                cell_data={k: [np.array(a)] for k, a in cd.items()})
        self.times.append(float(t))
        self.last = (float(t), np.array(u, dtype=float), np.array(theta, dtype=float))

    def close(self):
        """Finish the XDMF file and close the HDF5 file (a full disk: :class:`WriteFailed`)."""
        if self._open:
            self._open = False
            with _hdf5_errors(self.dir / "result.xdmf", self):
                self._writer.__exit__(None, None, None)

    def discard(self):
        """Close the files without finishing them (their directory is about to be removed). An HDF5
        file left in a failed state (a write that failed although the room was checked: the disk
        filled meanwhile) would crash the process when the HDF5 library closes it at exit: the
        process then ends without closing it (:data:`base.outputs.EXIT_AT_ONCE`)."""
        if self._open:
            self._open = False
            if self.failed:  # closing it would crash HDF5 now (a segmentation fault), and so at exit
                outputs.EXIT_AT_ONCE = True
                return
            with contextlib.suppress(Exception), _hdf5_errors(self.h5):
                self._writer.h5_file.close()

    def write_summary(self, summary, scene_dict, complete=True):
        """``summary.json`` (strict JSON, :func:`base.strict_json.dumps`): a complete run's summary must
        be finite; an incomplete run's non-finite numbers are written as ``null``."""
        data = dict(summary)
        data["scene"] = scene_dict
        data["times"] = list(self.times)
        text = dumps(data, indent=2, nulls="none" if complete else "all")
        outputs.write_text(self.dir / "summary.json", text)
