"""The same numbers on any x86-64 machine with AVX2 and FMA: every library that picks its code by the
host CPU, pinned to one target before it loads (floor 0: imports nothing of the package, nor numpy).

* numba: ``@njit(fastmath=True)`` lets LLVM reorder float sums by the target's vector width and cost
  model, and numba compiles for the host (name and features) unless told: the kernels are compiled
  for x86-64-v3 (AVX2, FMA) with exactly those features, so the machine code is the same on every host
  (cross-compilation), and numba's disk cache (keyed by the target) stays valid.
* numpy: its ufuncs dispatch to AVX-512 loops (SVML) where the CPU has them: those are switched off.
* torch: ATen's vector kernels, MKL (its conditional numerical reproducibility) and oneDNN at AVX2.

:func:`pin` sets these in ``os.environ`` (a value already set is kept: a user may pin otherwise) and,
when numba was imported first, in numba's config before any kernel compiles. ``import dpmpbkit`` calls
it; tools/run_notebook.py passes :func:`pinned_env` to each stage's kernel. On another architecture
(arm64) nothing here applies: the verdicts are promised there, not the bytes.
"""

from __future__ import annotations

import os
import platform
import sys

NUMBA_CPU_NAME = "x86-64-v3"
# x86-64-v3's features, each on every AVX2 + FMA machine; nothing of the host's beyond them
NUMBA_CPU_FEATURES = ("+64bit,+avx,+avx2,+bmi,+bmi2,+cmov,+cx16,+cx8,+f16c,+fma,+fxsr,+lzcnt,+mmx,+movbe,+popcnt,"
                      "+sahf,+sse,+sse2,+sse3,+sse4.1,+sse4.2,+ssse3,+xsave")
NUMPY_AVX512_TARGETS = "X86_V4 AVX512_ICL AVX512_SPR"  # numpy 2.4's dispatch targets beyond x86-64-v3


def _host_flags() -> set[str]:
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as fh:
            for line in fh:
                if line.startswith("flags"):
                    return set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return set()


def pinned_env() -> dict[str, str]:
    """The environment variables that pin every CPU-dispatching library (empty off x86-64)."""
    if platform.machine().lower() not in ("x86_64", "amd64"):
        return {}
    env = {"NUMBA_CPU_NAME": NUMBA_CPU_NAME, "NUMBA_CPU_FEATURES": NUMBA_CPU_FEATURES,
           "ATEN_CPU_CAPABILITY": "avx2", "MKL_CBWR": "AVX2", "ONEDNN_MAX_CPU_ISA": "AVX2"}
    if "avx512f" in _host_flags():  # numpy refuses to disable what the host lacks: only where it has it
        env["NPY_DISABLE_CPU_FEATURES"] = NUMPY_AVX512_TARGETS
    return env


def pin() -> None:
    """Pin the numerics (module docstring), before the libraries load where possible."""
    for key, value in pinned_env().items():
        os.environ.setdefault(key, value)
    numba = sys.modules.get("numba")
    if numba is not None and "NUMBA_CPU_NAME" in os.environ:  # imported before us: its config is read already
        numba.config.CPU_NAME = os.environ["NUMBA_CPU_NAME"]
        numba.config.CPU_FEATURES = os.environ["NUMBA_CPU_FEATURES"]


def check() -> list[str]:
    """What is not pinned in this process (a library that loaded before :func:`pin`), in words."""
    problems = []
    want = pinned_env()
    numba = sys.modules.get("numba")
    if numba is not None and want and (numba.config.CPU_NAME, numba.config.CPU_FEATURES) != (
            want["NUMBA_CPU_NAME"], want["NUMBA_CPU_FEATURES"]):
        problems.append(f"numba compiles for {numba.config.CPU_NAME or 'the host'}, not {want['NUMBA_CPU_NAME']}")
    return problems
