"""The one exception base of pa10_graph."""
from __future__ import annotations


class GraphError(ValueError):
    """A message or value that breaks the graph contract (bad layout, non-finite, bad stamp)."""


class SchemaError(GraphError):
    """A parameter schema or a parameter value that it refuses; ``key`` names the parameter
    ('' when the error is about the schema file as a whole)."""

    def __init__(self, key: str, message: str) -> None:
        self.key = key
        super().__init__(f"{key}: {message}" if key else message)
