"""The layers of the Python package: the library does not import the paper's
application (``qdmp.paper``; only the command line runs it), the application
reaches the library through its public modules, and no module of it imports
one that imports it back."""

import ast
import os

PACKAGE = os.path.join(os.path.dirname(__file__), "..", "..", "python", "qdmp")


def _imports(path):
    """The modules a file imports, as absolute names below qdmp (relative ones resolved)."""
    tree = ast.parse(open(path, encoding="utf-8").read())
    here = ["qdmp"] + (["paper"] if os.path.basename(os.path.dirname(path)) == "paper" else [])
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            base = here[: len(here) - node.level + 1] if node.level else []
            name = ".".join(base + ([node.module] if node.module else []))
            found.add(name)
            if not node.module:
                found.update(f"{name}.{alias.name}" for alias in node.names)
        elif isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
    return {n for n in found if n == "qdmp" or n.startswith("qdmp.")}


def test_the_library_does_not_import_the_papers_application():
    for name in os.listdir(PACKAGE):
        if name.endswith(".py") and name != "cli.py":
            uses = _imports(os.path.join(PACKAGE, name))
            assert not any(u.startswith("qdmp.paper") for u in uses), (name, uses)


def test_the_application_uses_the_librarys_public_modules_and_has_no_import_circle():
    paper = os.path.join(PACKAGE, "paper")
    graph = {}
    for name in os.listdir(paper):
        if name.endswith(".py"):
            uses = _imports(os.path.join(paper, name))
            private = [u for u in uses if u.startswith("qdmp._") and u != "qdmp._files"]  # the safe writer
            assert not private, (name, private)
            graph[f"qdmp.paper.{name[:-3]}"] = {u for u in uses if u.startswith("qdmp.paper.")}

    def reaches(start, goal, seen=()):
        return any(n == goal or (n not in seen and reaches(n, goal, seen + (n,))) for n in graph.get(start, ()))

    for module in graph:
        if module != "qdmp.paper.__init__":
            assert not reaches(module, module), f"{module} imports itself back"
