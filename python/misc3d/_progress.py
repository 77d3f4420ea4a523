"""Progress bars for long native work (``progress=`` of :func:`contour3d`, :func:`draw_scene`
and :func:`kde3d`).

The native calls that Ctrl-C can stop (large volumes, pictures, meshes) report the chunks
they have done about every 20 ms to a hook; this module turns those reports into a ``tqdm``
bar (shown only once a call has run for 2 s) or, without tqdm, into ``logging`` records of
the ``"misc3d"`` logger (INFO, at most one a second). Nothing is printed by hand.
"""

from __future__ import annotations

import contextlib
import logging
import os
import sys
import time
from collections.abc import Iterator
from typing import Any

from . import _misc3d as _native

__all__ = ["progress_enabled", "reporting"]

log = logging.getLogger("misc3d")

#: Seconds a call runs before its bar shows.
DELAY = 2.0


def progress_enabled(progress: bool | None) -> bool:
    """``progress`` itself, or for ``None`` whether the session is interactive (a prompt,
    IPython or Jupyter), unless ``MISC3D_PROGRESS=0`` (or ``1``) says otherwise."""
    if progress is not None:
        if not isinstance(progress, (bool, int)):
            raise TypeError(f"progress: expected True, False or None, got {progress!r}")
        return bool(progress)
    env = os.environ.get("MISC3D_PROGRESS")
    if env is not None and env.strip() in ("0", "1"):
        return env.strip() == "1"
    return hasattr(sys, "ps1") or _in_ipython()


def _in_ipython() -> bool:
    """Whether an IPython shell or Jupyter kernel runs (not merely IPython imported)."""
    ip = sys.modules.get("IPython")
    get = getattr(ip, "get_ipython", None)
    try:
        return get is not None and get() is not None
    except Exception:  # a broken IPython install: not interactive
        return False


class _Reporter:
    """The hook: one bar (or log line series) per label of the running call."""

    def __init__(self) -> None:
        self.bar: Any = None
        self.label: str | None = None
        self.t0 = time.monotonic()
        self.last_log = 0.0
        try:
            from tqdm.auto import tqdm

            self.tqdm: Any = tqdm
        except ImportError:
            self.tqdm = None

    def __call__(self, label: str, done: int, total: int, finished: bool) -> None:
        if label != self.label:
            self.close()
            self.label = label
            self.t0 = time.monotonic()
        now = time.monotonic()
        if self.tqdm is not None:
            if self.bar is None and (now - self.t0 >= DELAY) and not finished:
                self.bar = self.tqdm(total=total, desc=label, unit="chunk", leave=False)
            if self.bar is not None:
                self.bar.total = total
                self.bar.n = done
                self.bar.refresh()
        elif now - self.t0 >= DELAY and (now - self.last_log >= 1.0 or finished):
            self.last_log = now
            log.info("%s: %d of %d chunks%s", label, done, total, " (done)" if finished else "")
        if finished:
            self.close()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None
        self.label = None


@contextlib.contextmanager
def reporting(enabled: bool) -> Iterator[None]:
    """Reports the progress of the native calls made inside (when ``enabled``)."""
    global _ACTIVE
    if not enabled or _ACTIVE:  # an outer call already reports
        yield
        return
    rep = _Reporter()
    _native.set_progress_hook(rep)
    _ACTIVE = True
    try:
        yield
    finally:
        _ACTIVE = False
        _native.set_progress_hook(None)
        rep.close()


_ACTIVE = False
