"""What machine a run or a benchmark ran on: the CPU model, its precision-relevant flags, cores.

Machines differ by a factor of three in training speed (a Xeon with AMX against an AMD EPYC
without AVX-512 BF16), so every run and every benchmark records ``machine_info()`` beside its
figures, and a reader can tell which kind of CPU a number was measured on. ``cpu_kind()`` is
the short label the README's per-machine tables use.

Only the standard library: it is read by stages that never import torch (the precision a run
used is recorded by the run itself, beside this).
"""

from __future__ import annotations

import os
import platform
from pathlib import Path

#: /proc/cpuinfo flags that decide which precision trains fastest (oneDNN's bf16 paths).
PRECISION_FLAGS = ("avx2", "fma", "avx512f", "avx512_bf16", "avx512_fp16", "amx_tile", "amx_bf16", "amx_int8")


def _cpuinfo(path: str | os.PathLike = "/proc/cpuinfo") -> str:
    try:
        return Path(path).read_text()
    except OSError:
        return ""


def cpu_model(info: str | None = None) -> str:
    """The CPU's model name (``/proc/cpuinfo``), else ``platform.processor()``, else "unknown"."""
    info = _cpuinfo() if info is None else info
    for line in info.splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return platform.processor() or "unknown"


def cpu_flags(info: str | None = None) -> list[str]:
    """The precision-relevant flags of ``PRECISION_FLAGS`` this CPU has, in that order."""
    info = _cpuinfo() if info is None else info
    flags: set[str] = set()
    for line in info.splitlines():
        if line.startswith("flags"):
            flags = set(line.split(":", 1)[1].split())
            break
    return [f for f in PRECISION_FLAGS if f in flags]


def cpu_kind(info: str | None = None) -> str:
    """A short label of the CPU kind for tables: its model and its widest bf16 path, e.g.
    "Intel Xeon (AMX)", "AMD EPYC (AVX-512 BF16)", "AMD EPYC (no AVX-512)"."""
    info = _cpuinfo() if info is None else info
    flags = set(cpu_flags(info))
    model = cpu_model(info)
    name = " ".join(w for w in model.replace("(R)", "").replace("(TM)", "").split()[:3] if "@" not in w)
    if "amx_bf16" in flags:
        path = "AMX"
    elif "avx512_bf16" in flags:
        path = "AVX-512 BF16"
    elif "avx512f" in flags:
        path = "AVX-512, no BF16"
    else:
        path = "no AVX-512"
    return f"{name} ({path})"


def machine_info() -> dict[str, object]:
    """The machine, as runs and benchmarks record it (JSON-ready, keys sorted by the writer)."""
    info = _cpuinfo()
    return {
        "cpu_model": cpu_model(info),
        "cpu_kind": cpu_kind(info),
        "cpu_flags": cpu_flags(info),
        "cores": os.cpu_count(),
        "machine": platform.machine(),
        "python": platform.python_version(),
    }
