"""Formation guidance laws, pluggable: the public import path for writing and flying one.

    from uavform.laws import Law, LawInput, LawOutput, get_law, register

A law is a class ``Class(scenario, params)`` called each guidance tick as ``law(inp)`` with a
:class:`LawInput` (what each UAV knows) and returning a :class:`LawOutput` (``accel`` (n, 3)
at least). A scenario picks one with ``law: {name, params}``: a built-in short name, or
``"package.module:Class"`` for a law of your own. The built-in laws:

* ``wang_xin_2013`` (:class:`WangXin2013`): the paper's optimal law (43), the default;
"""

from uavform.laws.base import (DEFAULT_LAW, Law, LawClass, LawInput, LawOutput, NoParams, build_law, get_law,
                               law_names, law_record, params_record, register, resolve, validate_params)
from uavform.laws.wang_xin_2013 import WangXin2013

__all__ = ["DEFAULT_LAW", "Law", "LawClass", "LawInput", "LawOutput", "NoParams", "WangXin2013", "build_law",
           "get_law", "law_names", "law_record", "params_record", "register", "resolve", "validate_params"]
