"""A CF-1.10 check of an xarray Dataset, with cf_xarray and its UDUNITS-flavoured pint registry: what the
conventions require of our results (global attributes, parseable units, coordinate variables, long names)."""
import numpy as np


def cf_problems(ds, history: bool = True) -> list[str]:
    """Everything in ``ds`` that breaks the CF conventions as we use them; ``[]`` when it is clean."""
    import cf_xarray  # noqa: F401  (registers the .cf accessor)
    from cf_xarray.units import units as ureg

    out = []
    need = ["Conventions", "title"] + (["history", "source", "institution"] if history else [])
    out += [f"global attribute {k!r} missing" for k in need if not str(ds.attrs.get(k, "")).strip()]
    if not str(ds.attrs.get("Conventions", "")).startswith("CF-1."):
        out.append(f"Conventions is {ds.attrs.get('Conventions')!r}, not CF-1.x")
    for name, var in ds.variables.items():
        if var.dtype.kind not in "fiub":
            continue  # strings (task errors) carry no units
        u = var.attrs.get("units")
        if u is None:
            out.append(f"{name}: no units")
        else:
            try:
                ureg.Unit(u)
            except Exception as exc:  # pint raises several types for unknown or malformed units
                out.append(f"{name}: units {u!r} do not parse as UDUNITS ({type(exc).__name__})")
        if not str(var.attrs.get("long_name", var.attrs.get("standard_name", ""))).strip():
            out.append(f"{name}: no long_name or standard_name")
    for dim in ds.dims:
        if dim not in ds.coords:
            out.append(f"dimension {dim!r} has no coordinate variable")
        elif ds[dim].ndim != 1 or (ds[dim].dtype.kind in "fiu" and not np.all(np.diff(ds[dim].values) != 0)):
            out.append(f"coordinate {dim!r} is not one-dimensional and strictly monotonic")
    for axis, names in ds.cf.axes.items():  # axis attributes that cf_xarray reads are unique per axis
        if len(names) > 1:
            out.append(f"axis {axis} claimed by {names}")
    return out
