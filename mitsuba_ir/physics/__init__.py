"""Physics layer (lowest): radiometry, closed forms, atmosphere tables, Sandford-Robertson formulas, spectral bins,
the hot-spot law.  NumPy/SciPy only: no Mitsuba, no Dr.Jit; imports nothing of the package above it.  SI units."""
