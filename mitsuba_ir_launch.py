"""The ``mitsuba-ir`` console script: Ctrl-C, SIGTERM and SIGHUP are honoured from the first instruction.

SIGTERM (``timeout``, ``kill``, a batch scheduler) and SIGHUP are handled as Ctrl-C is -- the same clean-up, one
line (``mitsuba-ir: terminated (SIGTERM)``), exit 143 / 129 -- and what follows for SIGINT holds for them.

This top-level module imports nothing heavy.  It installs a SIGINT handler *before*
``mitsuba_ir`` (NumPy, SciPy, Dr.Jit, Mitsuba: ~1 s) is imported, so an interrupt at any moment
-- imports, scene load, passes, compositing, writing -- ends the run with exit code 130 and one
line, ``mitsuba-ir: interrupted``, and no output file.

* The handler is installed even when the process started with SIGINT ignored: a background job
  of a non-interactive shell inherits SIG_IGN, which once made ``kill -INT`` in the first second
  a no-op (the render ran on, wrote its file and exited 0).
* During the imports the handler only records the signal: a KeyboardInterrupt raised inside the
  initialisation of Dr.Jit's or Mitsuba's extension modules left them half-built (a NameError
  traceback, or an abort at exit, seen 2 of 13 times); the run stops right after the imports.
* An interrupted run leaves with ``os._exit(130)`` after flushing: every output's temporary has
  been removed by then (their ``finally`` blocks ran), and skipping the interpreter's
  finalisation avoids Dr.Jit's shutdown of a kernel that was cut short.
"""
import os
import signal
import sys

#: the signals handled from the first instruction: SIGINT 130, SIGTERM 143, SIGHUP 129 (128 + the number)
_SAID = {signal.SIGINT: "interrupted", signal.SIGTERM: "terminated (SIGTERM)", signal.SIGHUP: "hung up (SIGHUP)"}

_hit = None


def _record(signum, frame) -> None:
    global _hit
    if _hit is None or _hit == signal.SIGINT:
        _hit = signum


def _interrupted(say: bool = True, signum: int = signal.SIGINT) -> None:
    if say:
        sys.stderr.write(f"mitsuba-ir: {_SAID.get(signum, 'interrupted')}\n")
    for f in (sys.stdout, sys.stderr):
        try:
            f.flush()
        except Exception:  # noqa: BLE001  (a closed pipe must not turn 130 into a traceback)
            pass
    os._exit(128 + int(signum))


def _signum(exc) -> int:
    return int(getattr(exc, "signum", signal.SIGINT))


def main() -> None:
    for s in _SAID:
        if s == signal.SIGHUP and signal.getsignal(s) == signal.SIG_IGN:
            continue  # nohup: keep ignoring the hang-up
        signal.signal(s, _record)
    try:
        from mitsuba_ir.cli.main import main as cli_main
    except KeyboardInterrupt as exc:
        _interrupted(signum=_hit or _signum(exc))
    if _hit is not None:
        _interrupted(signum=_hit)
    try:
        cli_main()  # installs mitsuba_ir.io.interrupt.handler (raises KeyboardInterrupt / Terminated)
    except KeyboardInterrupt as exc:
        _interrupted(signum=_signum(exc))
    except SystemExit as exc:
        if exc.code in (130, 143, 129):  # the CLI said "interrupted" / "terminated" already
            _interrupted(say=False, signum=exc.code - 128)
        _quiet_exit()
        raise
    _quiet_exit()


def _quiet_exit() -> None:
    """The command has ended (its outputs complete, or refused): a signal now is only recorded, so that it cannot
    raise into the interpreter's shutdown and print a traceback over the command's last line."""
    for s in _SAID:
        try:
            signal.signal(s, _record)
        except (ValueError, OSError):
            pass


if __name__ == "__main__":
    main()
