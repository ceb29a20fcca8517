"""Numba cache keys that notice edits of the contact laws.

numba's on-disk cache is keyed on the compiled function's own bytecode and, for a closure, on
the values of its free variables; it does not notice edits of jitted functions it calls from
other modules (numba docs, "Notes on caching"). Kernels that call the contact laws are therefore
built by a factory that freezes :func:`law_source_version` into the closure, so that any edit of
the law modules gives a new cache entry instead of a stale kernel.
"""

from __future__ import annotations

import hashlib
import importlib.util
import pkgutil
from functools import cache

#: modules whose jitted functions are inlined into the DEM and path kernels: every module of
#: :mod:`micro.contact` (found without importing it), so a new contact law is hashed as soon as
#: its module exists
LAW_MODULES = tuple(sorted(
    f"micro.contact.{module.name}" for module in pkgutil.iter_modules(
        importlib.util.find_spec("micro.contact").submodule_search_locations)))


@cache
def law_source_version(modules: tuple[str, ...] = LAW_MODULES) -> int:
    """A 60-bit integer hash of the source files of ``modules`` (stable across processes)."""
    digest = hashlib.sha256()
    for name in modules:
        spec = importlib.util.find_spec(name)
        with open(spec.origin, "rb") as handle:
            digest.update(handle.read())
    return int(digest.hexdigest()[:15], 16)
