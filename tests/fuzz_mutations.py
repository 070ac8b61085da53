"""Mutations of the shipped config files for the fuzz tests (test_fuzz_configs.py): on the parsed
YAML tree (a random key path replaced by a random or extreme value, deleted, renamed, or its key
duplicated in the text) and on the raw text (random bytes or unicode inserted, the file cut,
deep nesting, aliases and alias bombs, tags, extreme number literals)."""

from __future__ import annotations

import copy
import math
import re
from pathlib import Path

import yaml
from hypothesis import strategies as st

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
SESSION_FILES = sorted((CONFIGS / "sessions").glob("*.yaml"))
FIXTURE_FILES = sorted((CONFIGS / "fixtures").glob("*.yaml"))

BIG_INT = "7" * 5000  # Python refuses int() of more than 4300 digits: the reader must refuse it first
_BIG = "__FUZZ_BIG_INT__"  # a placeholder in the tree, swapped for BIG_INT in the dumped text

EXTREMES = (
    0,
    -1,
    -0.0,
    1,
    2**63,
    -(2**63) - 1,
    1e300,
    -1e300,
    1e-300,
    5e-324,
    math.inf,
    -math.inf,
    math.nan,
    True,
    False,
    None,
    "",
    "x",
    "../../../etc/passwd",
    "meshes/lumpy_globe.obj",
    "\x00",
    [],
    {},
    [0, 0, 0],
    [0.0, 0.0, 0.0, 0.0],
    [[0, 0, 0]],
    {"kind": "x"},
    _BIG,
)

scalars = st.one_of(
    st.sampled_from(EXTREMES),
    st.integers(),
    st.floats(),
    st.text(max_size=20),
    st.binary(max_size=8),
)
values = st.recursive(
    scalars,
    lambda children: (
        st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=8), children, max_size=4)
    ),
    max_leaves=12,
).map(copy.deepcopy)  # a fresh copy: the mutations below must not edit EXTREMES' lists and mappings


def _paths(node: object, prefix: tuple = ()) -> list[tuple]:
    """Every key path of the tree (the root excluded)."""
    found = []
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for key, child in items:
        found.append((*prefix, key))
        found.extend(_paths(child, (*prefix, key)))
    return found


def _parent(tree: object, path: tuple) -> tuple[object, object]:
    node = tree
    for key in path[:-1]:
        node = node[key]
    return node, path[-1]


def dump(tree: object) -> str:
    """Block-style YAML (every key on its own line), the 5,000-digit placeholder expanded."""
    text = yaml.safe_dump(tree, default_flow_style=False, allow_unicode=True, sort_keys=False)
    return text.replace(f"'{_BIG}'", BIG_INT).replace(_BIG, BIG_INT)


def duplicate_a_key(text: str, index: int) -> str:
    """The block of the `index`-th (mod count) `key:` line, its deeper lines with it, repeated."""
    lines = text.splitlines(keepends=True)
    keyed = [i for i, line in enumerate(lines) if re.match(r"^ *(- )?[^ #-][^:]*:( |$)", line)]
    if not keyed:
        return text
    start = keyed[index % len(keyed)]
    indent = len(lines[start]) - len(lines[start].lstrip(" "))
    head = lines[start]
    if head.lstrip(" ").startswith("- "):  # the first key of a list item: repeat it without the dash
        indent += 2
        head = " " * indent + head.lstrip(" ")[2:]
    end = start + 1
    while end < len(lines) and len(lines[end]) - len(lines[end].lstrip(" ")) > indent:
        end += 1
    return "".join([*lines[:end], head, *lines[start + 1 : end], *lines[end:]])


@st.composite
def tree_mutations(draw: st.DrawFn, source: Path) -> str:
    """The file's tree with 1 to 3 random mutations at random key paths, dumped (and perhaps a
    key duplicated in the text)."""
    tree = yaml.safe_load(source.read_text())
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(tree)
        operation = draw(st.sampled_from(("replace", "replace", "delete", "rename", "wrap", "root")))
        if not paths or operation == "root":
            tree = draw(values) if draw(st.booleans()) else {**tree, draw(st.text(max_size=8)): draw(values)}
            if not isinstance(tree, dict):
                break
            continue
        parent, key = _parent(tree, draw(st.sampled_from(paths)))
        if operation == "replace":
            parent[key] = draw(values)
        elif operation == "delete":
            del parent[key]
        elif operation == "wrap":  # a type swap that keeps the value: x -> [x] or {k: x}
            parent[key] = [parent[key]] if draw(st.booleans()) else {draw(st.text(max_size=8)): parent[key]}
        elif isinstance(parent, dict):  # rename: an unknown (or random) key
            parent[draw(st.text(max_size=12))] = parent.pop(key)
    text = dump(tree)
    if draw(st.integers(0, 3)) == 0:
        text = duplicate_a_key(text, draw(st.integers(0, 10_000)))
    return text


# Number literals the YAML 1.1 resolver and our float resolver may or may not read as numbers.
NUMBER_LITERALS = (
    "0",
    "-0",
    "-1",
    "1e300",
    "-1e300",
    "1e400",
    "1e-400",
    ".inf",
    "-.inf",
    ".nan",
    ".NaN",
    BIG_INT,
    "-" + BIG_INT,
    "1." + "0" * 5000,
    "0x" + "f" * 100,
    "0o777",
    "0b1010",
    "1_000",
    "1:30:00",
    "190:20:30.15",
    "+1e3",
    "1e3.5",
    "0.",
    "1e",
    "9" * 99,
    "~",
    "null",
    "yes",
    "off",
)

