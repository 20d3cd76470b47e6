"""Modules named after their concepts, sized by the concept: none over MAX_CODE_LINES lines
of code. Docstrings, comments and blank lines do not count (issue 24: the old cap counted
them, 41 % of the lines, and so split concepts by size); the ceiling only catches a module
that has grown to hold more than one concept."""

import ast
import io
import tokenize
from pathlib import Path

#: The ceiling of one module, in lines of code (docstrings, comments and blanks aside).
MAX_CODE_LINES = 450
PACKAGE = Path(__file__).resolve().parents[1] / "src" / "tetherdyn"


def code_lines(text: str) -> int:
    """Lines that hold code: not blank, not only a comment, not in a docstring."""
    tree = ast.parse(text)
    doc = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(
                    getattr(body[0], "value", None), ast.Constant) and isinstance(
                    body[0].value.value, str):
                doc.update(range(body[0].lineno, body[0].end_lineno + 1))
    lines = set()
    for tok in tokenize.generate_tokens(io.StringIO(text).readline):
        if tok.type in (tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT,
                        tokenize.DEDENT, tokenize.ENDMARKER):
            continue
        lines.update(range(tok.start[0], tok.end[0] + 1))
    return len(lines - doc)


def test_code_lines_counts_code_only():
    text = ('"""Doc\n\nmore."""\n\n# a comment\nx = 1  # trailing\n\n'
            'def f():\n    """D."""\n    return x\n')
    assert code_lines(text) == 3


def test_no_module_over_the_ceiling():
    sizes = {f.relative_to(PACKAGE).as_posix(): code_lines(f.read_text())
             for f in PACKAGE.rglob("*.py")}
    assert len(sizes) > 100
    over = {name: n for name, n in sizes.items() if n > MAX_CODE_LINES}
    assert not over, over
