"""The pure tick kernel: one control tick of every robot as array arithmetic, no PyBullet.

A tick is four calls, with the backend between the first two and after the last::

    request = kernel.ray_request(k, poses)          # every due sensor's rays (or None)
    kernel.sense(t, poses, request, hits)           # each sensor from its own rays' hits
    proposal = kernel.decide(t, poses)              # automaton step, laws, blending, events
    v, omega = kernel.actuate(proposal, override)   # user overrides, saturation, broadcast

The kernel keeps the discrete and sensor state between ticks (held estimates, latches, the
commands the targets broadcast) and reports events through ``emit``. Everything is vectorised
over robots; Python loops run only over the events of one tick.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fctl import fast
from fctl.automaton.step import AutomatonRunner, GuardInputs, Switch
from fctl.controllers import blend_weights
from fctl.engine.backend import RayHits
from fctl.engine.decision import DecisionTables
from fctl.engine.laws import LawTable, NonFiniteCommand, UserCodeError  # noqa: F401 - the run's callers import it here
from fctl.engine.leader import SCHEDULE_EPS, LeaderState, reference_command
from fctl.engine.neighbours import NeighbourListSensor
from fctl.engine.safety import SafetyMonitor
from fctl.engine.sensor_slots import (
    NeighbourListSlot,
    ObstacleSlot,
    RegisteredSlot,
    SensorSlot,
    TargetSlot,
)
from fctl.engine.state import TickState
from fctl.fast import layout
from fctl.geometry import FloatArray
from fctl.registry.drives import DriveCommand, drive_groups, saturate_team
from fctl.registry.laws import NO_KINDS, NOTHING_SENSED, LawInputs, NeighbourList
from fctl.registry.sensors import SensorSpec
from fctl.results.measures import position_error
from fctl.scenario.spec import (
    ConstantReference,
    LeaderReference,
    Scenario,
    ScheduleReference,
    WaypointReference,
)
from fctl.seeds import stream
from fctl.sensing.neighbour import NeighbourReading, NeighbourSensorModel
from fctl.sensing.obstacle import ObstacleReading, ObstacleSensorModel
from fctl.sensing.registered import fit_sensors

BoolArray = NDArray[np.bool_]
Emit = Callable[[dict[str, Any]], None]

PARKED_AFTER = 1.0  # s a parallel-tracking target must stand still before it is reported
# A leaderless team's leader rows and references for the compiled decision: none.
NO_LEADERS = (np.zeros(0, dtype=np.int64), np.zeros((2, 0)))


def every(control_rate: float, rate: float) -> int:
    """Ticks between two samples of something running at ``rate`` under the control rate."""
    return max(1, int(round(control_rate / rate)))


@dataclass(slots=True)
class RayRequest:
    """The rays of one tick, cast in one batch: obstacle fans, then target and pair sight lines,
    then the registered sensors' rays (``spans``: every sensor sampled this tick)."""

    starts: FloatArray
    ends: FloatArray
    obstacle: int  # how many of them are obstacle rays (first)
    target: int  # then the followers' line-of-sight rays to their targets
    cast_obstacle: bool
    cast_neighbour: bool
    # Every sensor sampled this tick, with where its rays sit in the batch and how many it cast.
    spans: tuple[tuple[SensorSlot, int, int], ...] = ()


@dataclass(slots=True)
class Cast:
    """One tick's rays and what they hit, for observers that log what was sensed."""

    request: RayRequest
    hits: RayHits
    target_uid: NDArray[np.int64] | None  # the body each follower's sight line reached first


@dataclass(slots=True)
class Proposal:
    """What the automaton and the laws ask of every robot this tick, before saturation."""

    v: FloatArray
    omega: FloatArray
    d0: FloatArray
    beta0: FloatArray
    mode: NDArray[np.int64]
    law_inputs: LawInputs | None  # None: made from ``state`` by ``made_by`` when first asked for
    vy: FloatArray | None = None  # lateral speeds asked of a holonomic drive (None: zero)
    # The tick's per-robot state (fctl.schema) these were decided from; ``actuate`` adds the
    # applied commands.
    state: TickState | None = None
    made_by: Callable[[TickState], LawInputs] | None = None

    @property
    def inputs(self) -> LawInputs:
        """What the laws read this tick. The compiled decision reads the state's arrays itself,
        so its ticks make these only for a caller that asks."""
        if self.law_inputs is None:
            assert self.made_by is not None and self.state is not None
            self.law_inputs = self.made_by(self.state)
        return self.law_inputs


