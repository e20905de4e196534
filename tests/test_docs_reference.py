r"""Every public name of ``puzzles`` and ``pik_kernel`` that the docs' Python code uses is in the
API reference.

The docs are README.md, docs/*.md and the notebooks in docs/examples (their markdown cells' and
code cells' Python). A name is *used* when a code block imports it (``from puzzles.x import a,
b``) or calls or reads it off one of our modules (``puzzles.gym.env_id(...)``, after ``import
puzzles.gym``, ``import pik_kernel.auccess as au`` or ``from pik_kernel import effects``). It is
*documented* when a ``:::`` block of docs/reference renders it: a block for the module that
defines it, or the module it was imported from, whose ``members`` option (if any) lists it, or a
block for the name itself. A module that the docs use is documented by a block for itself.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import json
import re
import types
from dataclasses import dataclass
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

yaml = pytest.importorskip("yaml")  # mkdocs' own dependency: the docs extra

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
REFERENCE = DOCS / "reference"
PACKAGES = ("puzzles", "pik_kernel")

_FENCE = re.compile(r"^(?P<indent>[ \t]*)(?P<fence>`{3,}|~{3,})[ \t]*(?P<info>[^\n`]*)$")
_DIRECTIVE = re.compile(r"^:::[ \t]+(?P<target>[\w.]+)[ \t]*$")


@dataclass(frozen=True)
class Use:
    r"""One use of a name in the docs: ``module.name``, seen in ``where``."""

    module: str
    name: str
    where: str

    @property
    def path(self) -> str:
        return f"{self.module}.{self.name}"


@dataclass(frozen=True)
class Block:
    r"""A ``::: target`` block; ``members`` is None when it renders every public member, an empty
    tuple when it renders none (``members: false``)."""

    target: str
    members: tuple[str, ...] | None

    def renders(self, name: str) -> bool:
        return self.members is None or name in self.members


def python_blocks(markdown: str) -> list[str]:
    r"""The bodies of the ``python``/``py``/``pycon`` fenced code blocks of a markdown text."""
    blocks, body, closing, indent = [], None, "", ""
    for line in markdown.splitlines():
        match = _FENCE.match(line)
        if body is None:
            if match:
                language = match["info"].strip().split(" ")[0].lstrip(".{").lower()
                closing, indent = match["fence"], match["indent"]
                body = [] if language in ("python", "py", "pycon") else False
            continue
        if match and match["fence"].startswith(closing) and not match["info"].strip():
            if body is not False:
                blocks.append("\n".join(body))
            body = None
        elif body is not False:
            body.append(line[len(indent):] if line.startswith(indent) else line.lstrip())
    return blocks


def _ours(module: str) -> bool:
    return module.split(".")[0] in PACKAGES


def _parse(code: str) -> ast.Module:
    r"""The code's syntax tree, without the lines that are not Python.

    Doc blocks mix Python with shorthand (``.bounds(), .mapped(f)``); each line a syntax error
    points at is dropped until the rest parses, so the imports and calls around it still count.
    A doctest's ``>>>`` and ``...`` prompts are stripped first.
    """
    lines = [re.sub(r"^(>>>|\.\.\.)( |$)", "", line) for line in code.splitlines()]
    for _ in range(len(lines) + 1):
        try:
            return ast.parse("\n".join(lines))
        except SyntaxError as error:
            lines[(error.lineno or 1) - 1] = ""
    return ast.Module(body=[], type_ignores=[])


def _dotted(node: ast.expr) -> list[str] | None:
    r"""``a.b.c`` as ``["a", "b", "c"]``; None for anything but names and attributes."""
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if not isinstance(node, ast.Name):
        return None
    return [node.id, *reversed(parts)]


def uses_in(code: str, where: str) -> list[Use]:
    r"""The names of our packages that one code block imports, calls or reads off a module."""
    tree = _parse(code)
    uses, modules = [], {}  # local name -> the module of ours it is bound to
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if _ours(alias.name):
                    head = alias.asname or alias.name.split(".")[0]
                    modules[head] = alias.name if alias.asname else head
        elif isinstance(node, ast.ImportFrom) and node.module and _ours(node.module):
            for alias in node.names:
                if alias.name == "*":
                    continue
                uses.append(Use(node.module, alias.name, where))
                if _is_module(f"{node.module}.{alias.name}"):
                    modules[alias.asname or alias.name] = f"{node.module}.{alias.name}"
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Load):
            parts = _dotted(node)
            if parts and parts[0] in modules:
                uses.extend(_attribute_use(modules[parts[0]], parts[1:], where))
    return uses


def _attribute_use(module: str, attributes: list[str], where: str) -> list[Use]:
    r"""The use in ``module.a.b...``: descend through submodules to the first non-module."""
    for attribute in attributes:
        if not _is_module(f"{module}.{attribute}"):
            return [Use(module, attribute, where)]
        module = f"{module}.{attribute}"
    return []  # the expression names a module only; an import of it is no use of a member


def _is_module(path: str) -> bool:
    try:
        return isinstance(importlib.import_module(path), types.ModuleType)
    except ImportError:
        return False


def doc_sources() -> dict[str, str]:
    r"""Python code of the docs by where it is: ``path#block`` or ``path#cell``."""
    sources = {}
    for path in [ROOT / "README.md", *sorted(DOCS.glob("*.md"))]:
        for index, code in enumerate(python_blocks(path.read_text())):
            sources[f"{path.relative_to(ROOT)} block {index + 1}"] = code
    for path in sorted((DOCS / "examples").glob("*.ipynb")):
        for index, cell in enumerate(json.loads(path.read_text())["cells"]):
            text = "".join(cell["source"])
            where = f"{path.relative_to(ROOT)} cell {index + 1}"
            if cell["cell_type"] == "code":
                sources[where] = "\n".join(
                    line for line in text.splitlines() if not line.lstrip().startswith(("%", "!"))
                )
            elif cell["cell_type"] == "markdown":
                for block, code in enumerate(python_blocks(text)):
                    sources[f"{where} block {block + 1}"] = code
    return sources


