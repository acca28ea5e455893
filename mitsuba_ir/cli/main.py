"""Command-line interface, ``mitsuba-ir COMMAND``: ``demo``, ``render``, ``camera``, ``study``, ``retrieve``,
``scenes``, ``sweep``, ``bench`` (``mitsuba-ir --help`` lists them with their options).

Parsing and printing only: the work is done by the layers below (docs/architecture.md).  Bad input is reported in
one line naming what is wrong, with exit status 2; Ctrl-C exits 130 and leaves nothing half-written.
"""
from __future__ import annotations

import typer

from mitsuba_ir.cli.app import CliError, app

# the commands register with the app when their modules are imported, in the order `mitsuba-ir --help` lists them
# isort: off
from mitsuba_ir.cli import demo  # noqa: F401, E402
from mitsuba_ir.cli import render  # noqa: F401, E402
from mitsuba_ir.cli import camera  # noqa: F401, E402
from mitsuba_ir.cli import study  # noqa: F401, E402
from mitsuba_ir.cli import retrieve  # noqa: F401, E402
from mitsuba_ir.cli import scenes  # noqa: F401, E402
from mitsuba_ir.cli import sweep  # noqa: F401, E402
from mitsuba_ir.cli import bench  # noqa: F401, E402
# isort: on


def main() -> None:
    import signal
    import threading

    from mitsuba_ir.io import interrupt as _interrupt

    if threading.current_thread() is threading.main_thread():
        # also when started with SIGINT ignored (a background job of a script): Ctrl-C / kill -INT
        # always ends a command with 130 and no output (mitsuba_ir_launch installs one before imports)
        signal.signal(signal.SIGINT, _interrupt.handler)
    from mitsuba_ir.io.spectral_exr import SpectralExrError
    from mitsuba_ir.kernel.llvm import LibLLVMNotFoundError
    from mitsuba_ir.physics.atmosphere import AtmosphereError
    from mitsuba_ir.render.core import RenderError
    from mitsuba_ir.scene.builder import SceneError
    from mitsuba_ir.scene.geometry import GeometryError

    try:
        rv = app(standalone_mode=False)
    except KeyboardInterrupt:
        typer.echo("mitsuba-ir: interrupted", err=True)
        raise SystemExit(130) from None
    except (CliError, RenderError, SceneError, AtmosphereError, GeometryError, SpectralExrError, ValueError,
            LibLLVMNotFoundError) as exc:  # one clear line, exit 2
        typer.echo(f"mitsuba-ir: error: {exc}", err=True)
        raise SystemExit(2) from None
    except typer.Exit as exc:  # --version, --help
        raise SystemExit(exc.exit_code) from None
    except typer.Abort as exc:
        if isinstance(exc.__context__, KeyboardInterrupt) or isinstance(exc.__cause__, KeyboardInterrupt):
            typer.echo("mitsuba-ir: interrupted", err=True)
            raise SystemExit(130) from None
        raise SystemExit(1) from None
    except typer.TyperException as exc:  # usage errors (typer's public base class of its click errors)
        msg = exc.format_message() if hasattr(exc, "format_message") else str(exc)
        if msg:  # (no_args_is_help: the help is the message; no empty "error:" line)
            typer.echo(f"mitsuba-ir: error: {msg}", err=True)
        raise SystemExit(getattr(exc, "exit_code", 2) if msg else 0) from None
    if isinstance(rv, int) and rv:  # typer returns 130 for an interrupt it caught itself
        if rv == 130:
            typer.echo("mitsuba-ir: interrupted", err=True)
        raise SystemExit(rv) from None


if __name__ == "__main__":
    main()
