"""What a run's last bits rest on, besides the code and the seed: the machine's maths libraries.

The project's own code gives the same numbers whatever BLAS kernel, numpy SIMD loops or numba target it
meets (``mjsim.portable``; ``python -m experiments.diagnostics.variants`` checks it). MuJoCo's does not
quite: it calls the C library's maths functions (``sin``, ``cos``, ``exp``, ``pow``, ``atan2`` ...), and
glibc picks one of several builds of them by the CPU: one compiled for FMA and AVX2 where the CPU has both,
another without. Their results differ in a last bit now and then, and so, over minutes, does the trajectory.

``numerics()`` is what ``run.json`` records of it; ``maths_variant()`` is the part that decides whether
two machines give the same files.
"""

from __future__ import annotations

import os
import platform
from pathlib import Path

# the CPU flags (as /proc/cpuinfo names them) that select glibc's builds of its maths functions on x86-64
LIBM_FLAGS = ("avx", "avx2", "avx512f", "fma", "fma4")
ENVIRONMENT = ("GLIBC_TUNABLES", "OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES", "NUMBA_CPU_NAME")


def cpu_flags() -> set[str]:
    """The CPU's feature flags as the kernel reports them (empty where there is no /proc/cpuinfo)."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return set()
    for line in text.splitlines():
        if line.startswith("flags"):
            return set(line.split(":", 1)[1].split())
    return set()


def _disabled_hwcaps() -> set[str]:
    """The CPU features ``GLIBC_TUNABLES=glibc.cpu.hwcaps=-X,-Y`` turns off for glibc, lower case."""
    disabled = set()
    for tunable in os.environ.get("GLIBC_TUNABLES", "").split(":"):
        name, _, value = tunable.partition("=")
        if name == "glibc.cpu.hwcaps":
            disabled |= {item[1:].lower() for item in value.split(",") if item.startswith("-")}
    return disabled


def maths_variant() -> str:
    """The C library's maths build this process gets, e.g. ``x86_64 glibc 2.36 fma``: the machine, the C
    library and its version, and on x86-64 glibc the build its CPU selects (``fma`` needs FMA and AVX2,
    ``fma4`` AMD's FMA4, else ``sse2``; its build for AVX alone gives the same files as ``sse2``,
    measured with ``experiments.diagnostics.variants``), as ``GLIBC_TUNABLES`` leaves it."""
    machine = platform.machine()
    library, version = platform.libc_ver()
    variant = f"{machine} {library or 'unknown-libc'} {version}".strip()
    if machine in ("x86_64", "AMD64") and library == "glibc":
        usable = cpu_flags() - _disabled_hwcaps()
        build = "fma" if {"fma", "avx2"} <= usable else "fma4" if "fma4" in usable else "sse2"
        variant += f" {build}"
    return variant


def numerics() -> dict:
    """What ``run.json`` records: the maths variant, the CPU flags that select it, the BLAS kernel numpy's
    OpenBLAS chose, numpy's SIMD targets, numba's target CPU, and the variables that override them."""
    import numpy  # noqa: F401  (threadpoolctl sees only the libraries loaded)

    found = {"maths_variant": maths_variant(),
             "cpu_flags": sorted(cpu_flags() & set(LIBM_FLAGS)),
             "blas": None, "numpy_simd": None, "numba_cpu": None,
             "environment": {name: os.environ[name] for name in ENVIRONMENT if name in os.environ}}
    try:
        from threadpoolctl import threadpool_info

        blas = [lib for lib in threadpool_info() if lib.get("user_api") == "blas"]
        if blas:
            found["blas"] = f"{blas[0].get('internal_api')} {blas[0].get('version')} {blas[0].get('architecture')}"
    except ImportError:
        pass
    try:
        from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__

        found["numpy_simd"] = [name for name in __cpu_dispatch__ if __cpu_features__.get(name)]
    except ImportError:
        pass
    try:
        import llvmlite.binding

        found["numba_cpu"] = os.environ.get("NUMBA_CPU_NAME") or llvmlite.binding.get_host_cpu_name()
    except ImportError:
        pass
    return found
