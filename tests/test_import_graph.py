r"""The import graph of the two packages: every module imports in a fresh interpreter, neither
package has an import cycle (function-level imports included), and ``puzzles`` never imports
``pik_kernel``."""

from __future__ import annotations

import subprocess
import sys
from graphlib import CycleError, TopologicalSorter

import grimp
import pytest

PACKAGES = ("puzzles", "pik_kernel")

# One interpreter per package: before each module is imported, every module of both packages
# is dropped from sys.modules, so each import starts from nothing of ours (third-party modules
# stay loaded: importing torch afresh for each module would take minutes).
_IMPORT_EACH = r"""
import importlib, pkgutil, sys, traceback

package = sys.argv[1]
names = [m.name for m in pkgutil.walk_packages(importlib.import_module(package).__path__,
                                               package + ".")
         if not m.name.endswith(".__main__")]  # __main__ runs the command line
failed = []
for name in names:
    for loaded in [m for m in sys.modules if m.partition(".")[0] in ("puzzles", "pik_kernel")]:
        del sys.modules[loaded]
    try:
        importlib.import_module(name)
    except BaseException:
        failed.append(f"{name}: {traceback.format_exc(limit=-1).strip().splitlines()[-1]}")
print("\n".join(failed))
sys.exit(1 if failed else 0)
"""


@pytest.mark.parametrize("package", PACKAGES)
def test_each_module_imports_alone(package):
    done = subprocess.run([sys.executable, "-c", _IMPORT_EACH, package], capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, f"modules that do not import:\n{done.stdout}{done.stderr}"


@pytest.fixture(scope="module")
def graph() -> grimp.ImportGraph:
    # grimp reads every import statement, those inside functions too; imports under
    # ``if TYPE_CHECKING:`` never run, so they are not edges
    return grimp.build_graph(*PACKAGES, cache_dir=None, exclude_type_checking_imports=True)


def _cycle(graph: grimp.ImportGraph, package: str) -> list[str]:
    r"""One import cycle among the modules of ``package`` (empty: none)."""
    inside = {m for m in graph.modules if m.partition(".")[0] == package}
    sorter = TopologicalSorter({m: graph.find_modules_directly_imported_by(m) & inside
                                for m in inside})
    try:
        sorter.prepare()
    except CycleError as err:
        return err.args[1]
    return []


@pytest.mark.parametrize("package", PACKAGES)
def test_no_import_cycle_inside_a_package(graph, package):
    cycle = _cycle(graph, package)
    assert not cycle, f"{package} has an import cycle: {' -> '.join(cycle)}"


def test_puzzles_never_imports_pik_kernel(graph):
    chain = graph.find_shortest_chain(importer="puzzles", imported="pik_kernel",
                                      as_packages=True)
    assert chain is None, f"puzzles imports pik_kernel: {' -> '.join(chain)}"


def test_a_cycle_is_found_where_there_is_one():
    # the check above would pass vacuously if it read no edges
    graph = grimp.ImportGraph()
    for importer, imported in [("p.a", "p.b"), ("p.b", "p.c"), ("p.c", "p.a"), ("q.x", "p.a")]:
        graph.add_import(importer=importer, imported=imported)
    assert set(_cycle(graph, "p")) == {"p.a", "p.b", "p.c"} and not _cycle(graph, "q")
