"""Optional progress bars (tqdm when installed and asked for, otherwise a no-op)."""

from __future__ import annotations

import contextlib


class _NoBar:
    def update(self, n=1):
        pass

    def set_postfix(self, *args, **kwargs):
        pass


@contextlib.contextmanager
def progress_bar(progress: bool | str, total: int, **kwargs):
    """A tqdm bar if ``progress`` is truthy (a string becomes the description), else a no-op."""
    if not progress:
        yield _NoBar()
        return
    try:
        from tqdm.auto import tqdm
    except ImportError:  # pragma: no cover - tqdm is a dependency, but stay usable without it
        yield _NoBar()
        return
    if isinstance(progress, str):
        kwargs["desc"] = progress
    with tqdm(total=total, **kwargs) as bar:
        yield bar
