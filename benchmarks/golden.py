"""Golden check of a refactoring: the same numbers before and after a code move.

Runs the command-line chain on the default scenario, both bands, seeded (render -> camera -> retrieve, and the
quick SNR study) and stores what it produced; ``--compare`` reruns the chain and compares with a stored run.

Seeded renders are not bit-reproducible from run to run even on one machine: Mitsuba accumulates samples into the
film with atomic adds whose order depends on thread timing (two renders of detec_mwir with the same code: 6 of 65
channels differ, by <= 1.5e-7 relative, float32 rounding).  So the check has two parts:

- the renders: a fresh render against the stored one, every channel within ``RENDER_RTOL`` (a few float32 ulps);
- everything after the render (camera signal and SNR per pixel, the retrieval's summary) is computed from the
  *stored* renders, so it must agree bit for bit, or within ``CHAIN_RTOL`` where summation order changed;
  the study renders its own small scenes and is compared within ``STUDY_RTOL``.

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


RENDER_RTOL = 5e-7  # four float32 ulps: the run-to-run spread of a seeded render
CHAIN_RTOL = 1e-12  # the camera and retrieval from the same render: summation order only
STUDY_RTOL = 1e-6  # the study's own renders carry RENDER_RTOL into its SNRs


def produce(folder: Path, renders: Path | None = None) -> None:
    """Render both shipped scenes (seed 0, defaults) into ``folder``; run the camera (netCDF) and retrieve on the
    renders in ``renders`` (default: these); quick study."""
    folder.mkdir(parents=True, exist_ok=True)
    src = renders or folder
    for band in ("mwir", "lwir"):
        run("render", f"detec_{band}", "-o", str(folder / f"{band}.exr"))
        run("camera", str(src / f"{band}.exr"), "-o", str(folder / f"{band}_camera.nc"), "--format", "nc")
    run("retrieve", str(src / "mwir.exr"), str(src / "lwir.exr"), "-o", str(folder / "retrieve"))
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


def _rtol(key: str) -> float:
    if ".exr:" in key:
        return RENDER_RTOL
    return STUDY_RTOL if key.startswith("study:") else CHAIN_RTOL


def compare(ref: dict, new: dict) -> int:
    bad = same = 0
    worst = {}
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
            same += 1
        elif np.array_equal(np.isnan(a), np.isnan(b)):
            ok = ~np.isnan(a)
            rel = float(np.max(np.abs(a[ok] - b[ok]) / np.maximum(np.abs(a[ok]), 1e-300))) if ok.any() else 0.0
            kind = k.split(":")[0].split(".")[-1] if ".exr:" in k else k.split(":")[0]
            worst[kind] = max(worst.get(kind, 0.0), rel)
            if rel > _rtol(k):
                print(f"DIFF    {k}: max relative difference {rel:.3g} > {_rtol(k):g}")
                bad += 1
        else:
            print(f"NAN     {k}: NaN in different places")
            bad += 1
    for kind, rel in sorted(worst.items()):
        print(f"within tolerance: {kind}: largest relative difference {rel:.3g}")
    print(f"{len(ref)} quantities compared: {same} identical, {bad} beyond tolerance")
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
        produce(Path(tmp), renders=a.compare)
        bad = compare(arrays(a.compare), arrays(Path(tmp)))
        if bad:
            shutil.copytree(tmp, a.compare.with_name(a.compare.name + "_new"), dirs_exist_ok=True)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
