"""Progress for logs: when stderr is not a terminal, one line per stage and a heartbeat with elapsed time and ETA."""
import io
import re

from mitsuba_ir.cli.app import LogProgress


class Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def _lines(buf):
    return buf.getvalue().strip().splitlines()


def test_a_line_per_stage_and_every_ten_percent_with_an_eta():
    buf, clock = io.StringIO(), Clock()
    p = LogProgress(buf, heartbeat_s=1e9, clock=clock)
    task = p.add_task("render x.xml", total=20)
    for k in range(20):
        clock.t += 2.0
        p.update(task, advance=1, description=f"x.xml: emission bin {k + 1}/20" if k < 10 else "x.xml: specular")
    lines = _lines(buf)
    assert all(ln.startswith("mitsuba-ir: progress: ") for ln in lines)
    pct = [int(m.group(1)) for ln in lines if (m := re.search(r"\((\d+) %", ln))]
    assert pct == sorted(pct) and pct[-1] == 100
    # stages: the first emission bin (counters are not new stages; nothing before the first step), the specular pass
    assert "render x.xml" not in buf.getvalue()
    assert sum("emission bin 1/20" in ln for ln in lines) == 1 and not any("bin 2/20 (" in ln for ln in lines[:2])
    assert any("specular (55 %" in ln for ln in lines)
    # heartbeats every 10 % and at the end: at most 12 lines for 20 steps; the ETA at 20 %: 8 s elapsed, 32 s to go
    assert len(lines) <= 12 and "(100 %, 40 s elapsed)" in lines[-1]
    assert "(20 %, 8 s elapsed, ETA 32 s)" in next(ln for ln in lines if "(20 %" in ln)


def test_a_heartbeat_without_a_total_every_interval():
    buf, clock = io.StringIO(), Clock()
    p = LogProgress(buf, heartbeat_s=30.0, clock=clock)
    task = p.add_task("retrieve (inverse)", total=None)
    for n in range(1, 11):
        clock.t += 10.0
        p.update(task, completed=n, description=f"retrieve (inverse): iteration {n}")
    lines = _lines(buf)
    assert len(lines) == 1 + 3  # the stage at the first step, then one every 30 s (at 40, 70, 100 s)
    assert "ETA" not in buf.getvalue() and "%" not in buf.getvalue()
    assert lines[-1].endswith("(100 s elapsed)")
