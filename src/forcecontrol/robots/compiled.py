"""Compiled state kernels for the closed-form models (numba, an optional extra).

The planar arm's and the linear axis's states (:mod:`.planar`, :mod:`.linear_axis`) are
closed forms evaluated in Python floats; these kernels are the same formulas, in the same
order of operations, compiled to machine code by numba (``cache=True``: compiled once per
machine, then loaded from the cache). The values equal the Python path's to round-off
(the tests hold them to 1e-12).

numba is the optional extra ``forcecontrol[fast]`` rather than a dependency: it pins numpy
below its next release and follows new CPython versions months late, it is large
(llvmlite), and a cold cache costs seconds of compilation on the first state; the Python
path is complete without it. When numba is installed the closed-form models use these
kernels by default (``compiled=None``); ``compiled=False`` keeps the Python path and
``compiled=True`` demands the kernels.
"""

from __future__ import annotations

import importlib
import importlib.util
from types import MappingProxyType, ModuleType
from typing import Any, ClassVar, Mapping

import numpy as np

from ..errors import ConfigError
from .state import TermFunction

#: whether numba can be imported (checked without importing it)
AVAILABLE = importlib.util.find_spec("numba") is not None
#: the terms of a compiled state (:meth:`RobotState.own`): none, every one is given
NO_TERMS: Mapping[str, TermFunction] = MappingProxyType({})


def use_compiled(requested: bool | None, field: str = "compiled") -> bool:
    """Whether a model uses the compiled kernels: ``requested`` True, False, or None (use
    them when numba is installed); True without numba is a ConfigError naming the extra."""
    if requested is None:
        return AVAILABLE
    if not isinstance(requested, (bool, np.bool_)):
        raise ConfigError(f"{field}: expected True, False or None, got {requested!r}")
    if requested and not AVAILABLE:
        raise ConfigError(f"{field}: True needs numba, which is not installed: "
                          "pip install 'forcecontrol[fast]' (or set it to False)")
    return bool(requested)


def kernels() -> ModuleType:
    """The module of compiled kernels (:mod:`._kernels`), imported on first use: importing
    numba costs a fraction of a second that no one without a closed-form model should pay."""
    return importlib.import_module("._kernels", __package__)


class _KernelLookup:
    """The class attribute behind :attr:`KernelByName._kernel`: read only where the instance
    holds no kernel of its own (after unpickling or copying), it looks the kernel up by
    name and keeps it on the instance, whose own attribute every later read finds first."""

    def __get__(self, obj: Any, owner: type | None = None) -> Any:
        if obj is None:
            return self
        if not obj.__dict__.get("_compiled", False):
            raise AttributeError(f"{type(obj).__name__!r} object has no attribute '_kernel' (not compiled)")
        kernel = obj.__dict__["_kernel"] = getattr(kernels(), obj._KERNEL_NAME)
        return kernel


class KernelByName:
    """A model that keeps a compiled kernel of :mod:`._kernels` as ``self._kernel`` (when
    ``self._compiled``), held by its name across pickling and copying.

    numba pickles a dispatcher by its Python source, and the process that unpickles it
    compiles it afresh, past the cache: a run of ``forcecontrol reproduce`` sent back from
    its worker cost the parent about 2 s of CPU for the planar demo's robot. So the pickled
    state leaves the kernel out, and the first read of ``_kernel`` after unpickling looks it
    up again (the cached compilation, in a process that uses it; numba is imported then, so
    a copy unpickled where numba is missing fails at its first state, with the ImportError);
    a process that only reads the model's data never imports numba. The lookup is a class
    attribute that the instance's own ``_kernel`` shadows: the state's hot path reads the
    instance's attribute as before, and no other attribute read pays for it."""

    #: the kernel's name in :mod:`._kernels`
    _KERNEL_NAME: ClassVar[str]
    _kernel = _KernelLookup()

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state.pop("_kernel", None)
        return state


__all__ = ["AVAILABLE", "NO_TERMS", "use_compiled", "kernels", "KernelByName"]
