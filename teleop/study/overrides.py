"""Overrides of a session document by dotted key path (`scaling.limit`, `operator.script.1.speed`):
`set` a value (the mappings on the way created when missing) or `unset` a key (a missing one is
an error, never a no-op). A segment that is an integer indexes a list. The document is changed in
place: the caller gives a copy (`copy.deepcopy`) of the base session's document."""

from __future__ import annotations

import copy
import re

# A key path: segments of letters, digits, '_' and '-' (a list index is all digits), by '.'.
_PATH = re.compile(r"[A-Za-z0-9_-]+(\.[A-Za-z0-9_-]+)*")


class OverrideError(ValueError):
    """An override that cannot apply: the value found at `path` and what was expected there."""

    def __init__(self, path: str, value: object, expected: str) -> None:
        self.path, self.value, self.expected = path, value, expected
        super().__init__(f"{path}: got {value!r}, expected {expected}")


def segments(path: object) -> tuple[str, ...]:
    """The segments of a dotted key path; anything else is an OverrideError."""
    if not isinstance(path, str) or not _PATH.fullmatch(path):
        expected = "a dotted key path like scaling.limit or operator.script.1.speed"
        raise OverrideError(str(path), path, expected)
    return tuple(path.split("."))


def _index(container: list, segment: str, path: str) -> int:
    """`segment` as an index of the list `container` (in range: a list is never extended)."""
    if not segment.isdigit() or int(segment) >= len(container):
        raise OverrideError(path, segment, f"an index of the list of {len(container)} items here (0-based)")
    return int(segment)


def _walk(document: dict, parts: tuple[str, ...], path: str, *, create: bool) -> dict | list:
    """The container of the path's last segment; missing (or null) mappings on the way are
    created when `create`, else an OverrideError."""
    node: dict | list = document
    for depth, segment in enumerate(parts[:-1]):
        here = ".".join(parts[: depth + 1])
        if isinstance(node, list):
            child = node[_index(node, segment, here)]
        elif segment in node and node[segment] is not None:
            child = node[segment]
        elif create:
            child = node[segment] = {}
        else:
            raise OverrideError(here, None, "an existing key (there is nothing to unset below it)")
        if not isinstance(child, dict | list):
            raise OverrideError(here, child, f"a mapping or a list (to reach {path})")
        node = child
    return node


def apply_set(document: dict, path: str, value: object) -> None:
    """`document` at `path` := a copy of `value`."""
    parts = segments(path)
    node = _walk(document, parts, path, create=True)
    if isinstance(node, list):
        node[_index(node, parts[-1], path)] = copy.deepcopy(value)
    else:
        node[parts[-1]] = copy.deepcopy(value)


def apply_unset(document: dict, path: str) -> None:
    """The key at `path` removed (an item of a list: removed, the later ones move up)."""
    parts = segments(path)
    node = _walk(document, parts, path, create=False)
    if isinstance(node, list):
        del node[_index(node, parts[-1], path)]
    elif parts[-1] in node:
        del node[parts[-1]]
    else:
        raise OverrideError(path, None, "an existing key (unset removes a key the session has)")


def session_key_path(key: str) -> str:
    """A session error's key path in dotted form: `operator.script[1].speed` -> `operator.script.1.speed`."""
    return re.sub(r"\[(\d+)\]", r".\1", key)


__all__ = ["OverrideError", "apply_set", "apply_unset", "segments", "session_key_path"]
