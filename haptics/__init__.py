"""haptics package (see README)."""
