"""The package's import graph, read from its source with :mod:`ast` (nothing is imported).

A module's imports are every ``import`` / ``from ... import`` statement anywhere in its file:
at module level, inside functions (lazy imports), under ``if TYPE_CHECKING``; relative imports
are resolved against the module's package, and ``from repro.a import b`` names the submodule
``repro.a.b`` when there is one. :meth:`ImportGraph.reachable` adds, for every module reached,
its parent packages (importing ``repro.a.b`` runs ``repro/__init__.py`` and
``repro/a/__init__.py``) and what they import in turn.

Two users: the stage cache's code versions (:mod:`repro.store.cache_keys`: a stage's key covers the
source of every module its computation can reach) and the architecture tests (no import
cycles, the core's shell imports).
"""
from __future__ import annotations

import ast
import re
from pathlib import Path
from typing import Iterable, Iterator

__all__ = ["ImportGraph"]


class ImportGraph:
    """The modules of one package directory and the imports between them.

    Parameters
    ----------
    root : path-like
        The package directory (``src/repro``); its name is the package's name.
    exact : bool
        Parse every file whole (slow; the reference the fast reading is tested against).
    """

    def __init__(self, root: str | Path, *, exact: bool = False):
        self.root = Path(root)
        self.exact = exact
        self.package = self.root.name
        self._files: dict[str, Path] | None = None
        self._imports: dict[str, frozenset[str]] = {}
        self._sources: dict[str, bytes] = {}

    # ------------------------------------------------------------------ modules

    @property
    def files(self) -> dict[str, Path]:
        """Module name -> its source file (a package's is its ``__init__.py``), sorted by name."""
        if self._files is None:
            found: dict[str, Path] = {}
            for path in self.root.rglob("*.py"):
                rel = path.relative_to(self.root)
                # only directories that are packages hold importable modules
                if "__pycache__" in rel.parts or not all(
                        (self.root.joinpath(*rel.parts[:i]) / "__init__.py").is_file() for i in range(len(rel.parts))):
                    continue
                parts = rel.with_suffix("").parts
                if parts[-1] == "__init__":
                    parts = parts[:-1]
                found[".".join((self.package, *parts))] = path
            self._files = dict(sorted(found.items()))
        return self._files

    def source(self, module: str) -> bytes:
        """The module's source file as read once (an edit after that is not seen by this graph)."""
        if module not in self._sources:
            self._sources[module] = self.files[module].read_bytes()
        return self._sources[module]

    def _is_package(self, module: str) -> bool:
        return self.files[module].name == "__init__.py"

    # ------------------------------------------------------------------ edges

    def imports(self, module: str) -> frozenset[str]:
        """The package's modules that ``module``'s source imports anywhere (itself excluded).

        ``from repro.a import b`` gives ``repro.a.b`` if that is a module, else ``repro.a``;
        parent packages are not added here (see :meth:`reachable`), so the graph's cycles are
        the source's own.
        """
        if module not in self._imports:
            path = self.files[module]
            here = module if self._is_package(module) else module.rpartition(".")[0]
            targets: set[str] = set()
            for node in _import_nodes(self.source(module), str(path), exact=self.exact):
                if isinstance(node, ast.Import):
                    targets.update(alias.name for alias in node.names)
                elif isinstance(node, ast.ImportFrom):
                    base = node.module or ""
                    if node.level:
                        parts = here.split(".")
                        base = ".".join(parts[: len(parts) - node.level + 1] + ([base] if base else []))
                    for alias in node.names:
                        sub = f"{base}.{alias.name}"
                        targets.add(sub if sub in self.files else base)
                else:  # importlib.import_module("repro.x") with a literal name
                    targets.add(node.args[0].value)
            self._imports[module] = frozenset(t for t in targets if t in self.files and t != module)
        return self._imports[module]

    def graph(self) -> dict[str, frozenset[str]]:
        """Every module -> :meth:`imports`."""
        return {m: self.imports(m) for m in self.files}

    def reachable(self, modules: Iterable[str]) -> frozenset[str]:
        """``modules`` and every module their import runs: transitive imports and, for each
        module reached, its parent packages (whose ``__init__`` runs first)."""
        todo = list(modules)
        unknown = sorted(m for m in todo if m not in self.files)
        if unknown:
            raise ValueError(f"not modules of {self.root}: {unknown}")
        seen: set[str] = set()
        while todo:
            m = todo.pop()
            if m in seen:
                continue
            seen.add(m)
            parent = m.rpartition(".")[0]
            if parent:
                todo.append(parent)
            todo.extend(self.imports(m))
        return frozenset(seen)


