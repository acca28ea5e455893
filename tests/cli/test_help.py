"""The root command loads a command's module only when that command is resolved: `mitsuba-ir --help` lists every
command from `cli.app.COMMANDS` without importing one, and the table is the app's commands."""
import subprocess
import sys

from typer.testing import CliRunner

from mitsuba_ir.cli import app as A


def test_the_table_is_the_registered_commands_in_order():
    """Every command module registers the commands the table names, and the table names every registered command
    (a command added without a row, or a row without a module, fails here)."""
    A.load_commands()
    registered = [A.command_name(c) for c in A.app.registered_commands]
    assert sorted(registered) == sorted(A.COMMANDS)
    assert len(set(registered)) == len(registered)


def test_root_help_lists_every_command_and_imports_none_of_them():
    code = ("import sys\n"
            "sys.argv = ['mitsuba-ir', '--help']\n"
            "from mitsuba_ir.cli.main import main\n"
            "code = 0\ntry:\n    main()\nexcept SystemExit as e:\n    code = e.code\n"
            f"names = {sorted(A.COMMANDS)!r}\n"
            "print('LOADED', code, sorted(n for n in names if 'mitsuba_ir.cli.' + n in sys.modules))\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr[-2000:]
    assert p.stdout.strip().splitlines()[-1] == "LOADED 0 []"
    listing = p.stdout.split("Commands:")[1]
    rows = [ln.split(None, 1) for ln in listing.strip().splitlines()[:-1]]
    assert [r[0] for r in rows] == list(A.COMMANDS)  # the table's order
    assert [r[1] for r in rows] == list(A.COMMANDS.values())  # each line whole (none cut to "...")


def test_each_command_builds_on_demand_with_its_own_help():
    """Each command resolved by a root that holds none (built then from its module) shows its own usage and options,
    and its line in the root help is the table's also once it is built; a mistyped name is told the close one."""
    runner = CliRunner()
    for name in A.COMMANDS:
        cmd = A.LazyGroup(name="mitsuba-ir", commands={}).get_command(None, name)
        assert cmd is not None and cmd.name == name and cmd.get_short_help_str(200) == A.COMMANDS[name]
        r = runner.invoke(A.app, [name, "--help"], prog_name="mitsuba-ir")
        assert r.exit_code == 0, (name, r.output[-500:])
        assert r.output.startswith(f"Usage: mitsuba-ir {name} ") and "--help" in r.output, name
    assert A.LazyGroup(name="mitsuba-ir", commands={}).get_command(None, "frob") is None
    r = runner.invoke(A.app, ["rendr"], prog_name="mitsuba-ir")
    assert r.exit_code == 2 and "Did you mean 'render'?" in r.output
