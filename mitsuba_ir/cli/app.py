"""The ``mitsuba-ir`` application: the typer app, the global options, logging, the consoles (results on stdout,
progress and messages on stderr) and what every command shares (one-line errors, clean-up on Ctrl-C, -D parsing,
progress bars)."""
from __future__ import annotations

import difflib
import functools
import importlib
import logging
import math
import re
import sys
import time

import typer
from rich.console import Console
from rich.logging import RichHandler
from typer._click.exceptions import UsageError
from typer._click.utils import make_default_short_help
from typer.core import TyperGroup

from mitsuba_ir.cli.choices import LogLevel, value
from mitsuba_ir.kernel.runtime import set_threads

#: the commands, in the order `mitsuba-ir --help` lists them, with the one line it shows for each (their short
#: help). Each is the module ``mitsuba_ir.cli.<name>``, which registers the command with the app when imported:
#: the root command imports a command's module only when that command runs or shows its help, so that
#: ``mitsuba-ir --help`` loads none of them (tests/cli/test_help.py holds this table to the registered commands).
COMMANDS = {
    "camera": "Camera model on a render: MTFs, FPA, QE, noise, SNR.",
    "demo": "Run the main job on the default scenario (Table 4.1).",
    "render": "Render a scene to spectral radiance as a spectral EXR.",
    "simulate": "Render and put through the camera in one process.",
    "characterize": "EMVA 1288 characterisation of the simulated camera.",
    "study": "The thesis' 264-configuration SNR study and report.",
    "retrieve": "Hot-spot temperature and emissivity from two bands.",
    "scenes": "List the shipped scenes; optionally copy them out.",
    "examples": "List the shipped examples; optionally copy them out.",
    "sweep": "Parameter sweep on Dask, results as an xarray Dataset.",
    "atmosphere": "Path transmittance and radiances from LOWTRAN7.",
    "bench": "Accuracy against CPU time of the routes and defaults.",
    "heat": "Laser heating of the missile's skin over time.",
    "sequence": "Frames of the heated skin through the camera, retrieved.",
}


def command_name(info) -> str:
    """A registered command's name (typer's CommandInfo: its name, else its function's)."""
    return info.name or info.callback.__name__


def load_commands() -> None:
    """Import every command's module (each registers its command with the app), as the eager CLI did."""
    for name in COMMANDS:
        _load(name)


def _load(name: str) -> None:
    """Import the command's module (it registers the command with the app)."""
    importlib.import_module(f"mitsuba_ir.cli.{name}")


class _Summary:
    """A command's line in the root help without its module: what click's listing asks of a command."""

    hidden = False

    def __init__(self, text: str):
        self.text = text

    def get_short_help_str(self, limit: int = 45) -> str:
        return make_default_short_help(self.text, limit)


class LazyGroup(TyperGroup):
    """The root command: the commands of :data:`COMMANDS`, each built from its module when it is resolved (to run,
    or for its own help); the root's help lists them from the table."""

    def list_commands(self, ctx) -> list[str]:
        return list(COMMANDS)

    def get_command(self, ctx, name: str):
        if name not in self.commands and name in COMMANDS:
            import typer.main as typer_main  # lazy: typer's command builder, needed once a command is resolved

            _load(name)
            info = next(c for c in app.registered_commands if command_name(c) == name)
            self.add_command(typer_main.get_command_from_info(
                info, pretty_exceptions_short=app.pretty_exceptions_short, rich_markup_mode=app.rich_markup_mode),
                name)
        cmd = super().get_command(ctx, name)
        if cmd is not None and name in COMMANDS:
            cmd.short_help = COMMANDS[name]
        return cmd

    def resolve_command(self, ctx, args):
        try:
            return self._click_resolve_command(ctx, args)
        except UsageError as e:  # a mistyped command: the close names from the table (typer's from those built)
            matches = difflib.get_close_matches(args[0], list(COMMANDS)) if args else []
            if matches:
                e.message = f"{e.message.rstrip('.')}. Did you mean {', '.join(repr(m) for m in matches)}?"
            raise

    def format_commands(self, ctx, formatter) -> None:
        names = self.list_commands(ctx)  # (a built command's short help is the table's too: get_command)
        limit = formatter.width - 6 - max(len(n) for n in names)
        with formatter.section("Commands"):
            formatter.write_dl([(n, _Summary(COMMANDS[n]).get_short_help_str(limit)) for n in names])


