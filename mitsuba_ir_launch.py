"""The ``mitsuba-ir`` console script: Ctrl-C is honoured from the first instruction.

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

_hit = False


def _record(signum, frame) -> None:
    global _hit
    _hit = True


def _interrupted(say: bool = True) -> None:
    if say:
        sys.stderr.write("mitsuba-ir: interrupted\n")
    for f in (sys.stdout, sys.stderr):
        try:
            f.flush()
        except Exception:  # noqa: BLE001  (a closed pipe must not turn 130 into a traceback)
            pass
    os._exit(130)


def main() -> None:
    signal.signal(signal.SIGINT, _record)
    try:
        from mitsuba_ir.cli.main import main as cli_main
    except KeyboardInterrupt:
        _interrupted()
    if _hit:
        _interrupted()
    try:
        cli_main()  # installs mitsuba_ir.io.interrupt.handler (raises KeyboardInterrupt)
    except KeyboardInterrupt:
        _interrupted()
    except SystemExit as exc:
        if exc.code == 130:  # the CLI said "interrupted" already
            _interrupted(say=False)
        raise


if __name__ == "__main__":
    main()
