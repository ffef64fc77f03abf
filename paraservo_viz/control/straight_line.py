"""A tiny code generator: a value-branch-free kernel compiled once into straight-line Python.

Used for the written-out 6x6 Cholesky solve of the control law
(:mod:`paraservo_viz.control.normal_equations`): the loops over the 6x6 indices are run once on
symbolic entries, and the recorded operations become the body of one function, in two forms that
compute exactly what the kernel computes (the contract of :mod:`paraservo_viz.core.kernels`):

* on Python floats (one scenario: ~3x fewer interpreter instructions than the loops), and
* on equal-shape arrays (a batch), each operation a numpy ufunc writing into a row of one block
  allocated per call, rows reused once their value is dead (no allocation per operation:
  ~0.3 instead of ~0.45 us per operation on 1000 values here). A ufunc with an output argument
  gives the same IEEE result as without one, so both forms keep the same bits.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..core.kernels import Entry, FloatArray

#: Operation kind -> (Python float template, numpy ufunc name).
_KINDS = {
    "add": ("{} + {}", "add"),
    "sub": ("{} - {}", "subtract"),
    "mul": ("{} * {}", "multiply"),
    "div": ("{} / {}", "divide"),
    "neg": ("-{}", "negative"),
    "sqrt": ("sqrt({})", "sqrt"),
}

_Op = tuple[str, str, tuple["str | float", ...]]  # (result name, kind, operands: names or constants)


class _Symbol:
    """A symbolic entry: arithmetic on it appends one operation to ``ops`` (see :func:`straight_line`)."""

    __slots__ = ("name", "ops")

    def __init__(self, name: str, ops: list[_Op]) -> None:
        self.name, self.ops = name, ops

    def _emit(self, kind: str, *operands: _Symbol | float) -> _Symbol:
        name = f"v{len(self.ops)}"
        self.ops.append((name, kind, tuple(o.name if isinstance(o, _Symbol) else float(o) for o in operands)))
        return _Symbol(name, self.ops)

    def __add__(self, o):
        return self._emit("add", self, o)  # noqa: E704

    def __radd__(self, o):
        return self._emit("add", o, self)  # noqa: E704

    def __sub__(self, o):
        return self._emit("sub", self, o)  # noqa: E704

    def __rsub__(self, o):
        return self._emit("sub", o, self)  # noqa: E704

    def __mul__(self, o):
        return self._emit("mul", self, o)  # noqa: E704

    def __rmul__(self, o):
        return self._emit("mul", o, self)  # noqa: E704

    def __truediv__(self, o):
        return self._emit("div", self, o)  # noqa: E704

    def __rtruediv__(self, o):
        return self._emit("div", o, self)  # noqa: E704

    def __neg__(self):
        return self._emit("neg", self)  # noqa: E704


Kernel = Callable[[list[Entry], Callable[[Entry], Entry]], tuple[Entry, ...]]


def _trace(kernel: Kernel, n_inputs: int) -> tuple[list[_Op], list[str], dict[str, int]]:
    """The kernel's operations in order, its output names and each name's last use (op index)."""
    ops: list[_Op] = []
    args = [_Symbol(f"a{i}", ops) for i in range(n_inputs)]
    outputs = [o.name for o in kernel(args, lambda x: x._emit("sqrt", x))]
    last_use = {o: i for i, (_, _, operands) in enumerate(ops) for o in operands if isinstance(o, str)}
    return ops, outputs, last_use


def _term(o: str | float, names: dict[str, str]) -> str:
    return names.get(o, o) if isinstance(o, str) else repr(o)


def _compile(name: str, params: list[str], body: list[str], result: str, namespace: dict) -> Callable:
    """``def name(*params): body; return result`` compiled in ``namespace``."""
    source = f"def {name}({', '.join(params)}):\n" + "\n".join(body) + f"\n    return {result}\n"
    exec(compile(source, f"<straight-line {name}>", "exec"), namespace)
    return namespace[name]


def straight_line(kernel: Kernel, n_inputs: int) -> Callable[..., tuple[Entry, ...]]:
    """``kernel`` compiled, once, into one straight-line Python function ``f(sqrt, *entries)``.

    The kernel (loops over the 6x6 indices, arithmetic on entries, no branch on their values) is
    run on symbolic entries; the recorded operations, in the same order, become the body, each
    intermediate deleted after its last use. The result computes exactly what the kernel
    computes, on Python floats (~3x fewer interpreter instructions than the loops: one scenario)
    or on arrays (for a batch :func:`straight_line_arrays` is cheaper: no allocation per operation).
    """
    ops, outputs, last_use = _trace(kernel, n_inputs)
    body = []
    for i, (name, kind, operands) in enumerate(ops):
        body.append(f"    {name} = {_KINDS[kind][0].format(*(_term(o, {}) for o in operands))}")
        dead = sorted({o for o in operands if isinstance(o, str) and last_use[o] == i and o not in outputs})
        if dead:
            body.append(f"    del {', '.join(dead)}")
    params = ["sqrt"] + [f"a{i}" for i in range(n_inputs)]
    return _compile(kernel.__name__, params, body, f"({', '.join(outputs)},)", {})


def straight_line_arrays(kernel: Kernel, n_inputs: int) -> Callable[..., FloatArray]:
    """``kernel`` compiled, once, into ``g(*entries) -> (n_outputs, *shape)`` for float64 arrays of
    one shape (any strides): the kernel's outputs stacked as the rows of one array.

    The same operations in the same order as :func:`straight_line`'s (so the same bits), each a
    ufunc call ``op(x, y, out)`` into a row of one block allocated per call: the outputs in its
    first rows, in order; the intermediates in the next ones, assigned by liveness (a row is
    reused once the value in it is dead, possibly as the output of the operation reading it last,
    which elementwise ufuncs allow). The kernel's ``sqrt`` is ``np.sqrt``: nan below 0 (under
    the caller's ``np.errstate``). The function's ``block_rows`` and ``operations`` attributes
    give the block's row count and the number of operations.
    """
    ops, outputs, last_use = _trace(kernel, n_inputs)
    register = {name: k for k, name in enumerate(outputs)}
    free: list[int] = []
    count = len(outputs)
    body = []
    for i, (name, kind, operands) in enumerate(ops):
        for o in dict.fromkeys(operands):  # operands dead after this operation free their rows first
            if isinstance(o, str) and o in register and last_use[o] == i and o not in outputs:
                free.append(register[o])
        if name not in register:
            if free:
                register[name] = free.pop()
            else:
                register[name], count = count, count + 1
        names = {v: f"r{k}" for v, k in register.items()}
        terms = ", ".join(_term(o, names) for o in operands)
        body.append(f"    _{_KINDS[kind][1]}({terms}, r{register[name]})")
    head = [f"    block = _empty(({count},) + a0.shape)", f"    {', '.join(f'r{k}' for k in range(count))}, = block"]
    namespace = {f"_{u}": getattr(np, u) for _, u in _KINDS.values()} | {"_empty": np.empty}
    params = [f"a{i}" for i in range(n_inputs)]
    function = _compile(kernel.__name__, params, head + body, f"block[:{len(outputs)}]", namespace)
    function.block_rows, function.operations = count, len(ops)  # the block's size, for the tests
    return function
