"""The CPU check run before misc3d's native extension loads."""

from __future__ import annotations

import platform

#: The x86-64 features misc3d's native code is built for (x86-64-v2, as NumPy's own wheels
#: since NumPy 2.4; see ``.cargo/config.toml``), as NumPy names them.
X86_64_V2 = ("SSE3", "SSSE3", "SSE41", "SSE42", "POPCNT")


def missing_features(
    machine: str | None = None, features: dict[str, bool] | None = None
) -> list[str]:
    """The CPU features misc3d's native code needs that this machine lacks.

    Parameters
    ----------
    machine : str, optional
        The machine type (default: ``platform.machine()``).
    features : dict, optional
        NumPy's CPU feature table (default: the running NumPy's ``__cpu_features__``).

    Returns
    -------
    list of str
        The missing features (empty on other architectures, or where NumPy cannot tell).
    """
    if (machine or platform.machine()).lower() not in ("x86_64", "amd64"):
        return []
    table = features if features is not None else _numpy_features()
    return [f for f in X86_64_V2 if table.get(f) is False]


def _numpy_features() -> dict[str, bool]:
    """NumPy's table of the running CPU's features (empty when it has none)."""
    import importlib

    for name in ("numpy._core._multiarray_umath", "numpy.core._multiarray_umath"):
        try:
            return dict(importlib.import_module(name).__cpu_features__)
        except (ImportError, AttributeError):
            continue
    return {}


def check() -> None:
    """Raise ``ImportError`` when the CPU lacks a feature the native code was built for.

    Raises
    ------
    ImportError
        Naming the missing features (loading the extension would crash the interpreter
        with an illegal instruction instead).
    """
    missing = missing_features()
    if missing:
        raise ImportError(
            "misc3d's native code needs an x86-64-v2 CPU (as NumPy 2.4's wheels do); this "
            f"CPU lacks {', '.join(missing)}"
        )


check()
