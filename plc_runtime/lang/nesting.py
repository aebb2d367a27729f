"""How deep programs may nest, and the one check of it every front end's syntax tree goes through.

The parser, checker and code generator walk nested constructs recursively, and the generated
Python has limits of its own (200 nested parentheses, 100 indentation levels, 20 nested loops), so
a program nested deeper than the limits here is refused with a located error instead of failing
inside the compiler. The ST and ladder parsers count their own nesting as they go (they recurse
while reading); `too_deep` walks a finished tree without recursion, for trees built by loops
(`a + b + c + ...` is a tree as deep as it is long, and so are long rungs and FBD chains).
"""

from __future__ import annotations

from plc_runtime.lang import ast
from plc_runtime.lang.diagnostics import Span

MAX_EXPRESSION_DEPTH = 100  # each level may take up to two of Python's 200 nested parentheses
MAX_BLOCK_DEPTH = 64  # IF, CASE and loops inside each other (Python: 100 indentation levels)
MAX_LOOP_DEPTH = 16  # FOR, WHILE and REPEAT inside each other (Python: 20 nested blocks)

EXPRESSIONS = f"expressions nested deeper than {MAX_EXPRESSION_DEPTH} levels"
BLOCKS = f"statements nested deeper than {MAX_BLOCK_DEPTH} levels (IF, CASE, FOR, WHILE, REPEAT)"
LOOPS = f"loops nested deeper than {MAX_LOOP_DEPTH} levels (FOR, WHILE, REPEAT)"

_BLOCK = (ast.If, ast.Case, ast.For, ast.While, ast.Repeat)
_LOOP = (ast.For, ast.While, ast.Repeat)


def too_deep(root: object) -> tuple[Span, str] | None:
    """The first place (in source order) where `root`, a POU or any other part of a syntax tree,
    nests past a limit, with the message; None when it does not."""
    stack: list[tuple[object, int, int, int]] = [(root, 0, 0, 0)]
    while stack:
        node, exprs, blocks, loops = stack.pop()
        if isinstance(node, list | tuple):
            stack.extend((child, exprs, blocks, loops) for child in reversed(node))
            continue
        if type(node).__module__ != ast.__name__:
            continue
        if isinstance(node, ast.Expr):
            exprs += 1
            if exprs > MAX_EXPRESSION_DEPTH:
                return node.span, EXPRESSIONS
        elif isinstance(node, _BLOCK):
            blocks += 1
            loops += isinstance(node, _LOOP)
            if blocks > MAX_BLOCK_DEPTH:
                return node.span, BLOCKS
            if loops > MAX_LOOP_DEPTH:
                return node.span, LOOPS
        children = [v for k, v in vars(node).items() if k not in ("ty", "ref", "span")]
        stack.extend((child, exprs, blocks, loops) for child in reversed(children))
    return None
