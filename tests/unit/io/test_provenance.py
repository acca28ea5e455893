"""Provenance of outputs: what made them, when, where, with which command (io.provenance)."""
import datetime as dt

from mitsuba_ir.io import provenance as P


def test_provenance_names_the_software_the_command_and_a_utc_time():
    P.set_command(["mitsuba-ir", "render", "detec_mwir", "-o", "x.exr"])
    try:
        p = P.provenance(spp=16, quick=False)
    finally:
        P._COMMAND = None
    assert p["command"] == "mitsuba-ir render detec_mwir -o x.exr"
    assert p["software"].startswith("mitsuba-ir ") and p["mitsuba"].startswith("3.") and p["drjit"].startswith("1.")
    t = dt.datetime.fromisoformat(p["created_utc"])
    assert t.utcoffset() == dt.timedelta(0) and abs((dt.datetime.now(dt.timezone.utc) - t).total_seconds()) < 60
    assert p["spp"] == "16" and p["quick"] == "False" and "logical CPUs" in p["host_cpu"]
    assert all(isinstance(v, str) for v in p.values())


def test_cf_attributes_follow_the_conventions():
    a = P.cf_attributes("a title")
    assert a["Conventions"] == "CF-1.10" and a["title"] == "a title"
    for k in ("institution", "source", "history"):
        assert a[k]
    assert a["history"].startswith(a["provenance_created_utc"] + ": ")  # CF: the time, then what was run
