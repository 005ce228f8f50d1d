"""Copy the extension module's docstrings into its type stub.

The docstrings are written once, in Rust (they are what ``help()`` shows); the signatures of
``python/dobkit/_core.pyi`` are written by hand (stubtest checks them against the module). This
script puts each runtime docstring into the stub, so that editors show it too:

    python tools/stub_docs.py           rewrite the stub
    python tools/stub_docs.py --check   exit 1 when the stub's docstrings are out of date

It needs the built extension (``import dobkit._core``). Overloads, ``__new__`` and objects
without a docstring are left bare.
"""

from __future__ import annotations

import argparse
import ast
import inspect
import subprocess
import sys
from pathlib import Path
from typing import Any

STUB = Path(__file__).resolve().parent.parent / "python" / "dobkit" / "_core.pyi"


def _doc(obj: Any) -> str | None:
    doc = getattr(obj, "__doc__", None)
    if not isinstance(doc, str) or not doc.strip():
        return None
    # the default docstrings of object/type are not dobkit's
    defaults = (object, type, staticmethod, classmethod, object.__new__, object.__init__)
    if doc in {d.__doc__ for d in defaults}:
        return None
    return inspect.cleandoc(doc)


def _runtime(module: Any, path: list[str]) -> Any:
    obj = module
    for i, name in enumerate(path):
        # look properties up in the class dict: getattr on the class returns the descriptor
        # for getset descriptors too, but a parent's attribute must not stand in for a child's
        if i and isinstance(obj, type):
            if name not in obj.__dict__:
                return None
            obj = obj.__dict__[name]
            if isinstance(obj, (staticmethod, classmethod)):
                obj = obj.__func__
        else:
            obj = getattr(obj, name, None)
        if obj is None:
            return None
    return obj


def _literal(doc: str, indent: str) -> str:
    body = doc.replace("\\", "\\\\").replace('"""', '\\"\\"\\"')
    lines = body.split("\n")
    if len(lines) == 1:
        return f'{indent}"""{lines[0]}"""'
    out = [f'{indent}"""{lines[0]}']
    out += [f"{indent}{line}" if line else "" for line in lines[1:]]
    out.append(f'{indent}"""')
    return "\n".join(out)


def _strip_docstrings(text: str) -> str:
    """The stub without the docstrings this script adds (bodies back to ``...``)."""
    tree = ast.parse(text)
    lines = text.split("\n")
    cuts: list[tuple[int, int, str | None]] = []  # (first line, last line, replacement)
    for node in ast.walk(tree):
        if not isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            continue
        body = node.body
        if not (body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)):
            continue
        if not isinstance(body[0].value.value, str):
            continue
        doc = body[0]
        if len(body) == 1:
            # "def f(...) -> T:\n    '''doc'''" -> "def f(...) -> T: ..." (classes alike)
            cuts.append((doc.lineno, doc.end_lineno or doc.lineno, None))
        else:
            cuts.append((doc.lineno, doc.end_lineno or doc.lineno, ""))
    for first, last, repl in sorted(cuts, reverse=True):
        if repl is None:
            lines[first - 2] = lines[first - 2].rstrip() + " ..."
            del lines[first - 1 : last]
        else:
            del lines[first - 1 : last]
    return "\n".join(lines)


def render(text: str, module: Any) -> str:
    """The stub ``text`` with the runtime docstrings of ``module`` inserted."""
    text = _strip_docstrings(text)
    tree = ast.parse(text)
    lines = text.split("\n")
    edits: list[tuple[int, str, str]] = []  # (line of the body, kind, docstring literal)

    def visit(node: ast.AST, path: list[str]) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.ClassDef):
                obj = _runtime(module, [*path, child.name])
                doc = _doc(obj) if obj is not None else None
                first = child.body[0]
                if doc:
                    indent = " " * first.col_offset
                    if isinstance(first, ast.Expr) and first.lineno == child.lineno:
                        # "class E(Base): ..." -> a body of its own
                        edits.append((child.lineno, "class-inline", _literal(doc, "    ")))
                    else:
                        # above the first statement and its decorators
                        decorators = getattr(first, "decorator_list", [])
                        top = min([first.lineno, *(d.lineno for d in decorators)])
                        edits.append((top, "before", _literal(doc, indent)))
                visit(child, [*path, child.name])
            elif isinstance(child, ast.FunctionDef):
                names = {d.id for d in child.decorator_list if isinstance(d, ast.Name)}
                if "overload" in names or child.name == "__new__":
                    continue
                obj = _runtime(module, [*path, child.name])
                doc = _doc(obj) if obj is not None else None
                if not doc:
                    continue
                body = child.body[0]
                end = body.end_lineno or body.lineno
                indent = " " * (child.col_offset + 4)
                edits.append((end, "def", _literal(doc, indent)))

    visit(tree, [])
    # bottom up; on one line the def's own edit before a class docstring inserted above it
    order = {"def": 2, "class-inline": 1, "before": 0}
    for line, kind, literal in sorted(edits, key=lambda e: (e[0], order[e[1]]), reverse=True):
        i = line - 1
        if kind == "before":
            lines[i:i] = literal.split("\n")
        elif kind == "class-inline":
            lines[i] = lines[i].rstrip()
            assert lines[i].endswith("..."), lines[i]
            lines[i] = lines[i][: -len("...")].rstrip()
            lines[i + 1 : i + 1] = literal.split("\n")
        else:
            # "def f(...) -> T: ..." -> "def f(...) -> T:" + the docstring
            assert lines[i].rstrip().endswith("..."), lines[i]
            lines[i] = lines[i].rstrip()[: -len("...")].rstrip()
            lines[i + 1 : i + 1] = literal.split("\n")
    return _ruff_format("\n".join(lines))


def _ruff_format(text: str) -> str:
    done = subprocess.run(
        [sys.executable, "-m", "ruff", "format", "--stdin-filename", str(STUB), "-"],
        input=text,
        capture_output=True,
        text=True,
        check=True,
    )
    return done.stdout


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="only report an outdated stub")
    args = parser.parse_args(argv)
    import dobkit._core as core

    old = STUB.read_text()
    new = render(old, core)
    if args.check:
        if new != old:
            print(f"{STUB}: docstrings out of date; run python tools/stub_docs.py")
            return 1
        return 0
    STUB.write_text(new)
    return 0


if __name__ == "__main__":
    sys.exit(main())