def _literal_import(node: ast.AST) -> bool:
    """``import_module("name")`` / ``importlib.import_module("name")`` / ``__import__("name")``."""
    if not isinstance(node, ast.Call):
        return False
    f = node.func
    name = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else None
    return (name in ("import_module", "__import__") and len(node.args) >= 1
            and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str))


# An import statement begins with one of these words, at the start of a line or after ``:`` /
# ``;`` on it (``if TYPE_CHECKING: import x``, ``try: import x``); and literal import_module calls.
_KEYWORD = re.compile(rb"(?:import|from)[ \t]")
_HEAD = re.compile(rb"import[ \t]+[\w.]|from[ \t]+[\w.]+[ \t]+import\b")
_CALL = re.compile(rb"(?:import_module|__import__)\([ \t]*[\"'][\w.]+[\"'][ \t]*\)")


def _import_nodes(source: bytes, filename: str, *, exact: bool) -> Iterator[ast.AST]:
    """The import statements (and literal ``import_module`` calls) of a module's source.

    ``exact``: walk the whole file's syntax tree. Otherwise only the text that can hold an
    import is parsed (the statement from each place one can begin, through its parentheses
    and line continuations): the same statements at a sixth of the cost (the whole package's
    graph: about 0.3 s parsed whole, under 50 ms this way), and ``tests/test_import_graph.py``
    checks over the whole package that it misses none of the exact walk's. Text that looks like
    the start of an import but is not one (a docstring's line "from the cache ...") does not
    parse and is skipped; one that parses (a docstring's "import repro.x") adds an edge, which
    can only make a code version cover more.
    """
    if exact:
        yield from (n for n in ast.walk(ast.parse(source, filename))
                    if isinstance(n, (ast.Import, ast.ImportFrom)) or _literal_import(n))
        return
    snippets = []
    for match in _KEYWORD.finditer(source):
        pos = match.start()
        before = source[source.rfind(b"\n", 0, pos) + 1:pos].rstrip(b" \t")
        if (before and not before.endswith((b":", b";"))) or not _HEAD.match(source, pos):
            continue
        end = _line_end(source, pos)
        code = source[pos:end].split(b"#")[0]
        depth = code.count(b"(") - code.count(b")")
        while (depth > 0 or code.rstrip().endswith(b"\\")) and end < len(source):
            start, end = end + 1, _line_end(source, end + 1)
            code = source[start:end].split(b"#")[0]
            depth += code.count(b"(") - code.count(b")")
        snippets.append(source[pos:end].strip())
    try:  # one parse for the whole file's statements; one each only if some text was not one
        trees = [ast.parse(b"\n".join(snippets), filename)]
    except SyntaxError:
        trees = []
        for text in snippets:
            try:
                trees.append(ast.parse(text, filename))
            except SyntaxError:
                continue
    for tree in trees:
        yield from (n for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom)))
    for match in _CALL.finditer(source) if b"import_" in source or b"__import__" in source else ():
        yield from (n for n in ast.walk(ast.parse(match.group(), filename)) if _literal_import(n))


def _line_end(source: bytes, pos: int) -> int:
    end = source.find(b"\n", pos)
    return len(source) if end < 0 else end
