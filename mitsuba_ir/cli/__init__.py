"""Command line (``mitsuba-ir``): parsing and printing; the work is done by the layers below."""
