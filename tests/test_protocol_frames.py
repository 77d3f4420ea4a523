"""The viewer's tests decode frames of the pipe protocol that Python's encoder wrote
(``tests/reference/protocol/``): they must be what the encoder writes now."""

from __future__ import annotations

import importlib.util
from pathlib import Path

REF = Path(__file__).resolve().parent / "reference"


def test_the_reference_frames_are_the_encoders() -> None:
    spec = importlib.util.spec_from_file_location("protocol_frames", REF / "protocol_frames.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    frames = mod.frames()
    assert set(frames) == {p.name for p in (REF / "protocol").glob("*.bin")}
    for name, data in frames.items():
        assert (REF / "protocol" / name).read_bytes() == data, (
            f"{name} differs from what the encoder writes: run tests/reference/protocol_frames.py"
        )
    # opcodes: SCENE (1) and SLICES (5)
    assert frames["scene.bin"][0] == 1 and frames["slices.bin"][0] == 5
