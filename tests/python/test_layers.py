"""The layers of the Python package: the library does not import the paper's
application (``qdmp.paper``; only the command line runs it), the application
reaches the library through its public modules, and no module of it imports
one that imports it back."""

import ast
import os
import re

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


def test_the_equation_table_names_functions_that_exist():
    """docs/conventions.md maps each equation of the paper to the functions implementing it: each named function
    (`quat::exp`, `DMP::derivative`, `ForcingTable`) is defined in the C++ headers, or the path named is there."""
    root = os.path.join(os.path.dirname(__file__), "..", "..")
    text = open(os.path.join(root, "docs", "conventions.md"), encoding="utf-8").read()
    table = text.split("## Equations and the functions that implement them", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in table.splitlines() if line.startswith("| (")]
    assert len(rows) >= 15, rows
    headers = ""
    for folder in ("cpp/include", "cpp/paper"):
        for where, _, files in os.walk(os.path.join(root, folder)):
            headers += "".join(open(os.path.join(where, f), encoding="utf-8").read() for f in files if f.endswith(".hpp"))
    for row in rows:
        names = re.findall(r"`([^`]+)`", row.split("|")[3])
        assert names, row
        for name in names:
            if re.fullmatch(r"[\w/.]+\.hpp", name):
                assert os.path.exists(os.path.join(root, name)), (row, name)
                continue
            if not re.fullmatch(r"[A-Za-z_:]+", name):  # a formula quoted in the row
                continue
            owner, _, member = name.rpartition("::")
            assert re.search(rf"\b(struct|class|using)\s+{member}\b|\b{member}\s*\(", headers), (row, name)
            if owner and owner != "quat":
                assert re.search(rf"\b(struct|class)\s+{owner}\b", headers), (row, name)
