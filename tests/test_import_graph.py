"""The package's import graph read from source: every kind of import statement, parent packages,
and the fast reading held to the exact one over the real package."""
from __future__ import annotations

from pathlib import Path

import pytest

from repro import paths
from repro.store.import_graph import ImportGraph

FILES = {
    "__init__.py": '"""The package."""\n',
    "a.py": "from pkg.b import thing\n",
    # a function-local relative import
    "b.py": "thing = 1\n\n\ndef f():\n    from . import c\n    return c\n",
    "c.py": '"""from the docs: not an import."""\nimport os\nimport pkg.sub.d as d\n',
    # a package's __init__ runs when one of its modules is imported
    "sub/__init__.py": "from .e import x\n",
    "sub/d.py": "from .. import f_mod  # a submodule named in a from-import\n",
    "sub/e.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING: from pkg import g\nx = 1\n",
    "f_mod.py": 'import importlib\n\nM = importlib.import_module("pkg.h")\n',
    "g.py": "",
    # parenthesised over lines, with a parenthesis in a comment; a backslash continuation
    "h.py": "try:\n    from pkg.sub import (\n        d,  # the (old) one\n    )\nexcept ImportError:\n"
            "    pass\nimport pkg.k, \\\n    pkg.m\n",
    "k.py": "", "m.py": "",
    "lonely.py": "import pkg.a\n",
    "scripts/tool.py": "import pkg.lonely\n",  # not a package (no __init__.py): not a module
}


@pytest.fixture
def package(tmp_path) -> Path:
    root = tmp_path / "pkg"
    for rel, text in FILES.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text)
    return root


@pytest.mark.parametrize("exact", [True, False], ids=["exact", "fast"])
def test_every_kind_of_import_is_an_edge(package, exact):
    g = ImportGraph(package, exact=exact)
    assert "pkg.scripts.tool" not in g.files and set(g.files) >= {"pkg", "pkg.sub", "pkg.sub.d"}
    assert g.imports("pkg.a") == {"pkg.b"}
    assert g.imports("pkg.b") == {"pkg.c"}  # from . import c, inside a function
    assert g.imports("pkg.c") == {"pkg.sub.d"}  # os is not the package's
    assert g.imports("pkg.sub") == {"pkg.sub.e"}
    assert g.imports("pkg.sub.d") == {"pkg.f_mod"}
    assert g.imports("pkg.sub.e") == {"pkg.g"}
    assert g.imports("pkg.f_mod") == {"pkg.h"}
    assert g.imports("pkg.h") == {"pkg.sub.d", "pkg.k", "pkg.m"}
    # parents' __init__ are reached too, and what they import
    assert g.reachable(["pkg.a"]) == {"pkg", "pkg.a", "pkg.b", "pkg.c", "pkg.sub", "pkg.sub.d", "pkg.sub.e",
                                      "pkg.f_mod", "pkg.g", "pkg.h", "pkg.k", "pkg.m"}
    assert g.reachable(["pkg.g"]) == {"pkg", "pkg.g"}
    with pytest.raises(ValueError, match="not modules"):
        g.reachable(["pkg.nope"])


def test_the_fast_reading_finds_every_import_the_exact_parse_finds_in_the_package():
    exact = ImportGraph(paths.package_dir(), exact=True).graph()
    fast = ImportGraph(paths.package_dir()).graph()
    assert set(fast) == set(exact) and len(exact) > 100
    missed = {m: sorted(exact[m] - fast[m]) for m in exact if exact[m] - fast[m]}
    assert not missed, f"the fast reading misses imports: {missed}"
