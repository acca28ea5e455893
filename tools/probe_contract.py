"""Run the cases of the commands' contract as a new user would, and print one row per case: the command, its exit
status, its stderr's last line, whether it behaved as the contract says (exit 2 + one line + nothing written, or
what the case states).  ``python tools/probe_contract.py [WORK_DIR]`` (about 3 CPU minutes: two small renders, then
mostly refusals).  The regression tests are ``tests/cli/test_contract.py``; this is the measurement behind the notes.
"""
from __future__ import annotations

import hashlib
import json
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

EXE = Path(sys.executable).parent / "mitsuba-ir"


def run(argv, cwd, timeout=600):
    return subprocess.run([str(EXE), *map(str, argv)], capture_output=True, text=True, timeout=timeout, cwd=cwd)


def snapshot(root: Path) -> dict:
    return {p: (hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else "dir") for p in root.rglob("*")}


def main(argv) -> int:
    work = Path(argv[1]) if len(argv) > 1 else Path(tempfile.mkdtemp(prefix="mir-probe-"))
    work.mkdir(parents=True, exist_ok=True)
    r = work / "renders"
    r.mkdir(exist_ok=True)
    for band in ("mwir", "lwir"):
        if not (r / f"{band}.exr").exists():
            p = run(["-q", "render", f"detec_{band}", "-o", r / f"{band}.exr", "-D", "film_size=256", "--spp", "1",
                     "--bins", "2"], work)
            assert p.returncode == 0, p.stderr
    sh = Path(__file__).resolve().parents[1] / "mitsuba_ir" / "scene" / "shipped"
    (work / "seq.yaml").write_text("frames: 2\ndwell_s: 0.2\nbands: [mwir]\nestimate_every: 0\nspp: 1\nbins: 1\n")
    (work / "sweep.yaml").write_text("grid:\n  target_distance_m: [15794]\nbands: [mwir]\nrender: {spp: 1, bins: 1}\n")
    rows = []

    def refused(name, args, needle=""):
        before = snapshot(work)
        p = run(args, work)
        lines = p.stderr.strip().splitlines()
        ok = (p.returncode == 2 and len(lines) == 1 and "Traceback" not in p.stderr and needle.lower() in
              p.stderr.lower() and snapshot(work) == before)
        rows.append((name, " ".join(map(str, args)), p.returncode, lines[-1] if lines else "", ok))

    m, l_ = r / "mwir.exr", r / "lwir.exr"
    refused("heat: spacing averages the spot away", ["heat", "-o", "T.nc", "--spacing-m", "10"], "resolve")
    refused("heat: 5e6 steps", ["heat", "-o", "T.nc", "--dt-s", "1e-6"], "time steps")
    refused("heat: --length-m inf", ["heat", "-o", "T.nc", "--length-m", "inf"], "--length-m")
    shutil.copy(work / "sweep.yaml", work / "spec.nc")
    refused("sweep: output = spec", ["sweep", "spec.nc", "-o", "spec.nc"], "also an input")
    (work / "r").mkdir(exist_ok=True)
    shutil.copy(m, work / "r" / "maps.exr")
    shutil.copy(l_, work / "r" / "summary.json")
    refused("retrieve: inputs inside -o", ["retrieve", "r/maps.exr", "r/summary.json", "--method", "thesis", "-o", "r"],
            "also an input")
    (work / "seq").mkdir(exist_ok=True)
    shutil.copy(work / "seq.yaml", work / "seq" / "sequence.nc")
    refused("sequence: spec inside -o", ["sequence", "seq/sequence.nc", "-o", "seq"], "also an input")
    refused("simulate: --save-render = side output", ["simulate", "detec_mwir", "-o", "o.exr", "--save-render",
                                                      "o_irradiance.exr"], "one file")
    refused("retrieve: --scenes swapped", ["retrieve", m, l_, "--scenes", sh / "detec_lwir.xml", sh / "detec_mwir.xml"],
            "LWIR scene")
    refused("retrieve: thesis at 10 s (saturated peak)", ["retrieve", m, l_, "--method", "thesis", "--integration-time",
                                                         "10", "-o", "t10"], "full well")
    (work / "notxml.xml").write_text("not xml")
    refused("retrieve: --scenes not XML", ["retrieve", m, l_, "--scenes", "notxml.xml", "notxml.xml"], "notxml.xml")
    for k, v in (("target_distance_m", "[-1000]"), ("aperture_m", "[0]")):
        (work / f"bad_{k}.yaml").write_text(f"grid:\n  {k}: {v}\n")
        refused(f"sweep: {k} {v}", ["sweep", f"bad_{k}.yaml", "-o", "bad.nc"], k)
    (work / "nan.yaml").write_text("grid:\n  aperture_m: [0.6]\nbase: {r0_m: .nan}\n")
    refused("sweep: base r0_m NaN", ["sweep", "nan.yaml", "-o", "bad.nc"], "r0_m")
    (work / "dup.yaml").write_text("grid:\n  aperture_m: [0.6]\nbands: [mwir, mwir]\n")
    refused("sweep: bands [mwir, mwir]", ["sweep", "dup.yaml", "-o", "bad.nc"], "repeats")
    big = ",".join(str(0.1 + i * 1e-4) for i in range(1000))
    (work / "big.yaml").write_text(f"grid:\n  aperture_m: [{big}]\n  r0_m: [{big}]\n")
    t0 = time.perf_counter()
    refused("sweep: 1e6 tasks", ["sweep", "big.yaml", "-o", "bad.nc"], "more than")
    rows[-1] = (*rows[-1][:4], rows[-1][4] and time.perf_counter() - t0 < 30)
    refused("sweep: dead scheduler", ["sweep", "sweep.yaml", "-o", "s.nc", "--scheduler", "tcp://127.0.0.1:9"],
            "scheduler")
    for key, val in (("spp", "0"), ("bins", "0"), ("n_sub", "0"), ("seed", "lucky"), ("frames", "2.5"),
                     ("frames", "many"), ("bands", "[mwir, mwir]")):
        (work / f"seq_{key}.yaml").write_text(f"{key}: {val}\n")
        refused(f"sequence: {key}: {val}", ["sequence", f"seq_{key}.yaml", "-o", "sq"], key)
    for cmd in (["render", "detec_mwir", "-o", "/proc/x.exr"], ["camera", m, "-o", "/proc/x.exr"],
                ["simulate", "detec_mwir", "-o", "/proc/x.exr"], ["study", "-o", "/proc/s"],
                ["retrieve", m, l_, "-o", "/proc/r"], ["scenes", "--copy-to", "/proc/s"],
                ["examples", "--copy-to", "/proc/e"], ["sweep", "sweep.yaml", "-o", "/proc/s.nc"],
                ["atmosphere", "-o", "/proc/a.nc"], ["bench", "-o", "/proc/b"], ["heat", "-o", "/proc/T.nc"],
                ["sequence", "-o", "/proc/q"], ["demo", "--out-dir", "/proc/d"]):
        refused(f"{cmd[0]}: output under /proc", cmd, "/proc")
    (work / "afile").write_text("x")
    refused("atmosphere: --scene-dir a file", ["atmosphere", "-o", "a.nc", "--scene-dir", "afile"], "not a folder")

    # SIGTERM mid-work: exit 143, one line, nothing left
    for name, args, text in (("render", ["render", "detec_mwir", "-o", "st/r.exr", "--bins", "4"], "progress:"),
                             ("sequence", ["sequence", "seq.yaml", "-o", "st/seq"], "progress: render")):
        before = snapshot(work)
        proc = subprocess.Popen([str(EXE), *map(str, args)], stderr=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                text=True, cwd=work)
        err = []
        for line in proc.stderr:
            err.append(line)
            if text in line:
                proc.send_signal(signal.SIGTERM)
                break
        err += proc.stderr.readlines()
        proc.wait()
        ok = proc.returncode == 143 and err[-1].strip() == "mitsuba-ir: terminated (SIGTERM)" and snapshot(work) == before
        rows.append((f"{name}: SIGTERM mid-work", " ".join(args), proc.returncode, err[-1].strip(), ok))

    # heat --no-losses keeps the laser on; the solidus flag
    p = run(["-q", "heat", "-o", "nl.nc", "--dwell-s", "0.5", "--no-losses"], work)
    q = run(["-q", "heat", "-o", "wl.nc", "--dwell-s", "0.5"], work)
    import xarray as xr

    with xr.open_dataset(work / "nl.nc") as a, xr.open_dataset(work / "wl.nc") as b:
        tn, tl = float(a["peak_temperature_k"][-1]), float(b["peak_temperature_k"][-1])
    rows.append(("heat: --no-losses", "heat --dwell-s 0.5 [--no-losses]", p.returncode,
                 f"peak {tn:.1f} K without losses, {tl:.1f} K with", p.returncode == q.returncode == 0 and tn >= tl > 340))
    p = run(["heat", "-o", "hot.nc", "--power-w", "3e5"], work)
    with xr.open_dataset(work / "hot.nc") as a:
        flag = int(a["above_solidus"].max())
    rows.append(("heat: 3e5 W above the solidus", "heat --power-w 3e5", p.returncode,
                 [x for x in p.stderr.splitlines() if "solidus" in x][0][:100], p.returncode == 0 and flag == 1))
    p = run(["retrieve", m, l_, "--method", "thesis", "--integration-time", "1e-12", "-o", "t12"], work)
    s = json.loads((work / "t12" / "summary.json").read_text())
    rows.append(("retrieve: thesis at 1e-12 s", "retrieve --method thesis --integration-time 1e-12", p.returncode,
                 f"peak_at_search_bound {s['peak_at_search_bound']}", p.returncode == 0 and s["peak_at_search_bound"]))

    print("| case | exit | last line | as the contract says |\n|---|---|---|---|")
    for name, _cmd, rc, line, ok in rows:
        print(f"| {name} | {rc} | {line[:110].replace('|', '/')} | {'yes' if ok else '**no**'} |")
    bad = sum(not r[4] for r in rows)
    print(f"\n{len(rows) - bad} of {len(rows)} cases as the contract says (work folder {work})")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv))