class TickKernel:
    """The state of one scenario's team between ticks and the arithmetic of a tick."""

    def __init__(
        self,
        sc: Scenario,
        robot_ids: NDArray[np.int64],
        emit: Emit,
        observe_neighbours: bool = False,
    ) -> None:
        profile: Any = sc.robot
        self.sc = sc
        self.emit = emit
        n = self.n = sc.team.size
        self.targets = np.array(sc.team.targets, dtype=np.int64)
        self.followers = self.targets >= 0
        self.tgt = np.where(self.followers, self.targets, 0)
        self.dt = 1.0 / sc.timing.control_rate
        self.robot_ids = robot_ids
        self.scenarios = 1  # runs whose robots are these rows (a stacked group: its members)
        # Three streams, the seed's first children; each made only if the run draws from it.
        streams = [stream(sc.seed, (i,)) for i in range(3)]
        radius = float(profile.radius)
        # Each sensor looks from its mount on the robot (the profile's neighbour_mount and
        # obstacle_mount), as plots and renders draw it.
        nb_mount, ob_mount = profile.neighbour_mount, profile.obstacle_mount
        height = float(nb_mount.z)
        # A mixed team: each robot's footprint and mounts are its own profile's (arrays).
        own: Any = _own_geometry(sc) if sc.mixed else None
        self.neighbour = NeighbourSensorModel(
            sc.neighbour, self.targets, own.radius if own else radius, own.nb_z if own else height,
            streams[0], mount_x=own.nb_x if own else nb_mount.x,
            specs=sc.neighbours or None,
        )  # fmt: skip
        self.obstacle = ObstacleSensorModel(
            sc.obstacle, n, own.radius if own else radius, own.ob_z if own else float(ob_mount.z),
            streams[1], mount_x=own.ob_x if own else ob_mount.x,
            specs=sc.obstacles or None,
        )  # fmt: skip
        # The sample's relative_state is the tick's ground truth (the same robots' targets):
        # computed once a tick, not again when the tick is recorded.
        self._truth_shared = self.neighbour.targets is self.targets
        # Per-robot lost-target policies (``robot 3: neighbour lost=stop``); None: the team's.
        specs = sc.neighbours
        self.lost_stop = np.array([s.lost_policy == "stop" for s in specs]) if specs else None
        self.lost_speed = np.array([s.lost_speed_factor for s in specs]) if specs else None
        # Each robot's drive (``fctl.registry.drives``): its saturation and the state it keeps.
        self.drives = drive_groups(sc)
        self.holonomic = any(g.drive.holonomic for g in self.drives)
        # The list of every robot in sensor range has its own random stream, so asking for it
        # leaves the target measurements (and so the run) exactly as they are without it.
        self.neighbour_list = (
            NeighbourListSensor(
                sc.neighbour, n, own.radius if own else radius, own.nb_z if own else height,
                streams[2], mount_x=own.nb_x if own else nb_mount.x,
                specs=sc.neighbours or None,
            )
            if observe_neighbours
            else None
        )
        self.runner = AutomatonRunner(sc.automaton, sc.team.targets, self.dt, sc.team.setpoints)
        # A leaderless team (``leader none``): robot 1 runs its mode's laws like the others, its
        # row is never replaced by the leader's reference.
        self.leaderless = sc.leaderless
        self.laws = LawTable(self.runner.params.has, drives=None if sc.leaderless else self.followers, groups=self.drives)
        # Registered sensors (``sensor gps = position``), each seen from the neighbour mount.
        self.fitted = fit_sensors(sc.sensors, _sensor_geometry(sc, self.targets, robot_ids), sc.seed, sc.timing.control_rate) if sc.sensors else []
        # What the formation families' laws read (LawInputs.links, sensor_kinds), built once.
        self.link_table = sc.links.table(n) if sc.links is not None else None
        self.sensor_kinds = _single_kinds(sc.sensors) if sc.sensors else NO_KINDS
        # Only such runs set them on the tick's inputs: the others' ticks do no more than before.
        self.feeds_link_laws = self.link_table is not None or bool(self.sensor_kinds)
        self.safety = SafetyMonitor(sc.world, own.radius if own else radius, n)
        self.leader = LeaderState()
        # Every leader's row, reference and progress: one for a run, one per run of a stacked
        # group (fctl.engine.stacked.GroupKernel).
        self.leader_rows = [0]
        self.references = [sc.reference]
        self.leaders = [self.leader]
        self._constant_for: list[LeaderReference] | None = None  # what _constant_leaders was made for
        self._constant: tuple[NDArray[np.int64], FloatArray, FloatArray, FloatArray] | None = None
        self._constant_window = (math.inf, -math.inf)  # the times (plus SCHEDULE_EPS) _constant holds for
        self.waypoint_total = len(sc.reference.points) if isinstance(sc.reference, WaypointReference) else 0
        rate = sc.timing.control_rate
        self.every_neighbour = every(rate, sc.neighbour_rate)
        self.every_obstacle = every(rate, sc.obstacle_rate)
        self.every_check = every(rate, sc.timing.check_rate)
        # collisions=stop: robots that have touched something, commanded (0, 0) from then on.
        self.stop_on_contact = sc.collision_policy == "stop"
        self.stopped = np.zeros(n, dtype=bool)
        comm_lag = int(round(sc.neighbour.comm_delay / self.dt))
        # Commands the targets broadcast: index 0 is the latest applied command.
        self.sent: deque[tuple[FloatArray, FloatArray]] = deque(maxlen=comm_lag + 1)
        self.v = np.zeros(n)
        self.omega = np.zeros(n)
        self.vy = np.zeros(n)  # lateral speeds, nonzero only on a holonomic drive
        self.no_lateral = np.zeros(n)  # what a unicycle command asks of vy
        self.sent.append((self.v, self.omega))
        self.lost_before = np.zeros(n, dtype=bool)
        self.singular_before = np.zeros(n, dtype=bool)
        self.parked_before = np.zeros(n, dtype=bool)
        self.parked_since = np.zeros(n)
        self.mode_time = np.zeros((n, len(self.runner.names)))
        self._robot_rows = np.arange(n)  # count_mode_time's row of each robot
        self.switch_count = np.zeros(n, dtype=np.int64)
        self.lost_count = 0
        # The sensors in the order their rays are cast: the obstacle fan, the target's sight
        # lines, the neighbour list's, then the registered sensors'.
        self._obstacle_slot = ObstacleSlot(self.obstacle, self.every_obstacle, sc.obstacle.enabled, robot_ids)
        self._target_slot = TargetSlot(self.neighbour, self.every_neighbour, robot_ids)
        self._list_slot = NeighbourListSlot(self.neighbour_list, self.every_neighbour, robot_ids) if self.neighbour_list is not None else None
        self.slots: list[SensorSlot] = [self._obstacle_slot, self._target_slot]
        if self._list_slot is not None:
            self.slots.append(self._list_slot)
        self.slots += [RegisteredSlot(f) for f in self.fitted]
        # This tick's, None on ticks without rays. Its rays are the next tick's buffers when
        # keep_rays is off: copy what you keep (an observer reading Frame.cast keeps them all).
        self.last_cast: Cast | None = None
        # Whether a tick's rays may outlive it (an observer reads Frame.cast, or the caller is
        # not known): if not, ray_request joins them into two buffers kept from tick to tick,
        # which a big team's fresh arrays of megabytes would otherwise fault in page by page.
        self.keep_rays = True
        self._ray_buffers: list[FloatArray] = [np.zeros((0, 3)), np.zeros((0, 3))]
        # Only the paper's two sensors: each casts a fixed number of rays, so ray_request can
        # keep one request per pattern of sensors due (_RayPlan) instead of joining the rays.
        self._planned = all(type(slot) in (ObstacleSlot, TargetSlot) for slot in self.slots)
        self._plans: dict[tuple[bool, ...], _RayPlan] = {}
        self._paired_rays: dict[tuple[bool, ...], tuple[Any, ...]] = {}  # a paired plan's request_rays arguments
        self._paired_request: RayRequest | None = None  # the last paired plan's request (sense: _sample_pair)
        self.sensed_now = self.sensed if self.fitted else NOTHING_SENSED  # built once per sample
        self._policy: _LostPolicy | None = None  # _lost_policy's last
        self._decision: DecisionTables | None = None  # the compiled decision's (made on its first tick)
        self._decision_refused = False  # the mission has none
        self._parallel: tuple[BoolArray, BoolArray] | None = None  # _parallel_followers' last

    # -- sense ------------------------------------------------------------------------------
    def ray_request(self, k: int, poses: FloatArray) -> RayRequest | None:
        """The rays of every sensor due at tick ``k``, in the order of ``self.slots``; None
        when no sensor samples."""
        if self._planned and not self.keep_rays:
            return self._planned_request(k, poses)
        starts, ends, spans = [], [], []
        offset = 0
        for slot in self.slots:
            if not slot.due(k):
                continue
            rays = slot.rays(poses)
            count = 0 if rays is None else len(rays[0])
            if rays is not None and count:
                starts.append(rays[0])
                ends.append(rays[1])
            spans.append((slot, offset, count))
            offset += count
        if not spans:
            return None
        return self._request(self._joined(starts, 0), self._joined(ends, 1), spans)

    def _request(self, starts: FloatArray, ends: FloatArray, spans: list[tuple[SensorSlot, int, int]]) -> RayRequest:
        """The request of these rays, ``spans`` the sensors sampled: the paper's two sensors'
        ray counts taken from their spans (a sensor not sampled casts nothing)."""
        m_ob = next((c for slot, _, c in spans if slot is self._obstacle_slot), -1)
        m_t = next((c for slot, _, c in spans if slot is self._target_slot), -1)
        return RayRequest(
            starts, ends, obstacle=max(m_ob, 0), target=max(m_t, 0), cast_obstacle=m_ob >= 0, cast_neighbour=m_t >= 0, spans=tuple(spans)
        )

    def _planned_request(self, k: int, poses: FloatArray) -> RayRequest | None:
        """``ray_request`` for a run whose sensors all cast a fixed number of rays (the paper's
        two): for each pattern of sensors due, one request kept from tick to tick, each
        sensor writing its rays into its own rows of the request's buffers."""
        due = tuple([slot.due(k) for slot in self.slots])
        plan = self._plans.get(due)
        if plan is None:
            plan = self._plans[due] = self._plan(due)
        if plan.request is None:
            return None
        if fast.ON and plan.paired:  # the obstacle fan and the sight lines in one compiled call
            args = self._paired_rays.get(due)
            if args is None:
                (_, (starts, ends)), (_, (sight_starts, sight_ends)) = plan.writes
                args = self._paired_rays[due] = (
                    *self.obstacle.ray_geometry(), *self.neighbour.sight_line_geometry(), starts, ends, sight_starts, sight_ends,
                )  # fmt: skip
            tw: Any = fast.twins
            tw.request_rays(poses, *args)
            self._paired_request = plan.request
            return plan.request
        for slot, out in plan.writes:
            starts, ends = slot.rays_into(poses, out)
            if starts is not out[0]:  # numpy's path makes its own arrays
                out[0][...] = starts
                out[1][...] = ends
        return plan.request

    def _plan(self, due: tuple[bool, ...]) -> _RayPlan:
        """The request of one pattern of sensors due, each an ObstacleSlot or a TargetSlot
        with its fixed ray count, and the rows each of them writes."""
        spans: list[tuple[SensorSlot, int, int]] = []
        offset = 0
        for slot, now in zip(self.slots, due, strict=True):
            if now:
                count = slot.count  # type: ignore[attr-defined]  # _planned: one of the two
                spans.append((slot, offset, count))
                offset += count
        if not spans:
            return _RayPlan(None, (), False)
        starts, ends = np.empty((offset, 3)), np.empty((offset, 3))
        writes = tuple((slot, (starts[o : o + c], ends[o : o + c])) for slot, o, c in spans if c)
        paired = tuple(slot for slot, _ in writes) == (self._obstacle_slot, self._target_slot)
        return _RayPlan(self._request(starts, ends, spans), writes, paired)  # type: ignore[arg-type]

    def _joined(self, parts: list[FloatArray], which: int) -> FloatArray:
        """The sensors' (R, 3) ray points of this tick in one array: a new one, or with
        ``keep_rays`` off a view of a buffer the next tick writes over."""
        if not parts:
            return np.zeros((0, 3))
        if self.keep_rays:
            return np.concatenate(parts)
        total = sum(map(len, parts))
        if len(self._ray_buffers[which]) < total:
            self._ray_buffers[which] = np.empty((total, 3))
        out = self._ray_buffers[which][:total]
        np.concatenate(parts, out=out)
        return out

    def sense(self, t: float, poses: FloatArray, request: RayRequest | None, hits: RayHits | None) -> None:
        """Every due sensor samples from the hits of its own rays; then the lost and found
        targets are reported."""
        self.last_cast = None
        if request is not None:
            if not (request is self._paired_request and hits is not None and self._sample_pair(t, poses, request, hits)):
                for slot, offset, count in request.spans:
                    uid = hits.uid[offset : offset + count] if hits is not None else None
                    fraction = hits.fraction[offset : offset + count] if hits is not None else None
                    slot.take(t, poses, uid, fraction)
            if hits is not None:
                m, m_t = request.obstacle, request.target
                self.last_cast = Cast(request, hits, hits.uid[m : m + m_t] if m_t else None)
            if self.fitted:  # a registered sensor not due this tick holds its reading
                self.sensed_now = self.sensed
        nb = self.neighbour.reading
        # A leaderless team tracks no target (its laws act over the links; fctl check refuses
        # a tracking law there): the chain its d, beta columns log is no one's to lose.
        # Most ticks nobody loses or finds a target: comparing the flags' bytes is the cheapest
        # test of that on a few robots (a quarter of an elementwise != and its count).
        if nb.lost.tobytes() != self.lost_before.tobytes():
            if not self.leaderless:
                newly_lost = nb.lost & ~self.lost_before
                for i in np.flatnonzero(newly_lost):
                    self.emit({"t": t, "robot": int(i) + 1, "kind": "target_lost", "target": int(self.targets[i]) + 1})
                for i in np.flatnonzero(self.lost_before & ~nb.lost):
                    self.emit({"t": t, "robot": int(i) + 1, "kind": "target_found", "target": int(self.targets[i]) + 1})
                self.lost_count += int(newly_lost.sum())
            self.lost_before = nb.lost.copy()  # else it holds these flags already

    def _sample_pair(self, t: float, poses: FloatArray, request: RayRequest, hits: RayHits) -> bool:
        """The paired plan's two samples (the obstacle fan's, the sight lines') in the twins'
        ``sample_pair``, where both sensors take their one-call clean paths, the neighbour
        sensor keeping the tick's truth it computed; False otherwise (then each slot takes its
        own hits)."""
        if not fast.ON:
            return False
        obstacle, neighbour = self.obstacle.clean_sample_args(self.robot_ids), self.neighbour.clean_sample_args(self.robot_ids)
        if obstacle is None or neighbour is None:
            return False
        tw: Any = fast.twins
        readings = tw.sample_pair(hits.uid, hits.fraction, request.obstacle, *obstacle, poses, *neighbour)
        self.obstacle.take(*readings[:5])
        self.neighbour.take(*readings[5:10])
        self.neighbour.hold_truth(t, poses, *readings[10:])
        return True

    @property
    def target_reading(self) -> NeighbourReading:
        return self.neighbour.reading

    @property
    def obstacle_reading(self) -> ObstacleReading:
        return self.obstacle.reading

    @property
    def neighbours(self) -> NeighbourList | None:
        return self._list_slot.reading if self._list_slot is not None else None

    @property
    def sensed(self) -> dict[str, np.ndarray]:
        """Every registered sensor's last reading, by qualified field name (``gps.x``)."""
        out: dict[str, np.ndarray] = {}
        for sensor in self.fitted:
            out.update(sensor.fields())
        return out

    # -- decide -----------------------------------------------------------------------------
    def decide(self, t: float, poses: FloatArray) -> Proposal:
        """Step the automaton on this tick's readings, then evaluate and blend the laws."""
        if fast.ON:
            proposal = self._decide_compiled(t, poses)
            if proposal is not None:
                return proposal
        runner = self.runner
        state = self.sensed_state(t, poses)
        params = runner.parameter_values(t)
        d0, beta0 = self.laws.set_point(params, runner.mode)
        d, beta = state.values["d_meas"], state.values["beta_meas"]
        if fast.ON:
            tw: Any = fast.twins
            err = tw.follower_error(self.followers, d, beta, d0, beta0)
        else:
            err = np.where(self.followers, position_error(d, beta, d0, beta0), 0.0)
        state.values["position_error"] = err
        if runner.edges:  # else one mode with no way out: no guard to evaluate
            switches, zeno = runner.step(self._guard_inputs(state))
            self._report_switches(t, switches, zeno)
            if switches:
                params = runner.parameter_values(t)
                d0, beta0 = self.laws.set_point(params, runner.mode)
        return self._propose(t, poses, state, params, d0, beta0)

    def _report_switches(self, t: float, switches: Sequence[Switch], zeno: Sequence[int]) -> None:
        for sw in switches:
            self.switch_count[sw.robot] += 1
            self.emit({"t": t, "robot": sw.robot + 1, "kind": "transition", "from": sw.source, "to": sw.target, "guard": sw.guard, "values": sw.values})
        for z in zeno:
            self.emit({"t": t, "robot": z + 1, "kind": "zeno", "window": self.sc.automaton.zeno_window})

    def _decide_compiled(self, t: float, poses: FloatArray) -> Proposal | None:
        """``decide`` in one compiled call (fctl.engine.decision); None where this tick needs
        the Python path: no tables for the mission, a command the lost-target policy scales,
        a leader's reference that is neither constant nor a schedule."""
        tables = self._decision
        if tables is None or tables.table is not self.runner.params:
            if self._decision_refused:
                return None
            tables = self._decision = DecisionTables.of(self, PARKED_AFTER)
            if tables is None:
                self._decision_refused = True
                return None
        policy = self._lost_policy()
        if policy.hit_any:
            return None
        if self.leaderless:
            rows, reference = NO_LEADERS
        else:
            constant = self._constant_leaders(t)
            if constant is None:
                return None
            rows, reference = constant[0], constant[3]
        runner, n = self.runner, self.n
        state = self.sensed_state(t, poses)
        f = state.values
        latch, memory, chosen = runner.program.buffers(n) if tables.guarded else tables.unguarded  # type: ignore[union-attr]
        out, flagged = np.empty((layout.OUT_ROWS + len(layout.PARAM_KEYS), n)), np.empty((layout.FLAG_ROWS, n), dtype=np.bool_)
        bits = tables.call(
            t, runner.mode, runner.entered, tables.table.rows(runner.mode), f["d_meas"], f["beta_meas"], f["gamma_meas"],
            f["lost"], f["v_target"], f["omega_target"], f["obstacle_nearest"], f["obstacle_alpha"], f["obstacle_seen"],
            self.obstacle.engaged_before, policy.aimed, self.parked_since, self.parked_before, self.singular_before,
            latch, memory, chosen, rows, reference, out, flagged, *tables.statics,
        )  # fmt: skip
        f["position_error"] = out[layout.ERROR]
        if bits & layout.FIRED:  # someone switches: the records and the new modes' parameters in Python
            switches, zeno = runner.switch(chosen, self._guard_inputs(state))
            self._report_switches(t, switches, zeno)
            params = runner.parameter_values(t)
            d0, beta0 = self.laws.set_point(params, runner.mode)
            return self._propose(t, poses, state, params, d0, beta0)
        engaged = flagged[layout.ENGAGED] if bits & layout.BANDED else f["obstacle_seen"]  # engaged()'s own array
        self.obstacle.hold_engaged(engaged)
        f["obstacle_engaged"] = engaged
        self.parked_since = out[layout.SINCE]
        if bits & layout.NEWS:
            self._report_news(t, flagged[layout.PARKED], flagged[layout.SINGULAR])
        else:
            self.parked_before, self.singular_before = flagged[layout.PARKED], flagged[layout.SINGULAR]
        v, omega, d0, beta0 = out[layout.V], out[layout.OMEGA], out[layout.D0], out[layout.BETA0]
        mode = runner.mode.copy()
        state.fill(mode=mode, d0=d0, beta0=beta0, proposed_v=v, proposed_omega=omega)
        # The inputs read the neighbour list of this tick: kept now where there is one.
        inputs = self._law_inputs(state) if self._list_slot is not None else None
        return Proposal(v=v, omega=omega, d0=d0, beta0=beta0, mode=mode, law_inputs=inputs, state=state, made_by=self._law_inputs)

    def _propose(self, t: float, poses: FloatArray, state: TickState, params: dict[str, FloatArray], d0: FloatArray, beta0: FloatArray) -> Proposal:
        """The laws of the robots' modes (after the guards), blended, with the leaders' rows."""
        runner = self.runner
        mode = runner.mode.copy()
        has_now, slots = self.laws.active(mode)
        # The avoid term's band (a hysteresis) decides which contours in sight engage avoidance.
        state.values["obstacle_engaged"] = self.obstacle.engaged(params["avoid.band"])
        inputs = self._law_inputs(state)
        try:
            v, omega, vy, singular = self._commands(inputs, params, has_now, slots, poses[:, 2])
            self._report_numerics(t, singular, slots["parallel"], state.values["v_target"], state.values["omega_target"])
            if not self.leaderless:
                v, omega, vy = self._leader_command(t, poses, inputs, params, has_now, slots, v, omega, vy)
        except NonFiniteCommand as err:
            for record in err.events():
                self.emit(record)
            raise
        state.fill(mode=mode, d0=d0, beta0=beta0, proposed_v=v, proposed_omega=omega, proposed_vy=vy)
        return Proposal(v=v, omega=omega, d0=d0, beta0=beta0, mode=mode, law_inputs=inputs, vy=vy, state=state)

    def sensed_state(self, t: float, poses: FloatArray) -> TickState:
        """The tick's state with its poses and what every sensor last measured (fctl.schema's
        ``pose`` and ``sensed`` fields); the kernel fills the later phases as it goes."""
        nb, ob = self.neighbour.reading, self.obstacle.reading
        v_sent, w_sent = self.sent[-1]  # comm_lag ticks older than the latest
        values = {
            "d_meas": nb.d, "beta_meas": nb.beta, "gamma_meas": nb.gamma, "lost": nb.lost, "ever_seen": nb.ever_seen,
            "v_target": v_sent[self.tgt], "omega_target": w_sent[self.tgt],
            "obstacle_nearest": ob.nearest, "obstacle_alpha": ob.alpha, "obstacle_seen": ob.seen,
            "obstacle_ranges": ob.ranges, "obstacle_hit": ob.hit,
        }  # fmt: skip
        if self._truth_shared:
            truth = self.neighbour.truth_of(t, poses)
            if truth is not None:
                values["d"], values["beta"], values["gamma"] = truth
        return TickState(t, int(round(t / self.dt)), poses, self.targets, values, self.sensed_now, self.scenarios)

    def _guard_inputs(self, state: TickState) -> GuardInputs:
        f = state.values  # the sensed phase's arrays, read as a dict (twenty of these a tick)
        return GuardInputs(
            t=state.t,
            obstacle=f["obstacle_nearest"],
            lost=f["lost"],
            position_error=f["position_error"],
            waypoints_reached=self.leader.reached,
            waypoint_total=self.waypoint_total,
            d=f["d_meas"],
            beta=f["beta_meas"],
            gamma=f["gamma_meas"],
            sensed=state.sensed,
            state=state,
        )

    def _law_inputs(self, state: TickState) -> LawInputs:
        f = state.values
        inputs = LawInputs(
            t=state.t,
            dt=self.dt,
            d=f["d_meas"],
            beta=f["beta_meas"],
            gamma=f["gamma_meas"],
            lost=f["lost"],
            v_target=f["v_target"],
            omega_target=f["omega_target"],
            alpha=f["obstacle_alpha"],
            contour_seen=f["obstacle_engaged"],
            obstacle_ranges=f["obstacle_ranges"],
            obstacle_hit=f["obstacle_hit"],
            ray_angles=self.obstacle.angles,
            neighbours=self.neighbours,
            sensed=state.sensed,
            state=state,
        )
        if self.feeds_link_laws:
            inputs.links, inputs.sensor_kinds = self.link_table, self.sensor_kinds
        return inputs

    def _commands(
        self,
        inputs: LawInputs,
        params: dict[str, FloatArray],
        has_now: dict[str, BoolArray],
        slots: dict[str, BoolArray],
        heading: FloatArray,
    ) -> tuple[FloatArray, FloatArray, FloatArray | None, BoolArray]:
        """The blended laws with the lost-target policy applied to the terms that track.

        The policy (``lost=hold``: scale by ``lost_speed``; ``lost=stop``; a follower that never
        saw its target stops) is about acting on a stale estimate of the target, so it scales
        only the terms of laws that read the target. Avoidance and laws that sense nothing of
        the target (``drive``) keep their full share: a robot that lost its target still
        avoids what is in front of it.
        """
        policy = self._lost_policy()
        if fast.ON and self.laws.compiled and not policy.hit_any:  # the laws and the blend in one call
            v, omega, singular = self.laws.compiled_command(inputs, params, has_now, slots, policy.aimed)
            return v, omega, None, singular
        v, omega, vy, singular = self.laws.command(inputs, params, has_now, slots, heading)
        singular &= policy.aimed
        if not policy.hit_any:  # every follower sees its target: nothing to scale
            return v, omega, vy, singular
        hit, scale, halted = policy.hit, policy.scale, policy.halted
        # The whole command is scaled as before, and only robots whose command holds a term
        # that does not read the target are recomputed term by term below: every other run
        # (no avoidance or drive term with a nonzero share while the target is lost) stays
        # bit-identical to a policy applied to the blended command.
        v = np.where(halted, 0.0, np.where(hit, v * scale, v))
        omega = np.where(halted, 0.0, np.where(hit, omega * scale, omega))
        if vy is not None:
            vy = np.where(halted, 0.0, np.where(hit, vy * scale, vy))
        free = {n: has_now[n] & hit for n in self.laws.target_free}
        if any(m.any() for m in free.values()):
            v_free, w_free, vy_free, _ = self.laws.command(inputs, params, free, slots, heading)
            share = hit & ((v_free != 0.0) | (w_free != 0.0))
            if vy_free is not None:
                share |= hit & (vy_free != 0.0)
            if share.any():
                tracking = {n: m & share for n, m in has_now.items() if n not in free}
                v_trk, w_trk, vy_trk, _ = self.laws.command(inputs, params, tracking, slots, heading)
                v = np.where(share, v_free + scale * v_trk, v)
                omega = np.where(share, w_free + scale * w_trk, omega)
                if vy is not None and vy_free is not None and vy_trk is not None:
                    vy = np.where(share, vy_free + scale * vy_trk, vy)
        return v, omega, vy, singular

    def _lost_policy(self) -> _LostPolicy:
        """The lost-target policy's per-robot scale for the targets lost and never seen now;
        made again only when one of them changed (a few ticks of a run)."""
        nb, spec = self.neighbour.reading, self.sc.neighbour
        key = nb.lost.tobytes() + nb.ever_seen.tobytes()
        last = self._policy
        if last is not None and last.key == key:
            return last
        # A follower that never saw its target has no estimate to act on.
        blind = self.followers & ~nb.ever_seen
        aimed = self.followers & ~blind
        if self.lost_stop is not None and self.lost_speed is not None:  # robots' own policies
            halt = self.followers & (nb.lost | blind) & self.lost_stop
            scale = np.where(nb.lost, self.lost_speed, 1.0)
            scale = np.where(blind | halt, 0.0, scale)
        elif spec.lost_policy == "stop":
            halt = self.followers & (nb.lost | blind)
            scale = np.where(halt, 0.0, 1.0)
        else:
            scale = np.where(nb.lost, spec.lost_speed_factor, 1.0)
            scale = np.where(blind, 0.0, scale)
        hit = scale != 1.0
        halted = scale == 0.0
        for array in (aimed, scale, hit, halted):
            array.flags.writeable = False  # kept from tick to tick
        self._policy = _LostPolicy(key, aimed, scale, hit, halted, bool(hit.any()))
        return self._policy

    def _report_numerics(self, t: float, singular: BoolArray, parallel: BoolArray, v_target: FloatArray, w_target: FloatArray) -> None:
        # Parallel tracking cannot hold a formation behind a target that stands still (the
        # paper's remark after Theorem 1): report it once the target has been parked for
        # PARKED_AFTER seconds (not at once: every robot starts at rest).
        if fast.ON:
            v_sent, w_sent = self.sent[-1]
            tw: Any = fast.twins
            since, parked, news = tw.parked_flags(
                v_sent, w_sent, self.tgt, self.parked_since, t, self.followers, parallel, PARKED_AFTER,
                self.parked_before, singular, self.singular_before,
            )  # fmt: skip
            self.parked_since = since
            if not news:  # nobody newly parked or singular: nothing to report
                self.parked_before, self.singular_before = parked, singular
                return
        else:
            # The targets' broadcast commands, as the tick's state read them from self.sent[-1].
            still = (np.abs(v_target) < 1e-9) & (np.abs(w_target) < 1e-9)
            self.parked_since = np.where(still, self.parked_since, t)
            watched = self._parallel_followers(parallel)
            parked = watched if not watched.any() else watched & (t - self.parked_since >= PARKED_AFTER)
        self._report_news(t, parked, singular)

    def _report_news(self, t: float, parked: BoolArray, singular: BoolArray) -> None:
        """The numeric events of robots newly parked behind a target at rest or newly singular."""
        for i in np.flatnonzero(parked & ~self.parked_before) if parked.any() else ():
            self.emit({"t": t, "robot": int(i) + 1, "kind": "numeric", "detail": "parallel tracking behind a target at rest: a parallel formation cannot be stabilised without target motion"})
        self.parked_before = parked
        for i in np.flatnonzero(singular & ~self.singular_before) if singular.any() else ():
            self.emit({"t": t, "robot": int(i) + 1, "kind": "numeric", "detail": "serial tracking near its singular set (d -> 0 or |beta| -> pi/2); commands saturated"})
        self.singular_before = singular

    def _parallel_followers(self, parallel: BoolArray) -> BoolArray:
        """Followers in a parallel mode (read-only; kept while the modes' flags are the same
        object, ``LawTable.active``'s)."""
        last = self._parallel
        if last is None or last[0] is not parallel:
            watched = self.followers & parallel
            watched.flags.writeable = False
            last = self._parallel = (parallel, watched)
        return last[1]

    def _leader_command(
        self,
        t: float,
        poses: FloatArray,
        inputs: LawInputs,
        params: dict[str, FloatArray],
        has_now: dict[str, BoolArray],
        slots: dict[str, BoolArray],
        v: FloatArray,
        omega: FloatArray,
        vy: FloatArray | None,
    ) -> tuple[FloatArray, FloatArray, FloatArray | None]:
        """Each leader's row: its reference, blended with its avoidance term when it avoids."""
        constant = self._constant_leaders(t)
        if constant is not None:
            # Every leader on a constant reference (a stacked group of a thousand members: one
            # Python iteration a leader was a tenth of its step): set all their rows at once,
            # unless one of them is avoiding this tick, which the loop below blends row by row.
            rows, v_const, w_const, _ = constant
            engaged = slots["avoid"][rows] & inputs.contour_seen[rows] if self.sc.leader_avoids else None
            if engaged is None or not engaged.any():
                v[rows], omega[rows] = v_const, w_const
                if vy is not None:
                    vy[rows] = 0.0
                return v, omega, vy
        avoided: dict[str, tuple[FloatArray, FloatArray]] = {}  # each avoidance law once, all rows
        for i, ref, state in zip(self.leader_rows, self.references, self.leaders, strict=True):
            vy_ref = 0.0
            v_ref, w_ref, reached = reference_command(ref, t, tuple(poses[i]), state)
            if reached:
                self.emit({"t": t, "robot": i + 1, "kind": "waypoint", "index": state.reached - 1})
            if self.sc.leader_avoids and slots["avoid"][i] and inputs.contour_seen[i]:
                # The leader's reference plays its tracking terms: it gets the avoidance weight
                # eq. (12) gives its mode, and the reference the rest.
                one = slice(i, i + 1)
                w = blend_weights(params["alpha_s"][one], params["beta_a"][one], slots["avoid"][one], slots["serial"][one], slots["parallel"][one], inputs.contour_seen[one])
                w_avoid = float(w.avoid[0])
                name = next(b for b, h in has_now.items() if h[i] and self.laws.laws[b].slot == "avoid")
                if name not in avoided:
                    out = self.laws.evaluate(name, inputs, params)
                    avoided[name] = (out[0], out[1])
                v_oa, w_oa = avoided[name]
                if w_avoid > 0.0:
                    self.laws.require_finite(name, t, np.arange(len(v_oa)) == i, v_oa, w_oa)
                if vy is not None and self.laws.laws[name].output == "velocity":
                    v_oa, w_oa, vy_oa = self.laws.to_drive(name, v_oa, w_oa, poses[:, 2])
                    vy_ref = w_avoid * float(vy_oa[i])
                v_ref = w_avoid * float(v_oa[i]) + (1 - w_avoid) * v_ref
                w_ref = w_avoid * float(w_oa[i]) + (1 - w_avoid) * w_ref
            v[i], omega[i] = v_ref, w_ref
            if vy is not None:
                vy[i] = vy_ref
        return v, omega, vy

    def _constant_leaders(self, t: float) -> tuple[NDArray[np.int64], FloatArray, FloatArray, FloatArray] | None:
        """The leaders' rows, their references' v and omega, and both as a (2, L) array, at ``t`` when every leader's
        reference is constant or a schedule, else None. Made again only when a schedule's
        segment ends (or the references change: a group sets its own); each value is
        ``reference_command``'s own, so the rows are what the loop would write."""
        if self._constant_for is not self.references:
            self._constant_for = self.references
            self._constant_window = (math.inf, -math.inf)  # empty: made at the first call
            self._constant = None
            if not all(isinstance(ref, (ConstantReference, ScheduleReference)) for ref in self.references):
                return None
        elif self._constant is None:
            return None
        lo, hi = self._constant_window
        if not lo <= t + SCHEDULE_EPS < hi:
            commands = [reference_command(ref, t, (0.0, 0.0, 0.0), state)[:2] for ref, state in zip(self.references, self.leaders, strict=True)]
            self._constant_window = _segment_window(self.references, t)
            v, w = np.array([v for v, _ in commands], dtype=np.float64), np.array([w for _, w in commands], dtype=np.float64)
            # The rows, their (v, omega), and the same as one (2, L) array (the compiled decision's).
            self._constant = (np.array(self.leader_rows, dtype=np.int64), v, w, np.array([v, w]))
        return self._constant

    # -- actuate ----------------------------------------------------------------------------
    def actuate(self, proposal: Proposal, override: FloatArray | None = None) -> tuple[FloatArray, FloatArray]:
        """Saturate this tick's commands (a caller's override where not NaN) and broadcast them.

        ``override`` is (N, 2) (v, omega) or, for a team with a holonomic drive, (N, 3) with vy."""
        v, omega = proposal.v, proposal.omega
        vy = self.no_lateral if proposal.vy is None else proposal.vy
        if override is not None:
            free = np.isnan(override)
            v = np.where(free[:, 0], v, override[:, 0])
            omega = np.where(free[:, 1], omega, override[:, 1])
            if override.shape[1] > 2:
                vy = np.where(free[:, 2], vy, override[:, 2])
        out = saturate_team(self.drives, DriveCommand(v, omega, vy), DriveCommand(self.v, self.omega, self.vy), self.dt)
        self.v, self.omega, self.vy = out.v, out.omega, out.vy
        if np.count_nonzero(self.stopped):  # numpy's cheapest "any" on a few robots
            self.v = np.where(self.stopped, 0.0, self.v)
            self.omega = np.where(self.stopped, 0.0, self.omega)
            if self.holonomic:
                self.vy = np.where(self.stopped, 0.0, self.vy)
        self.sent.appendleft((self.v, self.omega))
        if proposal.state is not None:
            proposal.state.fill(v=self.v, omega=self.omega, vy=self.vy if self.holonomic else None)
        return self.v, self.omega

    # -- bookkeeping ------------------------------------------------------------------------
    def count_mode_time(self, mode: NDArray[np.int64], last: bool) -> None:
        if last:  # the last tick is recorded, never commanded: no time in any mode
            return
        if fast.ON:
            tw: Any = fast.twins
            tw.count_mode_time(self.mode_time, mode, self.dt)
            return
        self.mode_time[self._robot_rows, mode] += self.dt


