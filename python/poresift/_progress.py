"""The progress display the long runs show by default: a bar on a terminal, a live line in Jupyter."""
from __future__ import annotations

import sys
import time
from typing import Callable, Optional

ProgressCallback = Callable[[float, str], None]


def _in_notebook() -> bool:
    shell = sys.modules.get("IPython")
    if shell is None:
        return False
    try:
        ip = shell.get_ipython()  # type: ignore[attr-defined]
    except AttributeError:
        return False
    return ip is not None and "IPKernelApp" in getattr(ip, "config", {})


class _TerminalBar:
    """`name [#####.....]  45.0 %  detail` on one line of stderr, redrawn at most 10 times a second."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.last = 0.0
        self.drawn = False

    def __call__(self, fraction: float, detail: str) -> None:
        now = time.monotonic()
        if now - self.last < 0.1 and fraction < 1.0:
            return
        self.last = now
        width = 30
        filled = int(round(width * max(0.0, min(1.0, fraction))))
        line = f"\r{self.name} [{'#' * filled}{'.' * (width - filled)}] {100 * fraction:5.1f} %  {detail[:60]}"
        sys.stderr.write(line + "\033[K")
        sys.stderr.flush()
        self.drawn = True

    def close(self) -> None:
        if self.drawn:
            sys.stderr.write("\n")
            sys.stderr.flush()


class _NotebookBar:
    """A text line under the cell, updated in place (IPython.display)."""

    def __init__(self, name: str) -> None:
        from IPython.display import display  # type: ignore[import-not-found]

        self.name = name
        self.last = 0.0
        self.handle = display(f"{name}: starting", display_id=True)

    def __call__(self, fraction: float, detail: str) -> None:
        now = time.monotonic()
        if now - self.last < 0.25 and fraction < 1.0:
            return
        self.last = now
        self.handle.update(f"{self.name}: {100 * fraction:5.1f} %  {detail}")

    def close(self) -> None:
        pass


class Progress:
    """What a run's `progress=` argument becomes: None shows a bar where someone can see it (a terminal
    on stderr, or a notebook), False shows nothing, a callable (fraction, detail) gets every update."""

    def __init__(self, progress: Optional[object], name: str) -> None:
        self._bar = None
        self.callback: Optional[ProgressCallback] = None
        if progress is None:
            if _in_notebook():
                self._bar = _NotebookBar(name)
            elif sys.stderr is not None and hasattr(sys.stderr, "isatty") and sys.stderr.isatty():
                self._bar = _TerminalBar(name)
            self.callback = self._bar
        elif progress is False:
            self.callback = None
        elif callable(progress):
            self.callback = progress  # type: ignore[assignment]
        else:
            raise TypeError("progress: expected None (automatic), False or a callable (fraction, detail)")

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc: object) -> None:
        if self._bar is not None:
            self._bar.close()
