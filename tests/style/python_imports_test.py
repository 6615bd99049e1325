#!/usr/bin/env python3
"""No import circle between the Python packages: python/pathlab imports analysis/ (the code behind `pathlab
check`, `plot`, ...), so no module of analysis/ may import pathlab; the facts the two share come from the binary
(`pathlab catalog --json`, analysis/catalog.py). Every import statement of analysis/, at any depth (a function's
lazy import included), is read with ast. Usage: python_imports_test.py SOURCE_DIR."""
import ast
import os
import sys


def imported(tree):
    """The top-level package of every absolute import in a module."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.module.split(".")[0]


def main(root):
    problems, modules = [], 0
    for folder, dirs, files in os.walk(os.path.join(root, "analysis")):
        dirs[:] = sorted(d for d in dirs if d != "__pycache__")
        for f in sorted(files):
            if f.endswith(".py"):
                path = os.path.join(folder, f)
                modules += 1
                if "pathlab" in set(imported(ast.parse(open(path).read()))):
                    problems.append(f"{os.path.relpath(path, root)}: imports pathlab, which imports analysis/")
    print("\n".join(problems + [f"python imports: {modules} modules of analysis/, {len(problems)} import pathlab"]))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
