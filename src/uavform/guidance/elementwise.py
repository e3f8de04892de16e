"""The few non-operator steps of the per-tick formulas, on numpy arrays or on Python floats.

A formula written with the arithmetic operators and these steps runs either on (n,) arrays
or value by value on floats, with the same floats: + - * / and sqrt are correctly rounded in
both, and the float versions of where, minimum, maximum and abs return what numpy's return
element by element (a NaN first argument is returned; of two equal arguments, signed zeros
included, np.minimum and np.maximum return the second). Small n then avoids the fixed cost
of a numpy call per step while keeping one copy of each formula. Transcendental functions
are not here: numpy's arctan2, arcsin, hypot and log10 differ from ``math``'s in the last
bit, so those stay numpy calls on whole arrays."""

from __future__ import annotations

import math

import numpy as np


class ArrayOps:
    """The steps on numpy arrays."""

    where = staticmethod(np.where)
    minimum = staticmethod(np.minimum)
    maximum = staticmethod(np.maximum)
    abs = staticmethod(np.abs)
    sqrt = staticmethod(np.sqrt)

    @staticmethod
    def square(x):
        return x * x  # np.square's floats


class FloatOps:
    """The same steps on Python floats, value for value."""

    sqrt = staticmethod(math.sqrt)  # correctly rounded, as np.sqrt; the formulas keep its argument >= 0
    abs = staticmethod(abs)

    @staticmethod
    def where(condition, a, b):
        return a if condition else b

    @staticmethod
    def minimum(a, b):
        return a if a < b or a != a else b

    @staticmethod
    def maximum(a, b):
        return a if a > b or a != a else b

    @staticmethod
    def square(x):
        return x * x


ARRAY, FLOAT = ArrayOps(), FloatOps()