def doc_uses() -> list[Use]:
    return [use for where, code in doc_sources().items() for use in uses_in(code, where)]


def reference_blocks() -> dict[str, list[Block]]:
    r"""The ``:::`` blocks of docs/reference by target, with their ``members`` option."""
    blocks: dict[str, list[Block]] = {}
    for path in sorted(REFERENCE.rglob("*.md")):
        lines = path.read_text().splitlines()
        for index, line in enumerate(lines):
            match = _DIRECTIVE.match(line)
            if not match:
                continue
            options = []
            for following in lines[index + 1:]:
                if following.strip() and not following.startswith((" ", "\t")):
                    break
                options.append(following)
            members = _members_option(yaml.safe_load("\n".join(options)) or {}, path)
            blocks.setdefault(match["target"], []).append(Block(match["target"], members))
    return blocks


def _members_option(options: dict, path: Path) -> tuple[str, ...] | None:
    members = (options.get("options") or {}).get("members", True)
    if members is True or members is None:
        return None
    if members is False:
        return ()
    if not isinstance(members, list):
        raise ValueError(f"{path}: members must be true, false or a list, not {members!r}")
    return tuple(members)


def _defined_in(use: Use) -> str:
    r"""The module that defines a class or function, else (a constant) the one it came from."""
    value = inspect.unwrap(getattr(importlib.import_module(use.module), use.name))
    if isinstance(value, (type, types.FunctionType)):
        return value.__module__
    return use.module


def documented(use: Use, blocks: dict[str, list[Block]]) -> bool:
    r"""Whether a ``:::`` block renders the name ``use`` refers to.

    A module block renders the public names defined in it (those of its ``__all__``, if it has
    one; ``members`` may narrow them); a
    re-export (``from pik_kernel import CachedEffects``) counts in the re-exporting module's
    block only when that block lists it by name, as mkdocstrings renders no alias otherwise.
    """
    if use.path in blocks or _is_module(use.path):
        return use.path in blocks
    home = _defined_in(use)
    if f"{home}.{use.name}" in blocks:
        return True
    public = getattr(importlib.import_module(home), "__all__", None)
    rendered = public is None or use.name in public  # griffe's rule with an __all__
    if rendered and any(block.renders(use.name) for block in blocks.get(home, [])):
        return True
    return any(use.name in (block.members or ()) for block in blocks.get(use.module, []))


