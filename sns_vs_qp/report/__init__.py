"""Report layer: the HTML report, built from a run folder only."""
