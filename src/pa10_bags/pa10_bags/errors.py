"""The one exception base of the bag layer."""
from __future__ import annotations


class BagError(ValueError):
    """A bag cannot be written, read or recovered; the message names the bag and the problem."""
