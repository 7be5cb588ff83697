"""A package's names loaded at first use (PEP 562), for the packages of the lab whose modules pull
in compiled code (numba kernels, Pinocchio): `pa10 experiment` validates its configuration with
their name lists, and the graph's light nodes import a module or two of them, so importing the
package must not load the rest.

    __getattr__ = lazy_exports(__name__, {"PA10Model": "model", "JOINT_NAMES": "parameters"})

A name of the table is imported from its module on first access and then kept in the package's
namespace; any other name is an AttributeError, as without the hook. Type checkers read the
package's ``if TYPE_CHECKING:`` imports of the same names.
"""
from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping
from typing import Any


def lazy_exports(package: str, table: Mapping[str, str]) -> Callable[[str], Any]:
    """The module ``__getattr__`` of ``package`` for ``table`` (name -> submodule, relative)."""

    def __getattr__(name: str) -> Any:
        if name not in table:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f"{package}.{table[name]}"), name)
        setattr(sys.modules[package], name, value)
        return value

    return __getattr__
