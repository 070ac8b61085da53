"""scaling package (see README)."""
