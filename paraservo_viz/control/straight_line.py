"""A tiny code generator: a value-branch-free kernel compiled once into straight-line Python.

Used for the written-out 6x6 Cholesky solve of the control law
(:mod:`paraservo_viz.control.normal_equations`): the loops over the 6x6 indices are run once on
symbolic entries, and the recorded operations become the body of one function, which then runs
on Python floats (one scenario: ~3x fewer interpreter instructions than the loops) or on arrays
(a batch), computing exactly what the kernel computes (the contract of
:mod:`paraservo_viz.core.kernels`).
"""

from __future__ import annotations

from collections.abc import Callable

from ..core.kernels import Entry


class _Symbol:
    """A symbolic entry: arithmetic on it appends one operation to ``ops`` (see :func:`straight_line`)."""

    __slots__ = ("name", "ops")

    def __init__(self, name: str, ops: list[tuple[str, str, tuple[str, ...]]]) -> None:
        self.name, self.ops = name, ops

    def _emit(self, template: str, *operands: _Symbol | float) -> _Symbol:
        name = f"v{len(self.ops)}"
        terms = [o.name if isinstance(o, _Symbol) else repr(float(o)) for o in operands]
        self.ops.append((name, template.format(*terms), tuple(o.name for o in operands if isinstance(o, _Symbol))))
        return _Symbol(name, self.ops)

    def __add__(self, o):
        return self._emit("{} + {}", self, o)  # noqa: E704

    def __radd__(self, o):
        return self._emit("{} + {}", o, self)  # noqa: E704

    def __sub__(self, o):
        return self._emit("{} - {}", self, o)  # noqa: E704

    def __rsub__(self, o):
        return self._emit("{} - {}", o, self)  # noqa: E704

    def __mul__(self, o):
        return self._emit("{} * {}", self, o)  # noqa: E704

    def __rmul__(self, o):
        return self._emit("{} * {}", o, self)  # noqa: E704

    def __truediv__(self, o):
        return self._emit("{} / {}", self, o)  # noqa: E704

    def __rtruediv__(self, o):
        return self._emit("{} / {}", o, self)  # noqa: E704

    def __neg__(self):
        return self._emit("-{}", self)  # noqa: E704


def straight_line(
    kernel: Callable[[list[Entry], Callable[[Entry], Entry]], tuple[Entry, ...]], n_inputs: int
) -> Callable[..., tuple[Entry, ...]]:
    """``kernel`` compiled, once, into one straight-line Python function ``f(sqrt, *entries)``.

    The kernel (loops over the 6x6 indices, arithmetic on entries, no branch on their values) is
    run on symbolic entries; the recorded operations, in the same order, become the body, each
    intermediate deleted after its last use (a batch's temporaries then stay few and in cache).
    The result computes exactly what the kernel computes, on Python floats (~3x fewer interpreter
    instructions than the loops: one scenario) or on arrays (a batch).
    """
    ops: list[tuple[str, str, tuple[str, ...]]] = []
    args = [_Symbol(f"a{i}", ops) for i in range(n_inputs)]
    outputs = [o.name for o in kernel(args, lambda x: x._emit("sqrt({})", x))]
    last_use = {name: i for i, (_, _, operands) in enumerate(ops) for name in operands}
    body = []
    for i, (name, expression, operands) in enumerate(ops):
        body.append(f"    {name} = {expression}")
        dead = sorted({o for o in operands if last_use[o] == i and o not in outputs})
        if dead:
            body.append(f"    del {', '.join(dead)}")
    source = (
        f"def {kernel.__name__}(sqrt, {', '.join(a.name for a in args)}):\n"
        + "\n".join(body)
        + f"\n    return ({', '.join(outputs)},)\n"
    )
    namespace: dict = {}
    exec(compile(source, f"<straight-line {kernel.__name__}>", "exec"), namespace)
    return namespace[kernel.__name__]