# rich_markup_mode=None: help texts are plain text, so units in brackets ("tau [s]", "[e-]") show as written
app = typer.Typer(add_completion=False, no_args_is_help=True, rich_markup_mode=None, cls=LazyGroup,
                  help="mitsuba-ir: spectral infrared camera simulator on Mitsuba 3.")


# markup=False: tables and messages print as written, units in brackets included ("[nm]", "[e-]", "[s]")
console = Console(width=None if Console().is_terminal else 120, markup=False)


err_console = Console(stderr=True, width=None if Console(stderr=True).is_terminal else 120, markup=False)


def _version(value: bool) -> None:
    if value:
        from importlib.metadata import version  # lazy: 35 ms of start-up that only --version needs

        typer.echo(f"mitsuba-ir {version('mitsuba-ir')}")
        raise typer.Exit()


#: set by the global options (see _root)
STATE = {"quiet": False}


log = logging.getLogger("mitsuba_ir")


LOG_LEVELS = tuple(x.value for x in LogLevel)


class _PlainFormatter(logging.Formatter):
    """``mitsuba-ir: warning: message`` -- one greppable line per record (stderr that is not a terminal)."""

    def format(self, record):
        return f"mitsuba-ir: {record.levelname.lower()}: {record.getMessage()}"


def setup_logging(level: str = "warning") -> None:
    """Log records of ``mitsuba_ir`` go to stderr: through rich's handler on a terminal, as one plain
    ``mitsuba-ir: <level>: ...`` line otherwise."""
    if level not in LOG_LEVELS:
        raise CliError(f"--log-level must be one of {', '.join(LOG_LEVELS)}, got {level!r}")
    if err_console.is_terminal:
        handler = RichHandler(console=err_console, show_time=False, show_path=False, markup=False)
    else:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(_PlainFormatter())
    log.handlers[:] = [handler]
    log.setLevel(level.upper())
    log.propagate = False


@app.callback()
def _root(version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                       help="print the version and exit"),
          quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress bars or status lines; "
                                     "warnings and errors still go to stderr, results to stdout"),
          verbose: bool = typer.Option(False, "--verbose", "-v", help="log each stage (= --log-level info)"),
          log_level: LogLevel = typer.Option(LogLevel.warning, case_sensitive=False, help="log records at this level and above (stderr)"),
          threads: int | None = typer.Option(None, min=1, help="Dr.Jit/Mitsuba worker threads (default: all cores)")) -> None:
    """mitsuba-ir: spectral infrared camera simulator on Mitsuba 3.

    Results (tables, "wrote ...") go to stdout; progress, log records, warnings and errors to stderr."""
    if quiet and verbose:
        raise CliError("give --quiet or --verbose, not both")
    STATE["quiet"] = quiet
    level = value(log_level).lower()
    setup_logging("info" if verbose and level == "warning" else level)
    if threads is not None:
        set_threads(threads)
        log.info("Dr.Jit threads: %d", threads)


def check_finite_options(kwargs: dict) -> None:
    """Every number a command is given must be finite: NaN or inf in any option (``--length-m inf``) is one line
    naming the option, before any work (typer's ``min=`` lets inf and NaN through)."""
    for name, v in kwargs.items():
        vals = v if isinstance(v, (tuple, list)) else (v,)
        for x in vals:
            if isinstance(x, float) and not math.isfinite(x):
                raise CliError(f"--{name.replace('_', '-')} must be a finite number, got {x}")


def contract(plan_of):
    """Command decorator: the command's contract with its files.  ``plan_of(kwargs)`` returns the command's
    :class:`~mitsuba_ir.io.outputs.OutputPlan` (its inputs, output files, side outputs and folders, from its
    options; it may raise :class:`CliError` for an option it cannot plan with); the plan is checked before any work
    (one line, exit 2: an output that is an input, two outputs with one name, an unwritable folder, a missing input)
    and the command runs inside :meth:`~mitsuba_ir.io.outputs.OutputPlan.guard`: if it fails, is interrupted or
    terminated, what it created of its outputs is removed."""
    def deco(fn):
        @functools.wraps(fn)
        def wrapper(*args, **kwargs):
            check_finite_options(kwargs)
            plan = plan_of(kwargs)
            plan.check()
            with plan.guard():
                return fn(*args, **kwargs)
        wrapper.output_plan = plan_of  # (the contract test reads it)
        return wrapper
    return deco


