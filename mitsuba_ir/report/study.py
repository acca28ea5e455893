"""The SNR study as a command produces it: :func:`mitsuba_ir.analysis.study.evaluate_study` (tables, ledger), then
the figures, ``report.html`` and ``summary.json``."""
from __future__ import annotations

import time
from pathlib import Path

from mitsuba_ir.analysis.study import evaluate_study
from mitsuba_ir.config.scenario import DEFAULT, Scenario
from mitsuba_ir.io.files import write_json
from mitsuba_ir.io.provenance import provenance
from mitsuba_ir.report import html as rep


def run_study(out_dir, thesis: bool = False, sc: Scenario = DEFAULT, spp=None, bins: int = 16, film_size=None,
              progress=None, figures: bool = True, report: bool = True, quick: bool = False) -> dict:
    # size: the study's options, passed through from the command line
    """Run the study and write its outputs into ``out_dir``; returns the summary dict (also ``summary.json``)."""
    run = evaluate_study(out_dir, thesis, sc, spp, bins, film_size, progress)
    out, files, summary = Path(out_dir), run.files, run.summary
    summary["provenance"] = provenance(mode=summary["mode"], quick=quick, spp=run.study.spp, bins=run.study.bins,
                                       film_size=run.study.film_size or "the scenes' (4 x the FPA)",
                                       atmosphere="maritime23 (LOWTRAN7, shipped tables)")
    if figures or report:
        figs = rep.figures(run.study, run.results, run.main, out)
        files += list(figs.values())
        if report:
            files.append(rep.write_html(out / "report.html", run.study, run.results, run.main, run.ledger, figs,
                                        run.diagnostic, summary["provenance"]))
    summary["seconds"]["total"] = time.perf_counter() - run.t0
    summary["files"] = [str(Path(f).name) for f in files]
    write_json(out / "summary.json", summary, default=str)
    return summary
