"""Text dumps of compiled automata, stable across runs: the golden files of tests/golden/."""

from __future__ import annotations

from fctl.automaton import model


def dump_automaton(automaton: model.HybridAutomaton) -> str:
    """One line per mode and per edge, parameters in model order, numbers with repr."""
    lines = [
        f"initial {automaton.initial}",
        f"hop_delay {automaton.hop_delay!r} default_dwell {automaton.default_dwell!r} "
        f"zeno {automaton.zeno_max_switches} in {automaton.zeno_window!r}",
    ]
    for mode in automaton.modes:
        flags = " final" if mode.final else ""
        lines.append(f"mode {mode.name}: dwell {mode.min_dwell!r}{flags}")
        if len(mode.terms) > 1:
            lines.append(f"  alpha_s {_value(mode.alpha_s)} beta_a {_value(mode.beta_a)}")
        for term in mode.terms:
            params = " ".join(f"{k}={_value(v)}" for k, v in term.params)
            lines.append(f"  {term.behaviour} {params}")
    for edge in automaton.edges:
        lines.append(
            f"edge {edge.source} -> {edge.target} priority {edge.priority} label {edge.label!r}"
        )
        lines.append(f"  {_guard(edge.guard)}")
    return "\n".join(lines) + "\n"


def _value(v: model.Value) -> str:
    if isinstance(v, model.Ramp):
        return f"ramp({v.start!r}, {v.end!r}, {v.duration!r})"
    return repr(v)


def _guard(g: model.Guard) -> str:
    if isinstance(g, model.Event):
        return (
            f"{g.kind}(value={g.value!r}, duration={g.duration!r}, scope={g.scope}, "
            f"hysteresis={g.hysteresis!r}" + (f", field={g.field}" if g.field else "") + ")"
        )
    if isinstance(g, model.Not):
        return f"not({_guard(g.part)})"
    name = "and" if isinstance(g, model.And) else "or"
    return f"{name}(" + ", ".join(_guard(p) for p in g.parts) + ")"
