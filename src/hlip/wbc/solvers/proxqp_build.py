"""Which ProxQP build the CLF-QP runs on: the portable one, so that runs repeat bit for bit.

The ``proxsuite`` wheel ships three builds of the same solver (``proxsuite_pywrap``, ``..._avx2``,
``..._avx512``) and its package ``__init__`` loads the widest one the CPU supports. In the SIMD
builds the dense LDLT factor (``proxsuite::linalg::dense::Ldlt::ld_storage``) is allocated with
``min_align = min(alignof(max_align_t), vector bytes) = 16`` bytes (include/proxsuite/linalg/dense/
ldlt.hpp), less than the 32 / 64 bytes of an AVX2 / AVX-512 register, and Eigen's vectorised loops
over its columns peel a different number of leading scalars depending on the heap address modulo
32 / 64. The same QP, solved by two fresh ``dense.QP`` objects, gives results that differ in the
last bits (two distinct solutions out of twelve objects, measured); which one a run gets depends on
the process's heap layout, so Cassie runs differed between processes from the first tick (issue 15).
The portable build has 16-byte vectors, which every heap block satisfies, and gives one result.

:func:`import_portable_proxsuite` imports ``proxsuite`` with that build. It must run before anything
else imports ``proxsuite`` (:mod:`hlip.wbc.solvers.proxqp` does it at import); if a SIMD build is already
loaded, a second build cannot be added to the process and it warns instead.
"""

from __future__ import annotations

import importlib
import sys
import types
import warnings

__all__ = ["PORTABLE_MODULE", "import_portable_proxsuite", "proxsuite_build"]

PORTABLE_MODULE = "proxsuite_pywrap"  # the extension built without AVX2 / AVX-512


def proxsuite_build(module: types.ModuleType) -> str:
    """Name of the extension behind an imported ``proxsuite`` (e.g. ``proxsuite_pywrap_avx512``)."""
    return str(module.proxqp.dense.QP.__module__).split(".")[1]


def import_portable_proxsuite() -> types.ModuleType:
    """``import proxsuite`` with its portable extension (see the module docstring).

    The package picks its extension with ``proxsuite.instructionset.has_AVX512F`` / ``has_AVX2``;
    during the import a stand-in answers False to both, then the real ``instructionset`` is restored.
    """
    module = sys.modules.get("proxsuite")
    if module is None:
        stand_in = types.ModuleType("proxsuite.instructionset")
        stand_in.has_AVX512F = stand_in.has_AVX2 = lambda: False  # type: ignore[attr-defined]
        sys.modules[stand_in.__name__] = stand_in
        try:
            module = importlib.import_module("proxsuite")
        finally:
            del sys.modules[stand_in.__name__]
        importlib.import_module("proxsuite.instructionset")  # the real one, for other users
    build = proxsuite_build(module)
    if build != PORTABLE_MODULE:
        warnings.warn(
            f"proxsuite was imported before hlip.wbc.solvers.proxqp with its {build} extension: "
            "QP results depend on heap addresses and runs are not bit-identical across processes",
            RuntimeWarning,
            stacklevel=2,
        )
    return module
