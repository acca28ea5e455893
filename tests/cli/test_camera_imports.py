"""What ``mitsuba-ir camera`` loads: a command that reads a render and runs the camera model loads neither the
renderer (mitsuba_ir.render, Mitsuba, Dr.Jit) nor the SciPy modules only other commands use (scipy.optimize,
scipy.ndimage) nor matplotlib: each was imported at every camera start (~0.1 s, 55 ms, 87 ms and 0.9 s of a
1.4-3 CPU s process; docs/benchmarks.md)."""
import subprocess
import sys


def test_camera_command_loads_no_renderer_and_no_unused_scipy(tmp_path, small_mwir_render):
    src = small_mwir_render.path
    code = ("import sys\n"
            "import mitsuba_ir_launch as m\n"
            f"sys.argv = ['mitsuba-ir', '-q', 'camera', {str(src)!r}, '-o', "
            f"{str(tmp_path / 'c.exr')!r}, '--no-png']\n"
            "try:\n"
            "    m.main()\n"
            "except SystemExit as e:\n"
            "    assert not e.code, e.code\n"
            "bad = ('mitsuba_ir.render', 'mitsuba', 'drjit', 'scipy.optimize', 'scipy.ndimage', 'matplotlib')\n"
            "got = sorted(n for n in sys.modules if n.split('.')[0] in bad or any(n == b or n.startswith(b + '.') "
            "for b in bad))\n"
            "print(got)\n"
            "assert 'mitsuba_ir.camera.pipeline' in sys.modules\n"
            "assert not got, got\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout[-1500:] + p.stderr[-1500:]
    assert (tmp_path / "c.exr").is_file()
