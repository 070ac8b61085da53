"""Studies (issue 15): trials of sessions under conditions, their metrics, statistics and report."""
