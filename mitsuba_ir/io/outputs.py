"""The output plan: what a command reads and writes, declared before any work, checked in one place.

Every command of the CLI declares an :class:`OutputPlan` -- its input files, the files it writes (side outputs
included: ``OUT.png``, ``OUT_irradiance.exr``, ``OUT_pixels.csv``), the folders it writes into and the files it will
write there -- and :meth:`OutputPlan.check` refuses, in one line (:class:`~mitsuba_ir.io.files.OutputError`, a
ValueError: exit 2) and before any work:

* a missing input, or a folder given for an input file;
* an output that is an input (compared after resolving symlinks, and by inode for hard links), including an input
  inside an output folder among the files the command writes there;
* two outputs with one name (``simulate -o o.exr --save-render o_irradiance.exr``);
* a folder where a file is written, a file where a folder is;
* an output whose folder cannot be written: tried by creating and removing a temporary file in the nearest existing
  folder (``os.access`` says yes to root everywhere, /proc included).

:meth:`OutputPlan.guard` then runs the work: if it fails, is interrupted (Ctrl-C) or terminated (SIGTERM, SIGHUP),
every planned output the run created is removed, with what it created in the planned folders (and those folders
when it made them); what was there before is not touched.  A file written through
:func:`~mitsuba_ir.io.files.atomic_output` is complete or absent, so an earlier result is either kept or replaced
whole.
"""
from __future__ import annotations

import contextlib
import dataclasses
import errno
import os
import shutil
import tempfile
from pathlib import Path

from mitsuba_ir.io import interrupt as _interrupt
from mitsuba_ir.io.files import OutputError, check_folder_writable, listing, umask


def _real(p: Path) -> Path:
    return Path(os.path.realpath(p))


def _same_file(a: Path, b: Path) -> bool:
    if _real(a) == _real(b):
        return True
    try:
        return os.path.samefile(a, b)  # a hard link
    except OSError:
        return False


@dataclasses.dataclass
class _Out:
    path: Path
    what: str
    folder: bool = False
    files: tuple = ()  # a folder's files (relative paths) the command writes there
    store: bool = False  # a folder written whole and renamed into place (a zarr store): replaced, never merged
    replace_set: tuple = ()  # a folder's sub-folders whose files are replaced as a set (stale ones removed)
    prefix: str | None = None  # only names starting with it are the run's (a folder shared with other files)
    keep: object = None  # keep(path): a new file the clean-up leaves (a finished task's cache entry)


