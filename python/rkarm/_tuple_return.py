"""A function that returns ``np.array([e1, ..., en])`` made into one that returns the tuple ``(e1, ..., en)``.

numba makes a new array at every call of the first form: for a small right-hand side (a three-body problem,
a two-link arm) that allocation costs more than the arithmetic. The tuple form computes the same n
expressions, in the same order, and :func:`rkarm.compile_rhs` stores a tuple without an allocation, so
compiling the rewritten function gives the same numbers faster. Only the plainest case is rewritten: a
``return`` of ``numpy.array`` or ``numpy.asarray`` of a list display of exactly n entries, none of them
starred, with no argument but ``dtype=float`` or ``numpy.float64``. Anything else, or a function whose
source cannot be read or re-made exactly (a closure, default values, a lambda), is left as it is.
"""

from __future__ import annotations

import ast
import inspect
import textwrap
import types
from collections.abc import Callable
from typing import Any

import numpy as np

_ARRAY_MAKERS = ("array", "asarray")


def returning_tuple(fun: Callable[..., Any], n: int) -> Callable[..., Any] | None:
    """``fun`` with each ``return np.array([e1, ..., en])`` as ``return (e1, ..., en)``, or None when
    there is nothing to rewrite or the rewrite could not be exact."""
    if not isinstance(fun, types.FunctionType) or fun.__closure__ or fun.__defaults__ or fun.__kwdefaults__:
        return None
    if fun.__name__ == "<lambda>":
        return None
    try:
        source = textwrap.dedent(inspect.getsource(fun))
        tree = ast.parse(source)
        first_line = inspect.getsourcelines(fun)[1]
        filename = inspect.getsourcefile(fun) or "<rkarm rewrite>"
    except (OSError, TypeError, SyntaxError):
        return None
    if len(tree.body) != 1 or not isinstance(tree.body[0], ast.FunctionDef) or tree.body[0].name != fun.__name__:
        return None
    node = tree.body[0]
    node.decorator_list = []  # fun is the function the decorators made
    node.returns = None  # annotations would be evaluated now, outside the module's own `from __future__`
    for arg in (*node.args.posonlyargs, *node.args.args, *node.args.kwonlyargs):
        arg.annotation = None
    rewriter = _Rewriter(fun.__globals__, n)
    node.body = [rewriter.visit(stmt) for stmt in node.body]
    if not rewriter.count:
        return None
    ast.fix_missing_locations(tree)
    ast.increment_lineno(tree, first_line - 1)
    namespace: dict[str, Any] = {}
    try:
        exec(compile(tree, filename, "exec"), fun.__globals__, namespace)  # the user's own function, re-made
    except Exception:  # anything the re-made definition raises: keep the function as it was
        return None
    made = namespace.get(fun.__name__)
    return made if isinstance(made, types.FunctionType) else None


class _Rewriter(ast.NodeTransformer):
    """Rewrites the returns of one function body (not those of the functions or lambdas defined in it)."""

    def __init__(self, module_globals: dict[str, Any], n: int) -> None:
        self.globals, self.n, self.count = module_globals, n, 0

    def visit_FunctionDef(self, node: ast.FunctionDef) -> ast.AST:
        return node  # a nested function's returns are its own

    def visit_AsyncFunctionDef(self, node: ast.AsyncFunctionDef) -> ast.AST:
        return node

    def visit_Lambda(self, node: ast.Lambda) -> ast.AST:
        return node

    def visit_Return(self, node: ast.Return) -> ast.AST:
        entries = self._entries(node.value)
        if entries is None:
            return node
        self.count += 1
        return ast.copy_location(ast.Return(value=ast.Tuple(elts=entries, ctx=ast.Load())), node)

    def _is_numpy(self, expr: ast.expr) -> bool:
        return isinstance(expr, ast.Name) and self.globals.get(expr.id) is np

    def _entries(self, value: ast.expr | None) -> list[ast.expr] | None:
        """The list display's entries of ``np.array([...])`` with n plain entries, else None."""
        if not (isinstance(value, ast.Call) and isinstance(value.func, ast.Attribute)):
            return None
        if value.func.attr not in _ARRAY_MAKERS or not self._is_numpy(value.func.value):
            return None
        if len(value.args) != 1 or not isinstance(value.args[0], ast.List):
            return None
        if not all(k.arg == "dtype" and self._is_float64(k.value) for k in value.keywords):
            return None
        entries = value.args[0].elts
        if len(entries) != self.n or any(isinstance(e, ast.Starred | ast.List | ast.Tuple) for e in entries):
            return None
        return entries

    def _is_float64(self, expr: ast.expr) -> bool:
        if isinstance(expr, ast.Name):
            return expr.id == "float" and "float" not in self.globals
        return isinstance(expr, ast.Attribute) and expr.attr in ("float64", "double") and self._is_numpy(expr.value)
