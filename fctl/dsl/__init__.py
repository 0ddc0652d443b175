"""The mission language: grammar, syntax tree, parser, formatter, checks and compiler.

Typical use::

    from fctl.dsl import compile_mission
    compiled = compile_mission(Path("missions/fig7.mission"), {"k": "0.7"})
    compiled.scenario, compiled.expectations, compiled.sweep
"""

from fctl.dsl.check import check_mission
from fctl.dsl.compile import CompiledMission, compile_automaton, compile_mission, compile_text
from fctl.dsl.diagnostics import Diagnostic
from fctl.dsl.files import check_file, format_file
from fctl.dsl.format import format_mission
from fctl.dsl.overrides import Sweep
from fctl.dsl.parse import parse_mission, read_mission

__all__ = [
    "CompiledMission",
    "Diagnostic",
    "Sweep",
    "check_file",
    "check_mission",
    "compile_automaton",
    "compile_mission",
    "compile_text",
    "format_file",
    "format_mission",
    "parse_mission",
    "read_mission",
]