class OutputPlan:
    """What one command reads and writes (see the module's docstring).

    ``plan.input(path, what)``, ``plan.output(path, what)``, ``plan.folder(path, what, files=[...])``; then
    ``plan.check()`` before any work and ``with plan.guard(): ...`` around it."""

    def __init__(self, command: str = "mitsuba-ir"):
        self.command = command
        self.inputs: list[tuple[Path, str]] = []
        self.outputs: list[_Out] = []

    # --- declaring -------------------------------------------------------------------------------------------
    def input(self, path, what: str = "input") -> OutputPlan:
        """An input file (a scene, a render, a spec): it must exist and no output may be it.

        Parameters
        ----------
        path : path-like
            The input.
        what : str
            Its role (the option's name), for the messages.

        Returns
        -------
        OutputPlan
            This plan.
        """
        if path is not None:
            self.inputs.append((Path(path), what))
        return self

    def output(self, path, what: str = "output") -> OutputPlan:
        """An output file the command writes (atomically).

        Parameters
        ----------
        path : path-like
            The output.
        what : str
            Its role, for the messages.

        Returns
        -------
        OutputPlan
            This plan.
        """
        if path is not None:
            self.outputs.append(_Out(Path(path), what))
        return self

    def store(self, path, what: str = "output") -> OutputPlan:
        """An output that is a folder written whole and renamed into place (a zarr store): no input may lie inside
        it; an earlier one is replaced.

        Parameters
        ----------
        path : path-like
            The store.
        what : str
            Its role, for the messages.

        Returns
        -------
        OutputPlan
            This plan.
        """
        if path is not None:
            self.outputs.append(_Out(Path(path), what, store=True))
        return self

    def folder(self, path, what: str = "output folder", files=(), replace_set=(), prefix=None,
               keep=None) -> OutputPlan:
        """An output folder: everything the run creates in it is removed if the run fails; ``files``: the paths
        (relative to it) the command writes there, checked against the inputs and the other outputs;
        ``replace_set``: sub-folders the command rewrites whole (:func:`replace_folder`); ``prefix``: only the new
        entries whose top-level name starts with it are the run's; ``keep(path)``: new files the clean-up leaves.

        Parameters
        ----------
        path : path-like
            The folder.
        what : str
            Its role, for the messages.
        files : iterable of str
            The files written in it (relative).
        replace_set : iterable of str
            Sub-folders rewritten whole.
        prefix : str, optional
            Only new entries starting with it are the run's.
        keep : callable, optional
            ``keep(path)`` -> True for what a failure keeps.

        Returns
        -------
        OutputPlan
            This plan.
        """
        if path is not None:
            self.outputs.append(_Out(Path(path), what, folder=True, files=tuple(files), replace_set=tuple(replace_set),
                                     prefix=prefix, keep=keep))
        return self

    # --- checking --------------------------------------------------------------------------------------------
    def _written(self):
        """(path, what) of every file the plan writes: the output files and each folder's declared files."""
        for o in self.outputs:
            if o.folder:
                for f in o.files:
                    yield o.path / f, f"{o.what} {o.path}'s {f}"
            elif not o.store:
                yield o.path, o.what

    def check(self) -> OutputPlan:
        """Refuse, in one line, what the module's docstring lists; returns the plan.

        Returns
        -------
        OutputPlan
            This plan.
        """
        for p, what in self.inputs:
            if not p.exists():
                raise OutputError(f"{what} {p}: no such file")
            if p.is_dir():
                raise OutputError(f"{what} {p} is a folder, not a file")
        for o in self.outputs:
            if (o.folder or o.store) and o.path.exists() and not o.path.is_dir():
                raise OutputError(f"{o.what} {o.path} exists and is not a folder")
            if o.store:
                for q, qwhat in self.inputs:
                    if _real(o.path) == _real(q) or _real(o.path) in _real(q).parents:
                        raise OutputError(f"{o.what} {o.path} would replace the {qwhat} {q}; choose another output")
            elif not o.folder and o.path.is_dir():
                raise OutputError(f"{o.what} {o.path} is a folder, not a file")
        seen: dict[Path, tuple[Path, str]] = {}
        stores = {_real(o.path): o for o in self.outputs if o.store}
        for p, what in self._written():
            if _real(p) in stores:
                raise OutputError(f"{what} {p} and {stores[_real(p)].what} {p} are one path; give them different names")
            if p.is_dir():
                raise OutputError(f"{what} {p} is a folder, not a file")
            for q, qwhat in self.inputs:
                if _same_file(p, q):
                    raise OutputError(f"{what} {p} is also an input (the {qwhat} {q}): the run would replace it; "
                                      "choose another output")
            r = _real(p)
            if r in seen:
                raise OutputError(f"{what} {p} and {seen[r][1]} {seen[r][0]} are one file; give them different "
                                  "names")
            seen[r] = (p, what)
        for o in self.outputs:  # an input inside a folder the run rewrites as a set
            for sub in o.replace_set:
                d = _real(o.path / sub)
                for q, qwhat in self.inputs:
                    if d in _real(q).parents:
                        raise OutputError(f"{qwhat} {q} is inside {o.path / sub}, which the run replaces; move it "
                                          "or choose another output folder")
        folders = {}
        for o in self.outputs:
            folders.setdefault(o.path if o.folder else (o.path.parent if str(o.path.parent) else Path(".")), o.what)
        for f, what in folders.items():
            check_folder_writable(f, what)
        return self

    # --- running ---------------------------------------------------------------------------------------------
    @contextlib.contextmanager
    def guard(self):
        """Run the block; if it raises (an error, Ctrl-C, SIGTERM, SIGHUP, a non-zero exit), remove what it created
        of the plan's outputs and re-raise.

        Yields
        ------
        None
        """
        before = {}
        made = []
        for o in self.outputs:
            if o.folder:
                before[o.path] = listing(o.path, o.prefix)
                if not o.path.exists():
                    made.append(o.path)
            else:
                before[o.path] = o.path.exists()
            top = o.path.parent
            while not top.exists() and top != top.parent:  # folders the run may create above an output
                made.append(top)
                top = top.parent
        try:
            yield self
        except BaseException as exc:
            if (isinstance(exc, SystemExit) and exc.code in (0, None)) or getattr(exc, "exit_code", None) == 0:
                raise  # (--help, a clean typer.Exit)
            self._remove_new(before)
            for d in sorted(set(made), key=lambda q: len(q.parts), reverse=True):
                _rmdir_if_empty(d)
            raise

    def _remove_new(self, before: dict) -> None:
        for o in self.outputs:
            if o.folder:
                new = listing(o.path, o.prefix) - before[o.path]
                for p in sorted(new, key=lambda q: len(q.parts), reverse=True):
                    if o.keep is not None and o.keep(p):
                        continue
                    if p.is_dir() and not p.is_symlink():
                        _rmdir_if_empty(p)  # emptied by the deeper entries first; a kept file keeps its folder
                    else:
                        _remove(p)
            elif not before[o.path]:
                _remove(o.path)


