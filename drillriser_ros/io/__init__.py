"""Readers and writers around the engine: case files, tables, figures, MCAP, Rerun."""
