"""Command-line interface, ``mitsuba-ir COMMAND``: ``demo``, ``render``, ``camera``, ``simulate``, ``study``, ``retrieve``,
``scenes``, ``sweep``, ``bench`` (``mitsuba-ir --help`` lists them with their options).

Parsing and printing only: the work is done by the layers below (docs/architecture.md).  Bad input is reported in
one line naming what is wrong, with exit status 2; Ctrl-C exits 130 and leaves nothing half-written.
"""
from __future__ import annotations

import signal
import sys
import threading
import warnings

import typer

from mitsuba_ir.cli.app import COMMANDS, CliError, app, log
from mitsuba_ir.io import interrupt as _interrupt
from mitsuba_ir.io.provenance import set_command
from mitsuba_ir.kernel.llvm import LibLLVMNotFoundError  # (the standard library only)

# the commands: their modules load when one runs or shows its help (cli.app.COMMANDS), not for --help


#: the global options: flags, and options that take a value
GLOBAL_FLAGS = ("-q", "--quiet", "-v", "--verbose")
GLOBAL_VALUED = ("--log-level", "--threads")


def hoist_global_options(argv: list[str], commands) -> list[str]:
    """``argv`` with the global options that follow the command moved before it (``mitsuba-ir camera x.exr -q`` =
    ``mitsuba-ir -q camera x.exr``); nothing after ``--`` moves."""
    i = 0
    while i < len(argv) and argv[i] not in commands:  # the global options before the command stay
        i += 2 if argv[i] in GLOBAL_VALUED else 1
    if i >= len(argv):
        return list(argv)
    head, cmd, rest = list(argv[:i]), argv[i], list(argv[i + 1:])
    moved, kept, j = [], [], 0
    while j < len(rest):
        a = rest[j]
        if a == "--":
            kept += rest[j:]
            break
        if a in GLOBAL_FLAGS or any(a.startswith(o + "=") for o in GLOBAL_VALUED):
            moved.append(a)
        elif a in GLOBAL_VALUED and j + 1 < len(rest):
            moved += [a, rest[j + 1]]
            j += 1
        else:
            kept.append(a)
        j += 1
    return head + moved + [cmd] + kept


def interrupted_by(exc: BaseException):
    """The KeyboardInterrupt (or :class:`~mitsuba_ir.io.interrupt.Terminated`) that ``exc`` is, or was raised while
    handling or because of, else None: Ctrl-C during a lazy import of an extension module surfaces as ``ImportError:
    initialization failed`` caused by it."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


def signal_behind(exc: BaseException):
    """The interrupt behind a failure: :func:`interrupted_by`'s, or, where the exception lost it, that of the signal
    recorded and not yet raised (:func:`~mitsuba_ir.io.interrupt.pending`): C++ code that calls back into Python (a
    Mitsuba plugin's constructor, Dr.Jit's tracing) turns the handler's exception into a RuntimeError of its own text,
    so a SIGTERM there once ended a command with a traceback and exit 1 instead of 143; None when no signal came.

    Parameters
    ----------
    exc : BaseException
        The failure.

    Returns
    -------
    KeyboardInterrupt or None
    """
    found = interrupted_by(exc)
    if found is not None:
        return found
    s = _interrupt.pending()
    return None if s is None else _interrupt.exception(s)


def _stopped(exc: BaseException) -> SystemExit:
    """One line for a signal's exception, and the exit 128 + its number (130 SIGINT, 143 SIGTERM, 129 SIGHUP)."""
    s = _interrupt.signum_of(exc)
    typer.echo(_interrupt.message(s), err=True)
    return SystemExit(_interrupt.exit_code(s))


