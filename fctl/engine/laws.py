"""One control tick's commands for all robots: the active mode's blended vector field.

Pure numpy: measured relative states and per-robot parameters in, (v, omega) out. The laws an
automaton uses are looked up in the law registry (``fctl.registry``) once, into a ``LawTable``;
each tick, every law some robot's mode uses is evaluated over all robots, and its result counts
for the robots whose mode has it, in the term of eq. (12) its ``slot`` names. The terms are
mixed with the per-robot weights of eq. (12), so robots in different modes are handled without
branching on robots.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fctl import fast
from fctl.controllers import blend_weights
from fctl.geometry import FloatArray
from fctl.registry.laws import SLOTS, Law, LawInputs, get_law

BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]


class LawTable:
    """The laws of one automaton, with what each mode asks of them, resolved once.

    ``has`` maps each law name to a per-mode flag (the automaton's ``ParamTable.has``).
    """

    def __init__(self, has: Mapping[str, BoolArray]) -> None:
        # Laws no mode uses are left out: nothing per tick is spent on them (their parameters
        # stay in the automaton's table, where the set-point fallback reads serial's).
        self.has = {name: flags for name, flags in has.items() if flags.any()}
        self.laws: dict[str, Law] = {name: get_law(name) for name in self.has}
        self.keys = {name: [(p, f"{name}.{p}") for p in law.params] for name, law in self.laws.items()}
        # Laws that read nothing of the target keep their share when it is lost (the kernel).
        self.target_free = [name for name, law in self.laws.items() if "target" not in law.needs]
        modes = len(next(iter(has.values()))) if has else 0
        self.slot_by_mode: dict[str, BoolArray] = {s: np.zeros(modes, dtype=bool) for s in SLOTS}
        for name, law in self.laws.items():
            self.slot_by_mode[law.slot] |= self.has[name]
        # Which law's (d0, beta0) each mode reports: its parallel term's, else its serial term's,
        # else the serial law's defaults (what plots and the converged guard compare against).
        self.setpoint_keys = [("serial.d0", "serial.beta0")]
        self.setpoint_choice = np.zeros(modes, dtype=np.int64)
        for slot in ("serial", "parallel"):
            for name, law in self.laws.items():
                if law.setpoint and law.slot == slot:
                    self.setpoint_keys.append((f"{name}.d0", f"{name}.beta0"))
                    self.setpoint_choice[self.has[name]] = len(self.setpoint_keys) - 1
        # Every mode reporting the same law's set-point (one-mode missions, most others): no
        # per-robot selection at all.
        choices = set(self.setpoint_choice.tolist())
        self.uniform = self.setpoint_keys[choices.pop()] if len(choices) == 1 else None

    def active(self, mode: IntArray) -> tuple[dict[str, BoolArray], dict[str, BoolArray]]:
        """Per robot: which laws its mode has, and which slots of eq. (12) are filled."""
        has_now = {name: flags[mode] for name, flags in self.has.items()}
        slots = {s: flags[mode] for s, flags in self.slot_by_mode.items()}
        return has_now, slots

    def set_point(self, params: Mapping[str, FloatArray], mode: IntArray) -> tuple[FloatArray, FloatArray]:
        """The (d0, beta0) each robot's mode asks for."""
        if self.uniform is not None:
            return params[self.uniform[0]], params[self.uniform[1]]
        choice = self.setpoint_choice[mode]
        d0 = np.choose(choice, [params[k] for k, _ in self.setpoint_keys])
        beta0 = np.choose(choice, [params[k] for _, k in self.setpoint_keys])
        return d0, beta0

    def values(self, name: str, params: Mapping[str, FloatArray]) -> dict[str, FloatArray]:
        """One law's parameters by their own names (``k``, not ``serial.k``)."""
        return {p: params[key] for p, key in self.keys[name]}

    def command(
        self,
        x: LawInputs,
        params: Mapping[str, FloatArray],
        has_now: Mapping[str, BoolArray],
        slots: Mapping[str, BoolArray],
    ) -> tuple[FloatArray, FloatArray, BoolArray]:
        """(v, omega) per robot and a flag for robots whose active law hit its singular set.

        A law no robot's mode uses this tick is not evaluated (its weight is zero everywhere).
        """
        n = len(x.d)
        zero = np.zeros(n)
        v_slot = dict.fromkeys(SLOTS, zero)
        w_slot = dict.fromkeys(SLOTS, zero)
        singular_slot: dict[str, BoolArray | None] = dict.fromkeys(SLOTS, None)
        for name, mask in has_now.items():
            if not mask.any():
                continue
            law = self.laws[name]
            v, w, singular = law.evaluate(x, self.values(name, params))
            v_slot[law.slot] = np.where(mask, v, v_slot[law.slot])
            w_slot[law.slot] = np.where(mask, w, w_slot[law.slot])
            if singular is not None:
                prior = singular_slot[law.slot]
                flagged = mask & singular
                singular_slot[law.slot] = flagged if prior is None else prior | flagged
        if fast.ON:
            tw: Any = fast.twins
            w_a, w_s, w_p = tw.blend_weights(
                params["alpha_s"], params["beta_a"], slots["avoid"], slots["serial"], slots["parallel"], x.contour_seen
            )
            v_out = tw.mix(w_a, w_s, w_p, v_slot["avoid"], v_slot["serial"], v_slot["parallel"])
            w_out = tw.mix(w_a, w_s, w_p, w_slot["avoid"], w_slot["serial"], w_slot["parallel"])
            singular_out = np.zeros(n, dtype=bool)
            by_slot = {"avoid": w_a, "serial": w_s, "parallel": w_p}
            for s, flags in singular_slot.items():
                if flags is not None:
                    singular_out |= (by_slot[s] > 0) & flags
            return v_out, w_out, singular_out
        weights = blend_weights(
            params["alpha_s"], params["beta_a"], slots["avoid"], slots["serial"], slots["parallel"], x.contour_seen
        )
        w_by_slot = {"avoid": weights.avoid, "serial": weights.serial, "parallel": weights.parallel}
        # Terms with zero weight must not leak a non-finite value into the sum.
        pos = {s: w_by_slot[s] > 0.0 for s in SLOTS}
        v_out = _mix(pos["avoid"], weights.avoid, v_slot["avoid"], zero) + _mix(pos["serial"], weights.serial, v_slot["serial"], zero) + _mix(pos["parallel"], weights.parallel, v_slot["parallel"], zero)
        w_out = _mix(pos["avoid"], weights.avoid, w_slot["avoid"], zero) + _mix(pos["serial"], weights.serial, w_slot["serial"], zero) + _mix(pos["parallel"], weights.parallel, w_slot["parallel"], zero)
        singular_out = np.zeros(n, dtype=bool)
        for s, flags in singular_slot.items():
            if flags is not None:
                singular_out |= (w_by_slot[s] > 0) & flags
        return v_out, w_out, singular_out


def _mix(positive: BoolArray, weight: FloatArray, term: FloatArray, zero: FloatArray) -> FloatArray:
    """weight * term where weight > 0 (``positive``), 0 elsewhere, non-finite terms taken as 0.

    ``zero`` is the all-zero term of a slot no law filled: finite, so it needs no cleaning.
    """
    if term is zero:
        return np.where(positive, weight * zero, 0.0)
    return np.where(positive, weight * np.where(np.isfinite(term), term, 0.0), 0.0)
