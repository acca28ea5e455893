"""matplotlib is imported when a figure is made, not with the report modules: a command that draws no matplotlib
figure (``camera``, whose preview is Pillow's; ``simulate``) does not pay its import (~0.9 CPU s of a 3 s process)."""
import subprocess
import sys


def test_the_report_modules_load_without_matplotlib_and_a_figure_loads_it(tmp_path):
    code = ("import sys\n"
            "import mitsuba_ir.report.camera, mitsuba_ir.report.figures, mitsuba_ir.report.tables, "
            "mitsuba_ir.report.atmosphere, mitsuba_ir.cli.camera, mitsuba_ir.cli.simulate\n"
            "assert 'matplotlib' not in sys.modules, sorted(m for m in sys.modules if m.startswith('matplotlib'))[:3]\n"
            "from mitsuba_ir.report.figures import save_png, subplots\n"
            "fig, ax = subplots(1, 1, figsize=(2, 2))\n"
            "ax.plot([0, 1], [1, 0])\n"
            f"save_png(fig, {str(tmp_path / 'f.png')!r})\n"
            "assert 'matplotlib.figure' in sys.modules\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr[-2000:]
    assert (tmp_path / "f.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