@dataclass(frozen=True, slots=True)
class _RayPlan:
    """The request of one pattern of sensors due (None: none is), its rays in two buffers
    kept from tick to tick, and the rows of them each sensor that casts writes."""

    request: RayRequest | None
    writes: tuple[tuple[ObstacleSlot | TargetSlot, tuple[FloatArray, FloatArray]], ...]
    paired: bool  # the obstacle fan, then the sight lines: one compiled call writes both (the twins on)


@dataclass(frozen=True, slots=True)
class _LostPolicy:
    """The lost-target policy for one pattern of targets lost and never seen (``key``)."""

    key: bytes
    aimed: BoolArray  # followers that have seen their target: the only ones flagged singular
    scale: FloatArray  # each robot's factor on the terms that track
    hit: BoolArray  # scale != 1
    halted: BoolArray  # scale == 0
    hit_any: bool


@dataclass(frozen=True)
class _Arrays:
    """Per-robot values of a mixed team's profiles, by field name."""

    values: dict[str, FloatArray]

    def __getattr__(self, name: str) -> FloatArray:
        try:
            return self.values[name]
        except KeyError:
            raise AttributeError(name) from None


def _segment_window(references: Sequence[LeaderReference], t: float) -> tuple[float, float]:
    """[lo, hi): the values of t + SCHEDULE_EPS over which every schedule stays in the
    segment it is in at ``t`` (``reference_command``'s test), a constant reference for ever."""
    lo, hi = -math.inf, math.inf
    now = t + SCHEDULE_EPS
    for ref in references:
        if isinstance(ref, ScheduleReference):
            for start, _, _ in ref.segments:
                if now >= start:
                    lo = max(lo, start)
                else:
                    hi = min(hi, start)
                    break
    return lo, hi


