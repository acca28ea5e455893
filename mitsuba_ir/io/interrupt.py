"""Ctrl-C, SIGTERM and SIGHUP that cannot be lost.

A signal may arrive while C++ code (Dr.Jit, Mitsuba, an HDF5 or EXR writer) runs; the exception Python raises
afterwards can be swallowed by such code.  The CLI's handler (:func:`handler`) therefore also records the signal, and
the points that make a result permanent -- the rename of every output file (:func:`mitsuba_ir.io.files.atomic_output`)
and the end of each render launch -- call :func:`check`, which raises once for a recorded signal.  So an interrupted
or terminated command never leaves a file behind, whenever the signal came.

SIGINT raises :class:`KeyboardInterrupt`; SIGTERM (what ``timeout``, ``kill`` and a batch scheduler send) and SIGHUP
(the terminal closed) raise :class:`Terminated`, a subclass of it: every clean-up that runs for Ctrl-C runs for them,
and the CLI exits ``128 + signal number`` (130, 143, 129) with one line (:func:`message`).
"""
from __future__ import annotations

import signal

#: the signals the CLI handles, with what it says
SIGNALS = {signal.SIGINT: "interrupted", signal.SIGTERM: "terminated (SIGTERM)", signal.SIGHUP: "hung up (SIGHUP)"}


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP: handled like Ctrl-C (the same clean-up), with its own exit status."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = int(signum)


_requested: int | None = None
_last: int | None = None


def request(signum: int = signal.SIGINT) -> None:
    """Record a signal (called from signal handlers); a SIGTERM or SIGHUP is not downgraded by a later SIGINT.

    Parameters
    ----------
    signum : int
        The signal.
    """
    global _requested, _last
    if _requested is None or _requested == signal.SIGINT:
        _requested = int(signum)
    if _last is None or _last == signal.SIGINT:
        _last = int(signum)


def last_signal() -> int | None:
    """The signal this process received (SIGTERM/SIGHUP before SIGINT), or None: what an exit code of 130 that
    lost its exception (typer's ``Exit(130)``) stood for.

    Returns
    -------
    int or None
    """
    return _last


def exception(signum: int) -> KeyboardInterrupt:
    """The exception a signal raises: KeyboardInterrupt for SIGINT, :class:`Terminated` otherwise.

    Parameters
    ----------
    signum : int
        The signal.

    Returns
    -------
    KeyboardInterrupt
        Or :class:`Terminated`.
    """
    return KeyboardInterrupt() if signum == signal.SIGINT else Terminated(signum)


def block():
    """Hold the signals of :data:`SIGNALS` for this thread (they stay pending) around a step that must not be cut in
    two, such as creating and removing a file; returns what :func:`unblock` restores. Where the platform has no
    signal mask, nothing is held.

    Returns
    -------
    object
        The previous mask (or None).
    """
    if not hasattr(signal, "pthread_sigmask"):
        return None
    return signal.pthread_sigmask(signal.SIG_BLOCK, set(SIGNALS))


def unblock(previous) -> None:
    """Restore the mask :func:`block` returned: a signal held meanwhile is delivered now (its handler raises here).

    Parameters
    ----------
    previous : object
        :func:`block`'s result.
    """
    if previous is not None:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def handler(signum, frame) -> None:
    """Signal handler of the CLI (SIGINT, SIGTERM, SIGHUP): record the signal and raise its exception.

    Parameters
    ----------
    signum : int
        The signal.
    frame : frame
        The interrupted frame (unused).
    """
    request(signum)
    raise exception(signum)


def install() -> None:
    """Install :func:`handler` for every signal of :data:`SIGNALS` (main thread only), also where the process started
    with one ignored (a background job inherits SIGINT ignored) -- except SIGHUP ignored on purpose (``nohup``)."""
    for s in SIGNALS:
        if s == signal.SIGHUP and signal.getsignal(s) == signal.SIG_IGN:
            continue
        signal.signal(s, handler)


def signum_of(exc: BaseException) -> int:
    """The signal behind an interrupt exception: SIGTERM/SIGHUP for :class:`Terminated`, else SIGINT.

    Parameters
    ----------
    exc : BaseException
        The interrupt.

    Returns
    -------
    int
        The signal.
    """
    return exc.signum if isinstance(exc, Terminated) else int(signal.SIGINT)


def message(signum: int) -> str:
    """The CLI's one line for a signal, ``mitsuba-ir: interrupted`` for Ctrl-C.

    Parameters
    ----------
    signum : int
        The signal.

    Returns
    -------
    str
    """
    return f"mitsuba-ir: {SIGNALS.get(signum, f'stopped by signal {signum}')}"


def exit_code(signum: int) -> int:
    """The shell's convention: 128 + the signal's number (130 SIGINT, 143 SIGTERM, 129 SIGHUP).

    Parameters
    ----------
    signum : int
        The signal.

    Returns
    -------
    int
    """
    return 128 + int(signum)


def pending() -> int | None:
    """The recorded signal not yet raised by :func:`check`, or None.

    Returns
    -------
    int or None
    """
    return _requested


def check() -> None:
    """Raise the exception of a signal recorded since the last check (and forget it)."""
    global _requested
    if _requested is not None:
        s, _requested = _requested, None
        raise exception(s)
