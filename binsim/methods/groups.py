"""Methods that share work, run as a group on one problem (:class:`binsim.methods.base.SharesWork`).

Methods whose ``shared_work_key()`` values are equal and not None form a group; any other
method is a group of its own. A group of one runs ``estimate``; a larger group runs its first
member's ``shared_work`` once and every member's ``estimate_with`` on it. Since a method's
``estimate`` is ``estimate_with`` on its own ``shared_work``, each output is the one the method
gives alone.

Time: a member's seconds are the shared work's plus its own ``estimate_with``'s, i.e. what the
method would take alone; the shared seconds count in every member's time (so the members'
seconds add up to more than the group's wall time).
"""

from __future__ import annotations

import time
from typing import Any, Callable, Hashable, Mapping

from binsim.methods.base import MethodInput, MethodOutput, as_output


def work_groups(methods: Mapping[str, Any]) -> list[tuple[str, ...]]:
    """The names of ``methods`` (name -> method) grouped by equal ``shared_work_key()``.

    Groups come in the order of their first member, members in the order given.
    """
    groups: dict[tuple[str, Hashable], list[str]] = {}
    for name, method in methods.items():
        key = _shared_work_key(method)
        groups.setdefault(("alone", name) if key is None else ("shared", key), []).append(name)
    return [tuple(names) for names in groups.values()]


def _shared_work_key(method: Any) -> Hashable:
    """The method's shared-work key; None for a method that does not share (no ``shared_work_key``)."""
    declared = getattr(method, "shared_work_key", None)
    return None if declared is None else declared()


def run_group(methods: Mapping[str, Any], problem: MethodInput) -> dict[str, tuple[MethodOutput, float]]:
    """Every method's validated output on ``problem`` and its seconds (module docstring).

    ``methods`` (name -> method) is one group of :func:`work_groups`. A method that refuses the
    problem (raises ``ValueError``, e.g. too few instances with depth) gets every pair failed
    with its message, so the run goes on and the failure is counted; a refusal of the shared
    work is every member's.
    """
    if len(methods) == 1:
        return {name: _timed_output(lambda: method.estimate(problem), name, problem)
                for name, method in methods.items()}
    start = time.perf_counter()
    try:
        shared = next(iter(methods.values())).shared_work(problem)
    except ValueError as err:
        refused = (_refused(err, problem), time.perf_counter() - start)
        return {name: refused for name in methods}
    shared_s = time.perf_counter() - start
    out = {}
    for name, method in methods.items():
        output, own_s = _timed_output(lambda: method.estimate_with(problem, shared), name, problem)
        out[name] = (output, shared_s + own_s)
    return out


def _timed_output(call: Callable[[], Any], name: str, problem: MethodInput) -> tuple[MethodOutput, float]:
    """The validated result of ``call`` (a refusal: every pair failed) and the seconds it took; a
    malformed result raises (:func:`binsim.methods.base.as_output`)."""
    start = time.perf_counter()
    try:
        result = call()
    except ValueError as err:
        return _refused(err, problem), time.perf_counter() - start
    output = as_output(result, method=name, n_instances=len(problem.masks), anchor=problem.anchor)
    return output, time.perf_counter() - start


def _refused(err: ValueError, problem: MethodInput) -> MethodOutput:
    """Every pair of ``problem`` failed with the refusal's message."""
    reason = f"{type(err).__name__}: {err}"
    return MethodOutput(poses={}, failed={j: reason for j in range(len(problem.masks)) if j != problem.anchor})