def test_the_docs_use_names_of_ours():
    uses = doc_uses()  # a collector that found nothing would pass the tests below vacuously
    assert {use.module.split(".")[0] for use in uses} == set(PACKAGES)
    assert len({use.path for use in uses}) > 30


def test_every_name_the_docs_import_exists():
    missing = []
    for use in doc_uses():
        try:
            getattr(importlib.import_module(use.module), use.name)
        except (ImportError, AttributeError):
            missing.append(f"{use.path} ({use.where})")
    assert not missing, "the docs use names that do not exist:\n" + "\n".join(missing)


def test_every_name_the_docs_use_is_in_the_api_reference():
    blocks = reference_blocks()
    absent = {}  # the path -> where the docs first use it
    for use in doc_uses():
        if not documented(use, blocks):
            absent.setdefault(use.path, use.where)
    absent = [f"{path} (first in {where})" for path, where in sorted(absent.items())]
    assert not absent, (
        "used in the docs but in no ::: block of docs/reference:\n" + "\n".join(absent)
    )


def test_every_reference_page_is_in_the_site_nav():
    nav = (ROOT / "mkdocs.yml").read_text()
    pages = [path.relative_to(DOCS).as_posix() for path in sorted(REFERENCE.rglob("*.md"))]
    assert [page for page in pages if page not in nav] == []


def test_every_reference_block_names_an_importable_object():
    for target in reference_blocks():
        module, _, name = target.rpartition(".")
        assert _is_module(target) or hasattr(importlib.import_module(module), name), target


@pytest.mark.parametrize(
    "code, expected",
    [
        ("from puzzles import Puzzle, Action as A", {"puzzles.Puzzle", "puzzles.Action"}),
        ("import puzzles.gym\npuzzles.gym.env_id('Basic')", {"puzzles.gym.env_id"}),
        ("import pik_kernel.auccess as au\nau.auccess([1])", {"pik_kernel.auccess.auccess"}),
        ("from pik_kernel import effects\neffects.NetworkEffects.pretrained('vt', p)",
         {"pik_kernel.effects", "pik_kernel.effects.NetworkEffects"}),
        ("import numpy as np\nnp.zeros(3)", set()),
        ("from puzzles.score import (\n    score,\n    hold_score,\n)",
         {"puzzles.score.score", "puzzles.score.hold_score"}),
        ("from puzzles.rollout import Status\nrollout = ...\nrollout.status, ...  # Status.SOLVED",
         {"puzzles.rollout.Status"}),
        ("from puzzles.score import score\nx.bounds(), .mapped(f)\nscore(p, r)",
         {"puzzles.score.score"}),
        (">>> import puzzles.gym\n>>> puzzles.gym.env_id('Basic')", {"puzzles.gym.env_id"}),
    ],
)
def test_uses_in(code, expected):
    assert {use.path for use in uses_in(code, "test")} == expected


def test_python_blocks_keeps_python_only():
    text = "```bash\nls\n```\n\n```python\nimport puzzles\n```\n  ```py\n  x = 1\n  ```\n"
    assert python_blocks(text) == ["import puzzles", "x = 1"]


_word = st.from_regex(r"[a-z_][a-z0-9_]{0,8}", fullmatch=True).filter(
    lambda word: word not in {"as", "import", "from", "if", "in", "is", "or", "and", "not"}
)


@given(st.lists(_word, min_size=1, max_size=5, unique=True), st.booleans())
def test_uses_in_finds_every_imported_name(names, parenthesised):
    imported = ", ".join(names)
    code = f"from puzzles.score import ({imported})" if parenthesised else (
        f"from puzzles.score import {imported}")
    assert [use.name for use in uses_in(code, "test")] == names
    assert [use.name for use in uses_in(code + "\nnot python at all", "test")] == names
