"""The one way the tests reach the command line: the installed ``mitsuba-ir`` executable beside this interpreter."""
import subprocess
import sys
from pathlib import Path

#: the ``mitsuba-ir`` executable of this environment
EXE = Path(sys.executable).with_name("mitsuba-ir")


def run_cli(*args, timeout: float = 600, **kw) -> subprocess.CompletedProcess:
    """``mitsuba-ir ARGS`` (each argument as a string), output captured as text."""
    return subprocess.run([str(EXE), *(str(a) for a in args)], capture_output=True, text=True, timeout=timeout, **kw)
