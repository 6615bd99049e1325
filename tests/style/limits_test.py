#!/usr/bin/env python3
"""The size limits of the source: no C++ or Python function over 60 lines and no file over 400, outside TABLES.

The source is renderer/, experiments/, app/, benchmarks/, python/, analysis/ and the scripts of configs/ and
experiments/ (tests/ is not: a test file is a list of cases). A Python function's lines are its ast node's,
decorators aside; a C++ function's run from the first line of its declaration to its closing brace, found by
matching braces in the source with its comments, string and character literals and preprocessor lines removed:
a brace opens a function where the text before it at namespace or class scope ends in a parameter list (with
const, noexcept, override, a trailing return type or a constructor's initializer list after it) and is not an
initializer (`= {`). Lambdas and local classes count toward the function that holds them.

TABLES names what may exceed a limit, each for being a table (one entry per line of data), with why.
PENDING names what exceeds one today and is being split (the architecture issue); an entry that no longer
exceeds its limit fails the test too, so the list only shrinks. Usage: limits_test.py SOURCE_DIR.
"""
import ast
import os
import re
import sys

FUNCTION_LINES, FILE_LINES = 60, 400
ROOTS = ("renderer", "experiments", "app", "benchmarks", "python", "analysis", "configs")
EXTENSIONS = (".cpp", ".h", ".py")
TABLES = {
    "experiments/columns.cpp": "run_columns(): the runs.csv schema, an entry per column (name, meaning, kind, value)",
}
PENDING = set()


def sources(root):
    for top in ROOTS:
        for folder, dirs, files in os.walk(os.path.join(root, top)):
            dirs[:] = sorted(d for d in dirs if d != "__pycache__")
            for f in sorted(files):
                if f.endswith(EXTENSIONS):
                    path = os.path.join(folder, f)
                    yield os.path.relpath(path, root), path


def python_functions(text):
    """(name, first line, lines) of every function and method."""
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield node.name, node.lineno, node.end_lineno - node.lineno + 1


RAW_STRING = re.compile(r'R"([^(\s]*)\((.*?)\)\1"', re.S)
TOKENS = re.compile(r'//[^\n]*|/\*.*?\*/|"(?:\\.|[^"\\\n])*"|\'(?:\\.|[^\'\\\n]){1,4}\'', re.S)


def blank(match):
    """A literal or comment as spaces, its newlines kept (so that line numbers stay)."""
    return re.sub(r"[^\n]", " ", match.group(0))


def cpp_code(text):
    """The source with comments, literals and preprocessor lines blanked."""
    text = RAW_STRING.sub(blank, text)
    text = TOKENS.sub(blank, text)
    return re.sub(r"(?m)^[ \t]*#.*$", lambda m: " " * len(m.group(0)), text)


SCOPE = re.compile(r"(namespace|struct|class|union|enum)\b")
FUNCTION_HEAD = re.compile(r"\)\s*(const|noexcept|override|final|mutable|&|&&|->[^{;]*|\s)*\s*$|\)\s*:\s*[^;]*$", re.S)


def cpp_functions(text):
    """(name, first line, lines) of every function defined at namespace or class scope."""
    code = cpp_code(text)
    stack, head_start, out = [], 0, []
    for i, ch in enumerate(code):
        if ch in ";}" or (ch == "{" and stack and stack[-1][0] == "function"):
            if ch == "}" and stack:
                kind, start, name = stack.pop()
                if kind == "function" and (not stack or stack[-1][0] != "function"):
                    first = code.count("\n", 0, start) + 1
                    out.append((name, first, code.count("\n", 0, i) + 2 - first))
            elif ch == "{":
                stack.append(("block", i, ""))
            if not stack or stack[-1][0] != "function":
                head_start = i + 1
            continue
        if ch != "{":
            continue
        if stack and stack[-1][0] in ("function", "block", "init"):
            stack.append(("block", i, ""))
            continue
        head = code[head_start:i]
        start = head_start + len(head) - len(head.lstrip())
        declared = re.sub(r"^template\s*<.*?>\s*", "", head.strip(), flags=re.S)
        if SCOPE.match(declared) and "(" not in declared:
            stack.append(("scope", start, ""))
        elif "=" not in re.sub(r"operator\s*\S+|\([^()]*\)", "", head) and FUNCTION_HEAD.search(head):
            name = re.findall(r"([~\w:]+|operator\s*[^\s(]+)\s*\(", head)
            stack.append(("function", start, name[0] if name else "?"))
        else:
            stack.append(("init", start, ""))
        head_start = i + 1
    return out


def main(root):
    problems, seen = [], set()
    for rel, path in sources(root):
        text = open(path, encoding="utf-8").read()
        lines = text.count("\n")
        over = []
        if lines > FILE_LINES:
            over.append(f"{rel}: {lines} lines (the limit is {FILE_LINES})")
        functions = python_functions(text) if rel.endswith(".py") else cpp_functions(text)
        over += [f"{rel}:{first}: {name} is {n} lines (the limit is {FUNCTION_LINES})"
                 for name, first, n in functions if n > FUNCTION_LINES]
        if over and rel not in TABLES and rel not in PENDING:
            problems += over
        if rel in PENDING:
            seen.add(rel)
            if not over:
                problems.append(f"{rel}: within the limits now: take it off PENDING")
            else:
                print(f"pending: {len(over)} over the limits in {rel}")
    problems += [f"{rel}: on PENDING but not a source file" for rel in sorted(PENDING - seen)]
    for p in problems:
        print(p)
    print(f"limits: {len(problems)} problems (functions <= {FUNCTION_LINES} lines, files <= {FILE_LINES}; "
          f"{len(TABLES)} tables, {len(PENDING)} files pending)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
