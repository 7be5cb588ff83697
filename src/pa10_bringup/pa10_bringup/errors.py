"""The one exception base of pa10_bringup and its cases."""
from __future__ import annotations


class BringupError(ValueError):
    """The graph cannot be brought up or talked to; the message names the node or file and why."""
