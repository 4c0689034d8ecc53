"""Readers and writers around the engine: case files, tables, figures, progress, and the
recorders :mod:`.mcap` and :mod:`.rerun`."""
