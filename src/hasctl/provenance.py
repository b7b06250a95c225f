"""What identifies the code and the inputs of a computation (for checkpoints and manifests).

The version string does not change between builds of a working copy, so a result
that must not be mixed with one from other code (a tuning checkpoint) records
:func:`source_digest`, a SHA-256 over the package's own sources and data files.
"""

from __future__ import annotations

import functools
import hashlib
import json
from pathlib import Path

__all__ = ["source_digest", "digest", "environment", "ENVIRONMENT_LIBRARIES"]

ENVIRONMENT_LIBRARIES = ("numpy", "scipy", "numba", "llvmlite", "control")
"""The libraries whose versions enter :func:`environment`: those whose code computes
the package's numbers (python-control and scipy the linear algebra and the frequency
analyses, numba/llvmlite the compiled loop, numpy everything)."""

_PACKAGE = Path(__file__).resolve().parent
_SUFFIXES = (".py", ".toml")


@functools.lru_cache(maxsize=1)
def source_digest() -> str:
    """SHA-256 (hex) of every ``.py`` and ``.toml`` file of the installed package.

    Paths (relative, POSIX) and contents enter the hash in sorted order, so the digest
    changes with any edit, addition, removal or rename of a source or data file and
    with nothing else (not with the install location, timestamps or caches).

    Returns
    -------
    str
        64 hexadecimal characters.
    """
    h = hashlib.sha256()
    files = sorted(p for p in _PACKAGE.rglob("*")
                   if p.suffix in _SUFFIXES and p.is_file() and "__pycache__" not in p.parts)
    for p in files:
        rel = p.relative_to(_PACKAGE).as_posix().encode()
        data = p.read_bytes()
        h.update(len(rel).to_bytes(8, "little") + rel + len(data).to_bytes(8, "little") + data)
    return h.hexdigest()


def digest(data: object) -> str:
    """SHA-256 (hex, first 16 characters) of JSON-ready data, keys sorted.

    Parameters
    ----------
    data : object
        Dicts, lists, str, int, float (repr round-trips, so equal floats give equal
        digests and different ones different digests), bool, None.

    Returns
    -------
    str
    """
    text = json.dumps(data, sort_keys=True, allow_nan=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    import platform
    return platform.processor() or platform.machine()


def environment() -> dict:
    """Fingerprint of the numerical environment: what can move the last bits of a float.

    The same code gives bit-identical numbers where this fingerprint is equal (same
    library builds, same CPU code paths); where it differs, only within the measured
    cross-environment spread (docs/reliability.md, "Stored numbers across
    environments"). Stored results that a test regenerates record it.

    Returns
    -------
    dict
        Strings (TOML-ready): ``python``, the versions of :data:`ENVIRONMENT_LIBRARIES`
        (``"absent"`` for one that is not installed), ``machine``, ``cpu`` (the CPU
        model name), ``llvm_cpu`` (the CPU name numba compiles for) and
        ``llvm_features`` (a digest of the CPU feature flags LLVM sees: the same model
        name may expose different instruction sets in a virtual machine).
    """
    return dict(_environment())


@functools.lru_cache(maxsize=1)
def _environment() -> dict:
    import importlib.metadata as md
    import platform
    env: dict = {"python": platform.python_version()}
    for name in ENVIRONMENT_LIBRARIES:
        try:
            env[name] = md.version(name)
        except md.PackageNotFoundError:
            env[name] = "absent"
    env["machine"] = platform.machine()
    env["cpu"] = _cpu_model()
    try:
        import llvmlite.binding as llvm
        env["llvm_cpu"] = llvm.get_host_cpu_name()
        env["llvm_features"] = hashlib.sha256(
            llvm.get_host_cpu_features().flatten().encode()).hexdigest()[:16]
    except Exception:  # pragma: no cover - llvmlite is a dependency of numba
        env["llvm_cpu"] = env["llvm_features"] = "absent"
    return env
