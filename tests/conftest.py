import os

import pytest

import mitsuba_ir


@pytest.fixture(scope="session")
def mi_spectral():
    """Mitsuba in the llvm_ad_spectral variant with the project's plugins registered (the unit and cli tiers import
    no Mitsuba otherwise: the tiers that need it register it in their conftest.py)."""
    mitsuba_ir.register()  # libLLVM + plugin registration before mitsuba is used
    import mitsuba as mi

    mi.set_variant("llvm_ad_spectral")
    return mi


@pytest.fixture(scope="session")
def small_mwir_render(tmp_path_factory, mi_spectral):
    """The shipped MWIR scene rendered once per test process, small and cheap: 256^2 film, 1 spp, 2 bins, seed 0,
    written to ``small_mwir.exr`` (``.path``).  Shared by the tests that need any real render (treat it as
    read-only)."""
    from mitsuba_ir.render.core import render_scene
    from mitsuba_ir.scene.shipped import resolve

    out = tmp_path_factory.mktemp("small_render") / "small_mwir.exr"
    return render_scene(resolve("detec_mwir"), out, {"film_size": 256}, spp=1, bins=2)


def pytest_report_header(config):
    return f"DRJIT_LIBLLVM_PATH={os.environ.get('DRJIT_LIBLLVM_PATH')}"


# --- render-heavy tests in child processes ------------------------------------------------------
# A test marked ``@pytest.mark.isolated`` runs in its own ``python -m pytest <nodeid>`` child: a
# crash of Dr.Jit's JIT code (a SIGSEGV kills the whole interpreter) fails that one test by name,
# with the child's stderr, and the run goes on to its summary line.  The child sees
# MITSUBA_IR_TEST_CHILD=1 and runs the test normally.
_CHILD_ENV = "MITSUBA_IR_TEST_CHILD"


def pytest_configure(config):
    config.addinivalue_line("markers", "isolated: run this test in a child process (a crash fails it alone)")


# --- a time budget for a test tier (make test-fast) --------------------------------------------------------------
def pytest_addoption(parser):
    parser.addoption("--budget-s", type=float, default=None,
                     help="fail the run (exit 1) if it takes longer than this many seconds of wall time")


def pytest_sessionstart(session):
    import time

    session.config._mir_t0 = time.perf_counter()


@pytest.hookimpl(trylast=True)
def pytest_sessionfinish(session, exitstatus):
    import time

    budget = session.config.getoption("--budget-s")
    if budget is None or not hasattr(session.config, "_mir_t0"):
        return
    took = time.perf_counter() - session.config._mir_t0
    rep = session.config.pluginmanager.get_plugin("terminalreporter")
    if took > budget:
        if rep is not None:
            rep.write_line(f"test budget exceeded: {took:.1f} s > --budget-s {budget:g} s (mark the slowest tests "
                           "`slow`: pytest --durations=20 lists them)", red=True)
        session.exitstatus = 1
    elif rep is not None:
        rep.write_line(f"within the test budget: {took:.1f} s <= {budget:g} s")


def _child_report(item, proc, duration):
    import signal

    from _pytest.reports import TestReport

    out = (proc.stdout or "") + (proc.stderr or "")
    tail = "\n".join(out.strip().splitlines()[-60:])
    location = item.location
    if proc.returncode == 0 and " skipped" in out and " passed" not in out:
        reason = next((ln for ln in out.splitlines() if ln.startswith("SKIPPED")), "skipped in the child")
        outcome, longrepr = "skipped", (str(item.path), location[1] or 0, reason)
    elif proc.returncode == 0:
        outcome, longrepr = "passed", None
    elif proc.returncode < 0:
        name = signal.Signals(-proc.returncode).name
        outcome, longrepr = "failed", f"the test's child process died with {name}\n--- child output ---\n{tail}"
    else:
        outcome, longrepr = "failed", f"child process exit {proc.returncode}\n--- child output ---\n{tail}"
    return TestReport(item.nodeid, location, {k: 1 for k in item.keywords}, outcome, longrepr, "call",
                      duration=duration)


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_protocol(item, nextitem):
    if os.environ.get(_CHILD_ENV) or item.get_closest_marker("isolated") is None:
        return None
    import subprocess
    import sys
    import time

    item.ihook.pytest_runtest_logstart(nodeid=item.nodeid, location=item.location)
    env = dict(os.environ, **{_CHILD_ENV: "1"})
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-s", "-rs", "-p", "no:cacheprovider", "--no-header",
                           "-W", "ignore::pytest.PytestUnknownMarkWarning", item.nodeid],
                          cwd=str(item.config.rootpath), env=env, capture_output=True, text=True)
    rep = _child_report(item, proc, time.perf_counter() - t0)
    item.ihook.pytest_runtest_logreport(report=rep)
    # tear down what the next item does not need, as pytest's own protocol does after an item (else the next
    # item of another module finds this module's fixtures still set up: "previous item was not torn down")
    item.session._setupstate.teardown_exact(nextitem)
    item.ihook.pytest_runtest_logfinish(nodeid=item.nodeid, location=item.location)
    return True
