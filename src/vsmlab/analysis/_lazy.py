"""Facades whose names are imported on first use (PEP 562): :mod:`vsmlab.analysis` and its certified package.

The certified search and stiffness control import the compiled kernels (Numba, about a second to load); the
exact path, the kinematics, the cost model and the registry of quantities do not, and a command that needs
only those should not pay for them.
"""

from __future__ import annotations

from importlib import import_module

__all__ = ["lazy_exports"]


def lazy_exports(package: str, names_by_module: dict, namespace: dict):
    """The module ``__getattr__`` and ``__dir__`` of a package that imports its names on first use.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    names_by_module : dict of str to tuple of str
        Each submodule (relative to ``package``, e.g. ``"_range"``) with the names it defines.
    namespace : dict
        The package's ``globals()``: a name, once imported, is kept there (later look-ups are plain).

    Returns
    -------
    __getattr__, __dir__ : callable
    """
    module_of = {name: module for module, names in names_by_module.items() for name in names}

    def __getattr__(name):
        module = module_of.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(import_module(f"{package}.{module}"), name)
        namespace[name] = value
        return value

    def __dir__():
        return sorted(set(namespace) | set(module_of))

    return __getattr__, __dir__
