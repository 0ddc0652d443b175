"""One control tick's commands for all robots: the active mode's blended vector field.

Pure numpy: measured relative states and per-robot parameters in, (v, omega) out. The laws an
automaton uses are looked up in the law registry (``fctl.registry``) once, into a ``LawTable``;
each tick, every law some robot's mode uses is evaluated over all robots, and its result counts
for the robots whose mode has it, in the term of eq. (12) its ``slot`` names. The terms are
mixed with the per-robot weights of eq. (12), so robots in different modes are handled without
branching on robots.

A user's law (one not shipped in ``fctl.controllers``) runs under three rules the built-in
laws do not need (their outputs stay bit-identical): it reads read-only views of the readings;
whatever it raises (``SystemExit`` included) becomes a ``UserCodeError`` naming the law, its
file and the time; and a NaN or infinite v or omega for a robot whose command it decides (a
follower, in the law's mode, with a nonzero share of eq. (12)) becomes a ``NonFiniteCommand``:
the kernel logs a ``numeric`` event for each such robot and the run fails. Huge finite
commands are left to the actuator limits (``fctl.controllers.saturate``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fctl import fast
from fctl.controllers import blend_weights
from fctl.controllers.compiled import OPCODES, PARAMS
from fctl.controllers.serial import MIN_COS_BETA, MIN_DISTANCE
from fctl.geometry import FloatArray
from fctl.registry.commands import to_drive
from fctl.registry.drives import DriveGroup
from fctl.registry.laws import SLOTS, Law, LawInputs, get_law, read_only_inputs
from fctl.registry.usercode import UserCodeError, call_user, read_only

BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]
SetPoint = Callable[[Mapping[str, FloatArray]], tuple[FloatArray, FloatArray]]


class NonFiniteCommand(UserCodeError):
    """A user's law gave NaN or inf as a command of robots it drives (0-based ``robots``)."""

    def __init__(self, law: Law, t: float, robots: list[int], v: FloatArray, omega: FloatArray) -> None:
        first = robots[0]
        a, b = self.outputs = law.outputs  # (v, omega), or a velocity law's (vx, vy)
        values = f"{a} = {float(v[first])!r}, {b} = {float(omega[first])!r}"
        whom = (
            f"robot {first + 1} ({values})" if len(robots) == 1
            else f"robots {', '.join(str(i + 1) for i in robots)} (robot {first + 1}: {values})"
        )  # fmt: skip
        super().__init__(
            f"law {law.name!r} ({law.origin}) returned a non-finite command at t = {t:g} s for {whom}; "
            "the run stops: a law must return finite commands for the robots it drives"
        )
        self.law = law.name
        self.t = t
        self.robots = robots
        self.values = [(float(v[i]), float(omega[i])) for i in robots]

    def events(self) -> list[dict[str, Any]]:
        """One ``numeric`` event per robot, as events.jsonl logs them."""
        a, b = self.outputs
        return [
            {"t": self.t, "robot": i + 1, "kind": "numeric", "law": self.law,
             "detail": f"law {self.law!r} returned a non-finite command ({a} = {v!r}, {b} = {w!r}); the run stops"}
            for i, (v, w) in zip(self.robots, self.values, strict=True)
        ]  # fmt: skip


