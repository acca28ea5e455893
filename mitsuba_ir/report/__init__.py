"""Report layer: the study's HTML report.  Imports analysis and below."""
