"""The JSON Schemas (draft 2020-12) of the config files, generated from their readers'
declarations (`core.schema`): `teleop schema session|fixtures` prints them; configs/schemas/ holds
them for editors (the shipped files name theirs in a `# yaml-language-server: $schema=` line).
"""

from __future__ import annotations

import json
from collections.abc import Callable

import compliance.config
from core import schema as js
from teleop.session import config as session_config

# kind -> (title, the body's generator)
KINDS: dict[str, tuple[str, Callable[[], js.Schema]]] = {
    "session": ("A vfteleop session file (configs/sessions/)", session_config.schema),
    "fixtures": ("A vfteleop fixture file (configs/fixtures/)", compliance.config.schema),
}


def schema(kind: str) -> js.Schema:
    """The whole schema of a file kind: `session` or `fixtures`."""
    title, body = KINDS[kind]
    return {"$schema": js.DRAFT, "title": title, **body()}


def text(kind: str) -> str:
    """`schema(kind)` as the JSON text `teleop schema` prints and configs/schemas/ holds."""
    return json.dumps(schema(kind), indent=2) + "\n"


__all__ = ["KINDS", "schema", "text"]