class LawTable:
    """The laws of one automaton, with what each mode asks of them, resolved once.

    ``has`` maps each law name to a per-mode flag (the automaton's ``ParamTable.has``).
    """

    def __init__(
        self, has: Mapping[str, BoolArray], drives: BoolArray | None = None, groups: Sequence[DriveGroup] = ()
    ) -> None:
        # Laws no mode uses are left out: nothing per tick is spent on them (their parameters
        # stay in the automaton's table, where the set-point fallback reads serial's).
        self.has = {name: flags for name, flags in has.items() if flags.any()}
        self.laws: dict[str, Law] = {name: get_law(name) for name in self.has}
        self.user = any(not law.builtin for law in self.laws.values())
        # The robots whose commands the laws decide (the followers; None: all). A leader's row
        # is replaced by its reference, so a user law's value there is never checked.
        self.drives = drives
        # Each robot's drive, which maps a velocity law's (vx, vy) to its command.
        self.groups = tuple(groups)
        self.velocity = [name for name, law in self.laws.items() if law.output == "velocity"]
        self.keys = {name: [(p, f"{name}.{p}") for p in law.params] for name, law in self.laws.items()}
        # Laws that read nothing of the target keep their share when it is lost (the kernel).
        self.target_free = [name for name, law in self.laws.items() if "target" not in law.needs]
        modes = len(next(iter(has.values()))) if has else 0
        self.slot_by_mode: dict[str, BoolArray] = {s: np.zeros(modes, dtype=bool) for s in SLOTS}
        for name, law in self.laws.items():
            self.slot_by_mode[law.slot] |= self.has[name]
        # Which set-point each mode's formation error is measured against: its parallel term's,
        # else its serial term's (a set-point law's d0 and beta0, a law's own error measure, or
        # NaN for a law without one), else the mission's serial d0 and beta0 (what plots and
        # the converged guard compare against).
        self.setpoints: list[SetPoint] = [KeyedSetPoint("serial")]
        self.setpoint_choice = np.zeros(modes, dtype=np.int64)
        for slot in ("serial", "parallel"):
            for name, law in self.laws.items():
                source = self._setpoint_of(name, law) if law.slot == slot else None
                if source is not None:
                    self.setpoints.append(source)
                    self.setpoint_choice[self.has[name]] = len(self.setpoints) - 1
        # Every mode reporting the same law's set-point (one-mode missions, most others): no
        # per-robot selection at all.
        choices = set(self.setpoint_choice.tolist())
        self.uniform = self.setpoints[choices.pop()] if len(choices) == 1 else None
        # The last tick's flags (active) and weights (weights), reused while nothing changed.
        self._active: tuple[bytes, dict[str, BoolArray], dict[str, BoolArray], list[tuple[str, BoolArray, bool]]] | None = None
        self._weights: tuple[Any, ...] | None = None
        self._share: tuple[Any, dict[str, BoolArray], dict[str, FloatArray]] | None = None
        self._choice: tuple[bytes, IntArray, SetPoint | None] | None = None  # set_point's, by modes
        # Every law has a compiled twin: with the twins on, ``compiled_command`` is the command.
        self.compiled = bool(self.laws) and all(law.compilable for law in self.laws.values())
        self._plan: tuple[Any, NDArray[np.int64], BoolArray] | None = None  # compiled_command's, by has_now
        self._decide: Any = None  # fctl.fast.decide, once imported
        self._stack_keys = [f"{name}.{p}" for name in OPCODES if name in self.laws for p in PARAMS[name]]
        self._stack: tuple[list[int], list[FloatArray], list[FloatArray], Mapping[str, FloatArray]] | None = None  # _stacked's

    def _setpoint_of(self, name: str, law: Law) -> SetPoint | None:
        """The set-point a law's robots are measured against; None: the mission's."""
        if law.setpoint:
            return KeyedSetPoint(name)
        if law.error is None:
            return _no_setpoint
        measure = law.error
        if measure == "mission" or not callable(measure):
            return None

        def own(params: Mapping[str, FloatArray]) -> tuple[FloatArray, FloatArray]:
            n = len(params["alpha_s"])
            out = call_user(law, "the error measure", None, lambda: measure(self.values(name, params)))
            if not isinstance(out, tuple) or len(out) != 2:
                raise UserCodeError(f"the error measure of law {law.name!r} ({law.origin}) must return (d0, beta0)")
            return _per_robot_float(out[0], n, law, "d0"), _per_robot_float(out[1], n, law, "beta0")

        return own

    def active(self, mode: IntArray) -> tuple[dict[str, BoolArray], dict[str, BoolArray]]:
        """Per robot: which laws its mode has, and which slots of eq. (12) are filled
        (read-only arrays; the same objects from tick to tick until some robot switches)."""
        key = mode.tobytes()
        if self._active is not None and self._active[0] == key:
            return self._active[1], self._active[2]
        has_now = {name: flags[mode] for name, flags in self.has.items()}
        slots = {s: flags[mode] for s, flags in self.slot_by_mode.items()}
        for flags in (*has_now.values(), *slots.values()):
            flags.flags.writeable = False
        self._active = (key, has_now, slots, _live(has_now))
        return has_now, slots

    def _live(self, has_now: Mapping[str, BoolArray]) -> list[tuple[str, BoolArray, bool]]:
        """The laws some robot's mode has, each with whether every robot's has it
        (``active``'s own list for its own flags)."""
        if self._active is not None and has_now is self._active[1]:
            return self._active[3]
        return _live(has_now)

    def weights(
        self, params: Mapping[str, FloatArray], slots: Mapping[str, BoolArray], contour_seen: BoolArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Eq. (12)'s (avoid, serial, parallel) weights per robot (read-only). They change only
        when a robot switches (its parameters and slots are new objects then) or a contour
        comes into or out of sight, so most ticks reuse the last ones."""
        alpha_s, beta_a = params["alpha_s"], params["beta_a"]
        seen = contour_seen.tobytes()
        last = self._weights
        if last is not None and last[0] is alpha_s and last[1] is beta_a and last[2] is slots and last[3] == seen:
            return last[4]
        if fast.ON:
            tw: Any = fast.twins
            out = tw.blend_weights(alpha_s, beta_a, slots["avoid"], slots["serial"], slots["parallel"], contour_seen)
        else:
            w = blend_weights(alpha_s, beta_a, slots["avoid"], slots["serial"], slots["parallel"], contour_seen)
            out = (w.avoid, w.serial, w.parallel)
        for array in out:
            array.flags.writeable = False
        if not alpha_s.flags.writeable and not beta_a.flags.writeable:  # the automaton's, kept while unchanged
            self._weights = (alpha_s, beta_a, slots, seen, out)
        return out  # type: ignore[no-any-return]

    def set_point(self, params: Mapping[str, FloatArray], mode: IntArray) -> tuple[FloatArray, FloatArray]:
        """The (d0, beta0) each robot's mode asks for."""
        if self.uniform is not None:
            return self.uniform(params)
        key = mode.tobytes()
        if self._choice is None or self._choice[0] != key:
            choice = self.setpoint_choice[mode]
            sources = set(choice.tolist())
            self._choice = (key, choice, self.setpoints[sources.pop()] if len(sources) == 1 else None)
        _, choice, only = self._choice
        if only is not None:  # every robot's mode reports one law's set-point now: np.choose would copy it
            return only(params)
        pairs = [source(params) for source in self.setpoints]
        d0 = np.choose(choice, [d0 for d0, _ in pairs])
        beta0 = np.choose(choice, [beta0 for _, beta0 in pairs])
        return d0, beta0

    def values(self, name: str, params: Mapping[str, FloatArray]) -> dict[str, FloatArray]:
        """One law's parameters by their own names (``k``, not ``serial.k``)."""
        return {p: params[key] for p, key in self.keys[name]}

    def evaluate(
        self, name: str, x: LawInputs, params: Mapping[str, FloatArray], user_x: LawInputs | None = None
    ) -> tuple[FloatArray, FloatArray, BoolArray | None]:
        """One law's commands over all robots; a user's law reads ``user_x`` (read-only views
        of ``x``, made here when not given) and its exceptions are reported as its own."""
        law = self.laws[name]
        values = self.values(name, params)
        if law.builtin:
            return law.evaluate(x, values)
        values = {p: read_only(v) for p, v in values.items()}  # as its readings: never written back
        mine = user_x if user_x is not None else read_only_inputs(x)
        return call_user(law, "the command", x.t, lambda: law.evaluate(mine, values))  # type: ignore[no-any-return]

    def to_drive(
        self, name: str, vx: FloatArray, vy: FloatArray, heading: FloatArray | None
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """A velocity law's (vx, vy) as every robot's drive command (v, omega, vy)."""
        return to_drive(self.groups, vx, vy, heading, self.laws[name].frame)

    def require_finite(
        self, name: str, t: float, counts: BoolArray, v: FloatArray, omega: FloatArray
    ) -> None:
        """Raise NonFiniteCommand when a user's law gave NaN or inf to a robot in ``counts``."""
        law = self.laws[name]
        if law.builtin:
            return  # the paper's laws flag their singular sets themselves (numeric events)
        bad = counts & ~(np.isfinite(v) & np.isfinite(omega))
        if bad.any():
            raise NonFiniteCommand(law, t, np.flatnonzero(bad).tolist(), v, omega)

    def command(
        self,
        x: LawInputs,
        params: Mapping[str, FloatArray],
        has_now: Mapping[str, BoolArray],
        slots: Mapping[str, BoolArray],
        heading: FloatArray | None = None,
    ) -> tuple[FloatArray, FloatArray, FloatArray | None, BoolArray]:
        """(v, omega, vy) per robot and a flag for robots whose active law hit its singular set.

        ``vy`` is None when no law of the table is a velocity law (no robot is asked to move
        sideways); otherwise each velocity law's (vx, vy) is first mapped to every robot's
        drive command (``fctl.registry.commands.to_drive``; ``heading``: the robots' headings,
        for world-frame laws) and then blended like a unicycle law's, term by term: eq. (12)
        mixes drive commands, whatever command each law gave.

        A law no robot's mode uses this tick is not evaluated (its weight is zero everywhere).
        """
        n = len(x.d)
        zero = np.zeros(n)
        v_slot = dict.fromkeys(SLOTS, zero)
        w_slot = dict.fromkeys(SLOTS, zero)
        vy_slot = dict.fromkeys(SLOTS, zero)
        singular_slot: dict[str, BoolArray | None] = dict.fromkeys(SLOTS, None)
        user_x = read_only_inputs(x) if self.user else None  # once a tick, for every user law
        user_terms: list[tuple[str, BoolArray, FloatArray, FloatArray]] = []
        for name, mask, everyone in self._live(has_now):
            law = self.laws[name]
            v, w, singular = self.evaluate(name, x, params, user_x)
            if not law.builtin:
                user_terms.append((name, mask, v, w))
            if law.output == "velocity":
                v, w, vy = self.to_drive(name, v, w, heading)
                vy_slot[law.slot] = vy if everyone else np.where(mask, vy, vy_slot[law.slot])
            # Every robot's mode has the law (most ticks of most runs): its values are the
            # slot's as they are, which np.where would copy bit for bit.
            v_slot[law.slot] = v if everyone else np.where(mask, v, v_slot[law.slot])
            w_slot[law.slot] = w if everyone else np.where(mask, w, w_slot[law.slot])
            if singular is not None:
                prior = singular_slot[law.slot]
                flagged = singular if everyone else mask & singular
                singular_slot[law.slot] = flagged if prior is None else prior | flagged
        lateral = bool(self.velocity)
        weights = self.weights(params, slots, x.contour_seen)
        w_a, w_s, w_p = weights
        w_by_slot = {"avoid": w_a, "serial": w_s, "parallel": w_p}
        self._check_user_terms(x.t, user_terms, w_by_slot)
        if fast.ON:  # (v, omega) and the singular flags in one compiled loop
            tw: Any = fast.twins
            unflagged = np.zeros(n, dtype=bool)
            f_a, f_s, f_p = (unflagged if singular_slot[slot] is None else singular_slot[slot] for slot in SLOTS)
            v_out, w_out, singular_out = tw.blend(
                w_a, w_s, w_p, v_slot["avoid"], v_slot["serial"], v_slot["parallel"],
                w_slot["avoid"], w_slot["serial"], w_slot["parallel"], f_a, f_s, f_p,
            )  # fmt: skip
            vy_out = tw.mix(w_a, w_s, w_p, vy_slot["avoid"], vy_slot["serial"], vy_slot["parallel"]) if lateral else None
            return v_out, w_out, vy_out, singular_out

        positive, unfilled = self._shares(weights, n)
        # Terms with zero weight must not leak a non-finite value into the sum; a slot no
        # law filled adds its (cached) weighted zero.
        def blended(term: Mapping[Any, FloatArray]) -> FloatArray:
            a, s, p = (
                unfilled[slot] if term[slot] is zero else _mix(positive[slot], w_by_slot[slot], term[slot])
                for slot in SLOTS
            )
            return a + s + p  # type: ignore[no-any-return]

        v_out, w_out = blended(v_slot), blended(w_slot)
        vy_out = blended(vy_slot) if lateral else None
        singular_out = np.zeros(n, dtype=bool)
        for slot, flags in singular_slot.items():
            if flags is not None:
                singular_out |= positive[slot] & flags
        return v_out, w_out, vy_out, singular_out

    def compiled_command(
        self, x: LawInputs, params: Mapping[str, FloatArray], has_now: Mapping[str, BoolArray], slots: Mapping[str, BoolArray], aimed: BoolArray
    ) -> tuple[FloatArray, FloatArray, BoolArray]:
        """``command``'s (v, omega) and its singular flags & ``aimed``, in one compiled call
        (``fctl.fast.decide``); for a table of compilable laws, with the twins on."""
        decide = self._decide
        if decide is None:
            from fctl.fast import decide  # numba: only once the twins are in use

            self._decide = decide
        last = self._plan
        if last is None or last[0] is not has_now:
            live = np.zeros(len(OPCODES), dtype=np.int64)
            masks = np.zeros((len(OPCODES), len(x.d)), dtype=np.bool_)
            for name, mask, everyone in self._live(has_now):
                live[OPCODES[name]] = decide.EVERYONE if everyone else decide.MASKED
                masks[OPCODES[name]] = mask
            last = self._plan = (has_now, live, masks)
        w_a, w_s, w_p = self.weights(params, slots, x.contour_seen)
        serial, parallel, avoid = self._stacked(params)
        return decide.command(last[1], last[2], x, serial, parallel, avoid, MIN_COS_BETA, MIN_DISTANCE, w_a, w_s, w_p, aimed)  # type: ignore[no-any-return]

    def _stacked(self, params: Mapping[str, FloatArray]) -> list[FloatArray]:  # one a law of OPCODES
        """Each compilable law's parameters in ``PARAMS`` order, a (P, N) array a law (an empty
        one for a law no mode has); kept while the automaton hands back the same arrays (every
        tick but a switch or a ramp)."""
        last = self._stack
        if last is not None and last[3] is params:  # the automaton's dict of the last tick
            return last[2]
        arrays = list(map(params.__getitem__, self._stack_keys))
        ids = list(map(id, arrays))
        if last is None or last[0] != ids:
            rows = np.array(arrays, dtype=np.float64).reshape(len(arrays), -1)
            views, start = [], 0
            for name in OPCODES:
                count = len(PARAMS[name]) if name in self.laws else 0
                views.append(rows[start : start + count])
                start += count
            self._stack = (ids, arrays, views, params)  # the arrays held, so that no id is reused
            return views
        self._stack = (last[0], last[1], last[2], params)
        return last[2]

    def _shares(self, weights: tuple[FloatArray, FloatArray, FloatArray], n: int) -> tuple[dict[str, BoolArray], dict[str, FloatArray]]:
        """Per slot of eq. (12): which robots give it a positive weight, and what it adds to
        the blend when no law fills it (the weight times zero there, else zero); kept for the
        weights in force (``weights`` reuses its arrays while nothing changed)."""
        last = self._share
        if last is not None and last[0] is weights:
            return last[1], last[2]
        zero = np.zeros(n)
        positive: dict[str, BoolArray] = {slot: w > 0.0 for slot, w in zip(SLOTS, weights, strict=True)}
        unfilled: dict[str, FloatArray] = {slot: np.where(positive[slot], w * zero, 0.0) for slot, w in zip(SLOTS, weights, strict=True)}
        for array in (*positive.values(), *unfilled.values()):
            array.flags.writeable = False
        self._share = (weights, positive, unfilled)
        return positive, unfilled

    def _check_user_terms(
        self, t: float, terms: list[tuple[str, BoolArray, FloatArray, FloatArray]], weights: Mapping[str, FloatArray]
    ) -> None:
        # A term with no share of eq. (12) (avoidance with no contour in sight) counts for nothing.
        for name, mask, v, w in terms:
            counts = mask & (weights[self.laws[name].slot] > 0.0)
            self.require_finite(name, t, counts if self.drives is None else counts & self.drives, v, w)


def _live(has_now: Mapping[str, BoolArray]) -> list[tuple[str, BoolArray, bool]]:
    return [(name, mask, bool(mask.all())) for name, mask in has_now.items() if mask.any()]


class KeyedSetPoint:
    """The set-point of a law's own ``d0`` and ``beta0`` parameters (``serial.d0`` ...): its
    keys are named, so that the compiled decision (fctl.engine.decision) reads them itself."""

    __slots__ = ("beta0_key", "d0_key")

    def __init__(self, name: str) -> None:
        self.d0_key, self.beta0_key = f"{name}.d0", f"{name}.beta0"

    def __call__(self, params: Mapping[str, FloatArray]) -> tuple[FloatArray, FloatArray]:
        return params[self.d0_key], params[self.beta0_key]


def _no_setpoint(params: Mapping[str, FloatArray]) -> tuple[FloatArray, FloatArray]:
    """A law without a formation error: NaN set-points, left out of every error metric."""
    nan = np.full(len(params["alpha_s"]), math.nan)
    return nan, nan


def _per_robot_float(value: Any, n: int, law: Law, what: str) -> FloatArray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        arr = np.asarray(math.nan)
    if arr.shape not in ((), (n,)):
        raise UserCodeError(f"the error measure of law {law.name!r} ({law.origin}) returned {what} of shape {arr.shape} for {n} robots")
    return np.array(np.broadcast_to(arr, (n,)))


def _mix(positive: BoolArray, weight: FloatArray, term: FloatArray) -> FloatArray:
    """weight * term where weight > 0 (``positive``), 0 elsewhere, non-finite terms taken as 0."""
    return np.where(positive, weight * np.where(np.isfinite(term), term, 0.0), 0.0)
