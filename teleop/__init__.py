"""Teleoperation: mapping, constrained slave controller, sessions, traces and the CLI."""
