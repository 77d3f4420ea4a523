"""The CPU check that runs before the native extension loads (``misc3d._cpu``)."""

from __future__ import annotations

import pytest

from misc3d import _cpu

V2 = {name: True for name in _cpu.X86_64_V2}


def test_an_x86_64_v2_cpu_passes() -> None:
    assert _cpu.missing_features("x86_64", V2) == []
    assert _cpu.missing_features("AMD64", {**V2, "AVX2": False}) == []


def test_missing_features_are_named_in_order() -> None:
    table = {**V2, "POPCNT": False, "SSE41": False}
    assert _cpu.missing_features("x86_64", table) == ["SSE41", "POPCNT"]


def test_other_architectures_and_unknown_tables_pass() -> None:
    assert _cpu.missing_features("aarch64", {"SSE42": False}) == []
    assert _cpu.missing_features("x86_64", {}) == []


def test_this_machine_runs_the_native_code() -> None:
    # The extension is loaded (misc3d imported): the check must agree.
    assert _cpu.missing_features() == []


def test_check_raises_a_clear_import_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(_cpu, "missing_features", lambda: ["SSE42", "POPCNT"])
    with pytest.raises(ImportError, match=r"x86-64-v2 CPU .*lacks SSE42, POPCNT"):
        _cpu.check()
