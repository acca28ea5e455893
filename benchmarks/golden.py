"""Golden check of a refactoring: the same numbers before and after a code move.

Runs the command-line chain on the default scenario, both bands, seeded (render -> camera -> retrieve, and the
quick SNR study) and stores what it produced; ``--compare`` reruns the chain and compares with a stored run:
the spectral EXR pixels, the camera's per-pixel signal [e-] and SNR, the retrieval's summary and the study's
tables. Equal bit for bit is reported as such; anything else prints the largest relative difference.

    python benchmarks/golden.py --write /tmp/golden_before      # on the old code
    python benchmarks/golden.py --compare /tmp/golden_before    # on the new code (exit 1 on any difference)

Uses only the ``mitsuba-ir`` command line, so it runs unchanged across a move of the Python modules.
"""
from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

EXE = str(Path(sys.executable).with_name("mitsuba-ir"))


def run(*args: str) -> None:
    subprocess.run([EXE, "-q", *args], check=True, stdout=subprocess.DEVNULL)


def produce(folder: Path) -> None:
    """Render both shipped scenes (seed 0, defaults), run the camera (netCDF), retrieve, quick study."""
    folder.mkdir(parents=True, exist_ok=True)
    for band in ("mwir", "lwir"):
        run("render", f"detec_{band}", "-o", str(folder / f"{band}.exr"))
        run("camera", str(folder / f"{band}.exr"), "-o", str(folder / f"{band}_camera.nc"), "--format", "nc")
    run("retrieve", str(folder / "mwir.exr"), str(folder / "lwir.exr"), "-o", str(folder / "retrieve"))
    run("study", "--quick", "-o", str(folder / "study"))


def arrays(folder: Path) -> dict:
    """name -> array of everything compared."""
    import OpenEXR
    import xarray as xr

    out = {}
    for band in ("mwir", "lwir"):
        with OpenEXR.File(str(folder / f"{band}.exr")) as f:
            for name, ch in sorted(f.channels().items()):
                out[f"{band}.exr:{name}"] = np.asarray(ch.pixels)
        with xr.open_dataset(folder / f"{band}_camera.nc", engine="h5netcdf") as ds:
            for name in ("signal_e", "snr"):
                out[f"{band}_camera:{name}"] = ds[name].values
    summary = json.loads((folder / "retrieve" / "summary.json").read_text())
    for k, v in _flat(summary).items():
        out[f"retrieve:{k}"] = np.asarray(v, float)
    for csv in sorted((folder / "study").glob("*.csv")):
        out[f"study:{csv.name}"] = np.genfromtxt(csv, delimiter=",", skip_header=1)
    return out


def _flat(d, prefix=""):
    flat = {}
    for k, v in d.items():
        if isinstance(v, dict):
            flat.update(_flat(v, f"{prefix}{k}."))
        elif isinstance(v, (int, float)) and not isinstance(v, bool) and "second" not in f"{prefix}{k}":
            flat[f"{prefix}{k}"] = v  # (wall times excluded: they differ run to run)
    return flat


def compare(ref: dict, new: dict) -> int:
    bad = 0
    for k in sorted(set(ref) | set(new)):
        if k not in ref or k not in new:
            print(f"MISSING {k} (in {'new' if k in new else 'reference'} only)")
            bad += 1
            continue
        a, b = ref[k], new[k]
        if a.shape != b.shape:
            print(f"SHAPE   {k}: {a.shape} vs {b.shape}")
            bad += 1
        elif np.array_equal(a, b, equal_nan=True):
            continue
        else:
            rel = np.nanmax(np.abs(a - b) / np.maximum(np.abs(a), 1e-300))
            print(f"DIFF    {k}: max relative difference {rel:.3g}")
            bad += 1
    print(f"{len(ref)} quantities compared, {bad} differ")
    return bad


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--write", type=Path, help="folder to store this run in")
    g.add_argument("--compare", type=Path, help="folder of a stored run to compare this run with")
    a = ap.parse_args()
    if a.write:
        produce(a.write)
        print(f"stored {len(arrays(a.write))} quantities in {a.write}")
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        produce(Path(tmp))
        bad = compare(arrays(a.compare), arrays(Path(tmp)))
        if bad:
            shutil.copytree(tmp, a.compare.with_name(a.compare.name + "_new"), dirs_exist_ok=True)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