class CliError(Exception):
    """Bad input: printed as one line, exit status 2."""


def notice(message: str) -> None:
    """A status line on stderr, ``mitsuba-ir: message`` (silenced by ``-q``, like the progress bars)."""
    if not STATE["quiet"]:
        err_console.print(f"mitsuba-ir: {message}", highlight=False)


def parse_defines(defines) -> dict:
    out = {}
    for d in defines or []:
        if "=" not in d or not d.split("=", 1)[0].strip():
            raise CliError(f"-D expects name=value, got {d!r}")
        k, v = d.split("=", 1)
        k, v = k.strip(), v.strip()
        try:
            x = float(v)
        except ValueError:
            x = None
        if x is not None and not math.isfinite(x):
            raise CliError(f"-D {k}={v}: must be a finite number")
        out[k] = v
    return out


class LogProgress:
    """Progress for a log (stderr not a terminal: SLURM, CI, ``2> log``): one line per stage (a new description
    without its counters) and a heartbeat every 10 % of the total (and at 100 %) or every ``heartbeat_s`` seconds, with the elapsed
    time and an ETA, as ``mitsuba-ir: progress: ...``; nothing before the first step, so that an input error found
    first is still the only line.  The subset of ``rich.progress.Progress`` the commands use."""

    def __init__(self, stream=None, heartbeat_s: float = 30.0, clock=None):
        self.stream = stream if stream is not None else sys.stderr
        self.heartbeat_s = heartbeat_s
        self.clock = clock or time.monotonic
        self.columns = ()
        self._tasks = {}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def add_task(self, description: str, total=None, **_):
        t = {"description": description, "total": total, "completed": 0.0, "t0": self.clock(), "last_t": self.clock(),
             "last_frac": 0.0, "stage": None}
        self._tasks[len(self._tasks)] = t  # (no line yet: an input error before the first step stays alone)
        return len(self._tasks) - 1

    def update(self, task, advance=None, completed=None, description=None, total=None, **_):
        t = self._tasks[task]
        if total is not None:
            t["total"] = total
        if completed is not None:
            t["completed"] = float(completed)
        if advance:
            t["completed"] += float(advance)
        if description is not None:
            t["description"] = description
            self._stage(t, description)
        now, tot = self.clock(), t["total"]
        frac = t["completed"] / tot if tot else None
        if (frac is not None and (frac - t["last_frac"] >= 0.1 or (frac >= 1 > t["last_frac"]))) \
                or now - t["last_t"] >= self.heartbeat_s:
            self._line(t, now, frac)

    def _stage(self, t, description):
        stage = re.sub(r"\s*\d+\s*/\s*\d+.*$|\s+bin \d+.*$|: iteration \d+$", "", description)  # no counters
        if stage != t["stage"]:
            t["stage"] = stage
            self._line(t, self.clock(), t["completed"] / t["total"] if t["total"] else None)

    def _line(self, t, now, frac):
        el = now - t["t0"]
        done = f"{100 * frac:.0f} %, " if frac is not None else ""
        eta = f", ETA {el / frac - el:.0f} s" if frac and 0 < frac < 1 else ""
        print(f"mitsuba-ir: progress: {t['description']} ({done}{el:.0f} s elapsed{eta})", file=self.stream,
              flush=True)
        t["last_t"], t["last_frac"] = now, frac if frac is not None else t["last_frac"]


def progress_bar():
    """A progress display on stderr: a transient rich bar on a terminal, :class:`LogProgress` lines otherwise
    (both off with ``-q``).  Results (tables, "wrote ...") go to stdout: ``mitsuba-ir camera ... > table.txt``
    stays clean; the bar is transient, so an error after it started is still the only line on stderr."""
    if not STATE["quiet"] and not err_console.is_terminal:
        return LogProgress()
    # lazy: rich.progress is 20 ms of every start-up (--help included) that only a bar on a terminal needs
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    return Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                    console=err_console, transient=True, disable=STATE["quiet"])
