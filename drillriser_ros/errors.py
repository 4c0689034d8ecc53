"""Errors every layer may raise: one home below the CLI, the commands and the ROS glue."""

from __future__ import annotations


class UserError(Exception):
    """An error caused by the user's input: reported as one line, exit code 2."""
