"""sims package (see README)."""