def _sensor_geometry(sc: Scenario, targets: NDArray[np.int64], robot_ids: NDArray[np.int64]) -> dict[str, Any]:
    """What a registered sensor knows of the team (``SensorSetup``): the neighbour and
    obstacle mounts of each robot's own profile."""
    own = _own_geometry(sc)
    return {
        "targets": targets, "radius": own.radius, "mount_x": own.nb_x, "height": own.nb_z,
        "obstacle_x": own.ob_x, "obstacle_height": own.ob_z, "bodies": np.asarray(robot_ids, dtype=np.int64),
    }  # fmt: skip


def _single_kinds(specs: tuple[SensorSpec, ...]) -> Mapping[str, str]:
    """Each sensor kind fitted exactly once -> its instance's name (``relpos`` -> ``mocap``)."""
    kinds = [s.kind for s in specs]
    return MappingProxyType({s.kind: s.name for s in specs if kinds.count(s.kind) == 1})


def _own_geometry(sc: Scenario) -> _Arrays:
    """Each robot's footprint radius and sensor mounts, from its own profile."""
    profiles: Any = sc.robot_profiles()
    return _Arrays({
        "radius": np.array([float(p.radius) for p in profiles]),
        "nb_x": np.array([float(p.neighbour_mount.x) for p in profiles]),
        "nb_z": np.array([float(p.neighbour_mount.z) for p in profiles]),
        "ob_x": np.array([float(p.obstacle_mount.x) for p in profiles]),
        "ob_z": np.array([float(p.obstacle_mount.z) for p in profiles]),
    })  # fmt: skip

