"""Small results worth keeping between runs (a measurement that takes a second), in the user's cache folder.

Each is a JSON file under ``$XDG_CACHE_HOME/khepera-mujoco`` (``~/.cache/khepera-mujoco`` by default; the
variable ``KHEPERA_CACHE`` names another folder, ``off`` none), named by what it is and a digest of the files
it rests on and of its arguments: a change to any of them gives another name, so a stale value is never read.
A cache that cannot be written is no error: the value is computed each time.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Callable


def folder() -> Path | None:
    """Where cached values go, or None where caching is off."""
    chosen = os.environ.get("KHEPERA_CACHE")
    if chosen == "off":
        return None
    if chosen:
        return Path(chosen)
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "khepera-mujoco"


def remembered(name: str, sources: Callable[[], list], arguments: dict, compute: Callable[[], dict]) -> dict:
    """``compute()`` (a JSON-able dict), or what it gave before for the same ``sources`` (the files' texts,
    listed when called) and ``arguments``."""
    where = folder()
    if where is None:
        return compute()
    digest = hashlib.sha256(json.dumps(arguments, sort_keys=True).encode())
    for source in sources():
        digest.update(Path(source).read_bytes())
    path = where / f"{name}-{digest.hexdigest()[:16]}.json"
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        pass
    value = compute()
    try:
        where.mkdir(parents=True, exist_ok=True)
        partial = path.with_suffix(f".{os.getpid()}.partial")
        partial.write_text(json.dumps(value))
        partial.replace(path)
    except OSError:
        pass
    return value