SNIPPETS = (
    "\x00",
    "\ufeff",
    "\t",
    "\r\n",
    "\r",
    "\x85",
    "\u2028",
    "%YAML 1.2\n---\n",
    "---\n",
    "...\n",
    "--- !!python/object:os.system\n",
    "!!python/name:os.system ",
    "!!binary aGVsbG8= ",
    "!!timestamp 2001-12-14 ",
    "!!set {a, b} ",
    "!!omap [a: 1] ",
    "!!str ",
    "!!float ",
    "!!int ",
    "!!null ",
    "!!bool ",
    "!!map ",
    "!!seq ",
    "!custom ",
    "? [a, b]\n: 1\n",
    "? {a: 1}\n: 1\n",
    "<<: *nothing\n",
    "&anchor ",
    "*anchor ",
    "*undefined",
    "'",
    '"',
    "{",
    "[",
    "]",
    "}",
    ": ",
    "- ",
    "#",
    "|\n",
    ">-\n",
    '"\\uD800"',
    '"\\x00"',
)


def _bomb(depth: int, width: int) -> str:
    names = [f"b{i}" for i in range(depth + 1)]
    rows = [f"&{names[0]} [x]"]
    rows += [f"&{names[i]} [" + ", ".join([f"*{names[i - 1]}"] * width) + "]" for i in range(1, depth + 1)]
    return "[" + ", ".join(rows) + "]"


@st.composite
def text_mutations(draw: st.DrawFn, source: Path) -> bytes:
    """The file's text with 1 to 3 raw mutations at random places (as bytes: some are not UTF-8)."""
    data = source.read_bytes()
    for _ in range(draw(st.integers(1, 3))):
        at = draw(st.integers(0, len(data)))
        kind = draw(
            st.sampled_from(
                ("bytes", "unicode", "cut", "snippet", "number", "nesting", "alias", "bomb", "recursive")
            )
        )
        if kind == "bytes":
            data = data[:at] + draw(st.binary(min_size=1, max_size=16)) + data[at:]
        elif kind == "unicode":
            data = (
                data[:at]
                + draw(st.text(min_size=1, max_size=16)).encode("utf-8", "surrogatepass")
                + data[at:]
            )
        elif kind == "cut":
            data = data[:at]
        elif kind == "snippet":
            data = data[:at] + draw(st.sampled_from(SNIPPETS)).encode("utf-8", "surrogatepass") + data[at:]
        elif kind == "number":
            data = _replace_number(data, draw(st.integers(0, 10_000)), draw(st.sampled_from(NUMBER_LITERALS)))
        elif kind == "nesting":
            depth = draw(st.sampled_from((10, 100, 999, 1000, 1001, 5000, 20000)))
            brackets = draw(st.sampled_from(("[]", "{}")))
            nest = brackets[0] * depth + brackets[1] * depth
            data = _replace_value(data, draw(st.integers(0, 10_000)), nest)
        elif kind == "alias":  # one value anchored, another replaced by an alias of it
            data = _alias(data, draw(st.integers(0, 10_000)), draw(st.integers(0, 10_000)))
        elif kind == "bomb":
            bomb = _bomb(draw(st.integers(1, 9)), draw(st.integers(2, 12)))
            data = _replace_value(data, draw(st.integers(0, 10_000)), bomb)
        else:  # a value that contains itself
            data = _replace_value(
                data, draw(st.integers(0, 10_000)), draw(st.sampled_from(("&r [*r]", "&r {a: *r}")))
            )
    return data


_VALUE = re.compile(rb"(?<=: )([^\s{}\[\],#][^,}\]\n#]*)")
_NUMBER = re.compile(rb"(?<![\w.])-?\d+(\.\d*)?([eE][-+]?\d+)?(?![\w.])")


def _replace_number(data: bytes, index: int, literal: str) -> bytes:
    matches = list(_NUMBER.finditer(data))
    if not matches:
        return data
    match = matches[index % len(matches)]
    return data[: match.start()] + literal.encode() + data[match.end() :]


def _replace_value(data: bytes, index: int, value: str) -> bytes:
    matches = list(_VALUE.finditer(data))
    if not matches:
        return data + value.encode()
    match = matches[index % len(matches)]
    return data[: match.start()] + value.encode() + data[match.end() :]


def _alias(data: bytes, anchored: int, aliased: int) -> bytes:
    matches = list(_VALUE.finditer(data))
    if len(matches) < 2:
        return data
    first = anchored % (len(matches) - 1)
    second = first + 1 + aliased % (len(matches) - 1 - first)
    a, b = matches[first], matches[second]
    return data[: a.start()] + b"&fz " + data[a.start() : b.start()] + b"*fz" + data[b.end() :]


FACTORS = (0.0, -1.0, 1e-9, 1e-6, 1e-3, 0.1, 0.5, 2.0, 10.0, 1e3, 1e6, 1e9)


@st.composite
def number_mutations(draw: st.DrawFn, source: Path) -> str:
    """The file's tree with 1 to 3 of its numbers scaled (by 0, -1, 1e-9 ... 1e9): values of the
    right type, so that more of them load and reach the simulation."""
    tree = yaml.safe_load(source.read_text())
    numeric = [
        path
        for path in _paths(tree)
        if isinstance(_get(tree, path), int | float) and not isinstance(_get(tree, path), bool)
    ]
    for _ in range(draw(st.integers(1, 3))):
        parent, key = _parent(tree, draw(st.sampled_from(numeric)))
        scaled = parent[key] * draw(st.sampled_from(FACTORS))
        parent[key] = int(scaled) if isinstance(parent[key], int) and draw(st.booleans()) else scaled
    return dump(tree)


def _get(tree: object, path: tuple) -> object:
    parent, key = _parent(tree, path)
    return parent[key]
