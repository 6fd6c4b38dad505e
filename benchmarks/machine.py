"""Where a benchmark ran: one line every benchmark prints first, so figures from two machines are never
mistaken for one another (CPU model, the SIMD width numba's LLVM targets, threads, load)."""
from __future__ import annotations

import os
import platform


def cpu_model() -> str:
    """The processor's model name with its family and model numbers (/proc/cpuinfo; platform.processor()
    elsewhere). Virtual machines often report only a generic name ("AMD EPYC"), under which two CPU
    generations of different speed hide; family and model tell them apart (AMD family 23 is Zen and Zen 2,
    25 is Zen 3 and Zen 4)."""
    fields = {}
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                key, _, value = line.partition(":")
                key = key.strip()
                if key in ("model name", "cpu family", "model") and key not in fields:
                    fields[key] = value.strip()
                if not line.strip() and fields:     # the first processor's block is enough
                    break
    except OSError:
        pass
    name = fields.get("model name") or platform.processor() or "unknown CPU"
    if "cpu family" in fields and "model" in fields:
        name += f" (family {fields['cpu family']}, model {fields['model']})"
    return name


def simd() -> str:
    """The widest vector extension LLVM (hence numba) targets on this host, and the host's LLVM CPU name."""
    import llvmlite.binding as llvm

    features = llvm.get_host_cpu_features()
    width = ("AVX-512 (512-bit)" if features.get("avx512f") else "AVX2 (256-bit)" if features.get("avx2")
             else "SSE (128-bit)")
    return f"{width}, LLVM target {llvm.get_host_cpu_name()}"


def describe(threads: int | None = None) -> str:
    import numba

    n = numba.config.NUMBA_NUM_THREADS if threads is None else threads
    return (f"machine: {cpu_model()}; SIMD {simd()}; {os.cpu_count()} cores, {n} numba thread(s); "
            f"load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    print(describe())
