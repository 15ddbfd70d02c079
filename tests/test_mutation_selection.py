"""benchmarks/mutation.py's choice of tests for a mutant: which statement coverage.py recorded a
changed line under, and whether it ran at import (where per-test contexts cannot be trusted), from
hand-checked answers on a module with decorators, continuation lines, nested functions and a class."""

from __future__ import annotations

import importlib.util
from pathlib import Path

SCRIPT = Path(__file__).resolve().parent.parent / "benchmarks" / "mutation.py"
SOURCE = '''from __future__ import annotations
import functools
X = 1 + \\
    2


@functools.lru_cache(
    maxsize=3)
def g(x: int,
      y=2) -> int:
    z = (x +
         y)
    def h(a=1):
        return a
    return z


class C:
    k = 3

    def m(self):
        return self.k
'''


def mutation():
    spec = importlib.util.spec_from_file_location("mutation_script", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_a_changed_line_maps_to_its_statement_and_import_time_is_told_apart():
    m = mutation()
    answers = {  # line: (lines coverage may have recorded it under, runs at import)
        4: ([4, 3, 3], True),       # the continuation of a module-level assignment
        8: ([8, 9, 7], True),       # a decorator's argument: the def runs at import, first line its decorator's
        10: ([10, 9, 7], True),     # a default in the signature: evaluated at import
        12: ([12, 11, 11], False),  # a continuation inside the function's body
        13: ([13, 13, 13], False),  # a nested def: its default is evaluated at each call of g
        14: ([14, 14, 14], False),
        19: ([19, 19, 19], True),   # a class body
        22: ([22, 22, 22], False),  # a method's body
    }
    for line, answer in answers.items():
        assert m.statements(SOURCE, [line]) == [answer], line


def test_only_unevaluated_annotations_count_as_equivalent():
    m = mutation()
    assert m.annotation_only(SOURCE, SOURCE.replace("x: int", "x: float").replace("-> int", "-> str"))
    assert not m.annotation_only(SOURCE, SOURCE.replace("y=2", "y=3"))
    assert not m.annotation_only(SOURCE.replace("from __future__ import annotations\n", ""),
                                 SOURCE.replace("from __future__ import annotations\n", "").replace("x: int", "x: float"))