def _remove(p: Path) -> None:
    try:
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p, ignore_errors=True)
        elif p.exists() or p.is_symlink():
            p.unlink()
    except OSError:
        pass


def _rmdir_if_empty(d: Path) -> None:
    try:
        d.rmdir()
    except OSError:
        pass


def replace_folder(target, write, subfolder: str | None = None) -> Path:
    """Write a folder of files as a set: ``write(tmp)`` fills a fresh temporary folder beside ``target`` (or writes
    ``tmp / subfolder``, for a writer that must create its folder itself), which then replaces ``target`` whole: an
    earlier run's files that this run does not write (more frames, another band) are gone with it.  Concurrent
    writers each rename a complete folder into place (the last one wins).  On any error, Ctrl-C or SIGTERM the
    temporary goes and ``target`` is as it was.

    Parameters
    ----------
    target : path-like
        The folder.
    write : callable
        ``write(tmp)`` fills the temporary folder.
    subfolder : str, optional
        ``write`` writes ``tmp / subfolder``.

    Returns
    -------
    Path
        ``target``.
    """

    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    held = _interrupt.block()  # a signal between the temporary folder's creation and the try below would leave it
    try:
        holder = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".part", dir=target.parent))
    except BaseException:
        _interrupt.unblock(held)
        raise
    olds, done = [], False
    try:
        _interrupt.unblock(held)  # a signal held since the folder's creation raises here: the finally removes it
        write(holder)
        tmp = holder / subfolder if subfolder else holder
        _interrupt.check()
        os.chmod(tmp, 0o777 & ~umask())
        for _ in range(100):
            if target.exists():
                held = _interrupt.block()  # the aside folder created and recorded in one step
                try:
                    old = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".old", dir=target.parent))
                    try:
                        os.replace(target, old / "x")
                        olds.append(old)
                    except FileNotFoundError:  # another writer moved it first
                        shutil.rmtree(old, ignore_errors=True)
                finally:
                    _interrupt.unblock(held)
            try:
                os.rename(tmp, target)
                done = True
                break
            except OSError as exc:  # another writer's folder landed in between: move it aside, try again
                if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST):
                    raise
        else:
            raise OSError(errno.EBUSY, f"{target} kept changing under concurrent writers")
    finally:
        if not done and olds and not target.exists():  # failed after moving the earlier one aside: put it back
            try:
                os.replace(olds[-1] / "x", target)
            except OSError:
                pass
        shutil.rmtree(holder, ignore_errors=True)
        for old in olds:
            shutil.rmtree(old, ignore_errors=True)
    return target
