"""A function that returns ``np.array([e1, ..., en])`` made into one that returns the tuple ``(e1, ..., en)``.

numba makes a new array at every call of the first form: for a small right-hand side (a three-body problem,
a two-link arm) that allocation costs more than the arithmetic. The tuple form computes the same n
expressions, in the same order, and :func:`rkarm.compile_rhs` stores a tuple without an allocation, so
compiling the rewritten function gives the same numbers faster. Only the plainest case is rewritten: a
``return`` of ``numpy.array`` or ``numpy.asarray`` of a list display of exactly n entries, none of them
starred, with no argument but ``dtype=float`` or ``numpy.float64``. Anything else, or a function whose
source cannot be read or re-made exactly (a closure, default values, a lambda, a wrapper, a file edited
since the function was defined, a local name ``np``), is left as it is: the source, compiled unchanged, must
give the function's own bytecode before its rewrite is used.
"""

from __future__ import annotations

import ast
import dis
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
    if fun.__name__ == "<lambda>" or hasattr(fun, "__wrapped__"):  # inspect would read the wrapped one's source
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
    ast.increment_lineno(tree, first_line - 1)
    as_written = _made(tree, filename, fun)
    if as_written is None or not _same_code(as_written.__code__, fun.__code__):
        return None  # the source is not the function's (edited since, or compiled in another context)
    local = set(fun.__code__.co_varnames) | set(fun.__code__.co_cellvars)
    rewriter = _Rewriter(fun.__globals__, local, n)
    node.body = [rewriter.visit(stmt) for stmt in node.body]
    if not rewriter.count:
        return None
    ast.fix_missing_locations(tree)
    return _made(tree, filename, fun)


def _made(tree: ast.Module, filename: str, fun: types.FunctionType) -> types.FunctionType | None:
    """The function the one definition in ``tree`` makes in ``fun``'s module globals, or None."""
    namespace: dict[str, Any] = {}
    try:
        exec(compile(tree, filename, "exec"), fun.__globals__, namespace)  # the user's own function, re-made
    except Exception:  # anything the re-made definition raises: keep the function as it was
        return None
    made = namespace.get(fun.__name__)
    return made if isinstance(made, types.FunctionType) else None


# How a call of ``np.array`` is spelled in bytecode depends on how the module was compiled (pytest's
# assertion rewriting, for one, gives LOAD_ATTR where a plain compile gives LOAD_METHOD): these differences
# are left out of the comparison, what is computed is not.
_CALL_SPELLING = {"LOAD_METHOD": "LOAD_ATTR"}
_NOT_COMPARED = {"CACHE", "NOP", "RESUME", "PRECALL", "PUSH_NULL", "KW_NAMES", "EXTENDED_ARG"}


def _instructions(code: types.CodeType) -> list[tuple[str, Any]]:
    """The instructions of ``code`` (nested code objects in turn) as (name, argument), without the line
    numbers, the jump offsets and the spelling of a call."""
    out: list[tuple[str, Any]] = []
    for ins in dis.get_instructions(code):
        if ins.opname in _NOT_COMPARED:
            continue
        arg = ins.argval
        if isinstance(arg, types.CodeType):
            out.extend(_instructions(arg))
            arg = "<code>"
        elif "JUMP" in ins.opname or ins.opname.startswith("POP_JUMP") or ins.opname == "FOR_ITER":
            arg = None
        out.append((_CALL_SPELLING.get(ins.opname, ins.opname), (type(arg).__name__, repr(arg))))
    return out


def _same_code(a: types.CodeType, b: types.CodeType) -> bool:
    """The same computation: the same instructions on the same names and constants, whatever the lines."""
    return a.co_varnames == b.co_varnames and a.co_argcount == b.co_argcount and _instructions(a) == _instructions(b)


class _Rewriter(ast.NodeTransformer):
    """Rewrites the returns of one function body (not those of the functions or lambdas defined in it)."""

    def __init__(self, module_globals: dict[str, Any], local: set[str], n: int) -> None:
        self.globals, self.local, self.n, self.count = module_globals, local, n, 0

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
        return isinstance(expr, ast.Name) and expr.id not in self.local and self.globals.get(expr.id) is np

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
            return expr.id == "float" and "float" not in self.globals and "float" not in self.local
        return isinstance(expr, ast.Attribute) and expr.attr in ("float64", "double") and self._is_numpy(expr.value)