def main() -> None:
    """The CLI's one exit path: each outcome (result, refusal, usage error, interrupt, signal) to its line and code.
    Every input error of the package is a ValueError (RenderError, SceneError, AtmosphereError, GeometryError,
    SpectralExrError, HeaderError, ...): caught as such, so that --help and usage errors import none of them."""
    _start()

    try:
        import typer.main as typer_main  # lazy: loaded when the command runs, not for --help

        rv = typer_main.get_command(app)(args=hoist_global_options(sys.argv[1:], COMMANDS), prog_name="mitsuba-ir",
                                         standalone_mode=False)
    except KeyboardInterrupt as exc:
        raise _stopped(exc) from None
    except (CliError, ValueError, LibLLVMNotFoundError) as exc:  # one clear line, exit 2
        if signal_behind(exc) is not None:
            raise _stopped(signal_behind(exc)) from None
        typer.echo(f"mitsuba-ir: error: {one_line(exc)}", err=True)
        raise SystemExit(2) from None
    except typer.Exit as exc:  # --version, --help; typer's Exit(130) for an interrupt it caught (its cause)
        if signal_behind(exc) is not None:
            raise _stopped(signal_behind(exc)) from None
        raise SystemExit(exc.exit_code) from None
    except typer.Abort as exc:
        if signal_behind(exc) is not None:
            raise _stopped(signal_behind(exc)) from None
        raise SystemExit(1) from None
    except typer.TyperException as exc:  # usage errors (typer's public base class of its click errors)
        raise _usage_exit(exc) from None
    except OSError as exc:  # a file the command could not read or write after its checks (a disk full, a race)
        if signal_behind(exc) is not None:
            raise _stopped(signal_behind(exc)) from None
        where = f" {exc.filename}" if getattr(exc, "filename", None) else ""
        typer.echo(f"mitsuba-ir: error:{where}: {exc.strerror or exc}", err=True)
        raise SystemExit(2) from None
    except Exception as exc:  # Ctrl-C inside a lazy import (or any C extension) arrives wrapped
        if signal_behind(exc) is not None:
            raise _stopped(signal_behind(exc)) from None
        raise
    if isinstance(rv, int) and rv:  # typer returns 130 for an interrupt it caught itself (SIGTERM's too)
        if rv == 130:
            s = _interrupt.last_signal() or signal.SIGINT
            typer.echo(_interrupt.message(s), err=True)
            raise SystemExit(_interrupt.exit_code(s)) from None
        raise SystemExit(rv) from None


def _start() -> None:
    """Signals handled from the first moment (in the main thread: also when started with SIGINT ignored, a
    background job of a script, Ctrl-C / kill -INT always ends a command with 130 and no output, SIGTERM with 143,
    SIGHUP with 129; mitsuba_ir_launch records them before the imports), the command line recorded for every
    output (io.provenance), warnings as lines."""

    if threading.current_thread() is threading.main_thread():
        _interrupt.install()
    set_command(["mitsuba-ir", *sys.argv[1:]])
    _warnings_as_lines()


def _usage_exit(exc) -> SystemExit:
    """A usage error's line and exit code (a bare `mitsuba-ir`: its help, exit 0)."""
    ctx = getattr(exc, "ctx", None)
    if ctx is not None and exc.format_message() == ctx.get_help():
        typer.echo(exc.format_message())
        return SystemExit(0)
    msg = exc.format_message() if hasattr(exc, "format_message") else str(exc)
    if msg:  # (no_args_is_help: the help is the message; no empty "error:" line)
        typer.echo(f"mitsuba-ir: error: {one_line(msg)}", err=True)
    return SystemExit(getattr(exc, "exit_code", 2) if msg else 0)


def _warnings_as_lines() -> None:
    """Every Python warning (the package's MeltingWarning, SaturationWarning, a cache entry recomputed ...) as one
    ``mitsuba-ir: warning: ...`` line on stderr, not Python's two lines with a file name and source line."""

    def show(message, category, filename, lineno, file=None, line=None):
        log.warning("%s", one_line(message))

    warnings.showwarning = show


def one_line(exc) -> str:
    """An error's message as one line (the first line of a multi-line message, whitespace collapsed)."""
    text = str(exc).strip()
    return " ".join(text.splitlines()[0].split()) if text else type(exc).__name__


if __name__ == "__main__":
    main()
