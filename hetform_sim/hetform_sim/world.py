"""The pure world: every plant, the agents' measurements, the radio links and the ground truth.

No ROS here: the simulator node and the ROS-free benchmark loop both drive a :class:`World`.
Per control period t_k = k * control_period_s:

1. ``measure()`` synthesises what the world offers at t_k: each agent's own motion (heading,
   body velocity and the plant derivative under the held command and the disturbance at t_k),
   every link sample delivered at t_k (relative pose of the source in the target's body frame
   plus the source's motion, stamped with the instant it was taken), and a vehicle leader's GNSS.
2. ``step(commands)`` guards the commands, integrates every plant over the period with RK4
   substeps (zero-order hold), moves a virtual leader exactly along its path, and advances t.

Link faults act on one directed edge j -> i (so only agent i notices): ``break`` delivers
nothing while active, ``loss`` drops each sample with probability ``value`` (one seeded
numpy Generator per edge), ``delay`` delivers the sample taken ``value`` seconds earlier
(rounded to whole control periods) with its original stamp; an edge never delivers a sample
older than one it already delivered (at the onset of a delay it is silent until the delayed
stream catches up). A fault is active for start_s <= t < end_s (end_s < 0: for ever). The same
config gives bit-identical results.

Liveness (docs/faults.md): a node's radio dies with it. ``set_silent(j, True)`` (the simulator
node calls it when agent j's node stops answering or leaves the graph) makes every edge
j -> i deliver nothing, exactly like a break of all of j's outgoing edges, until
``set_silent(j, False)``. The ranging of j by i is i's own sensor and could go on, but the
controller cannot use a relative pose without j's motion (Eq. (6) needs pdot_j), so the pair
goes silent together and i sees a plain link loss.

Actuator watchdog: a vehicle whose last valid command is older than ``command_timeout_s`` gets
``on_command_timeout`` = ``zero`` (the drive stops pushing: every physical input 0) or ``hold``
(the last command stays, the pre-watchdog behaviour). With zero input a vessel drifts to rest
through its damping; the frictionless robot and the PVTOL models have none and coast. A step
whose sample went to no agent (``step(..., sample_sent=False)``: a realtime simulator catching up)
does not age a command: no agent could have answered it.

Sensor noise (:class:`SensorNoise`, per agent with a plant, off by default): white Gaussian noise
on the agent's own motion (what it senses and also broadcasts to its neighbors) and on its
ranging of each neighbor, drawn from one seeded numpy Generator per agent, every instant, for
every incoming edge whether or not it delivers (so faults do not shift the noise). Only the
measurements are noisy: the plants, a virtual leader's broadcast, the GNSS and the ground
truth are not.
"""
from __future__ import annotations

import math
from collections import deque
from typing import Any, Mapping, NamedTuple, Sequence

import numpy as np

from hetform_agent.common import LEADER_ID
from hetform_agent.expression import Expression, ExpressionError
from hetform_agent.motion import Motion, NeighborSample, RelativePose
from hetform_agent.paths import reference_motion, wrap_angle
from hetform_agent.vehicles import State

from .plant import integrate
from .world_config import (
    CURRENT_KINDS, AgentConfig, DisturbanceFn, EdgeConfig, FaultConfig, WorldConfig, WorldConfigError, validate,
    with_current,
)

_TIME_TOLERANCE_S = 1e-9
"""Slack on the watchdog's age comparison so an age of exactly command_timeout_s is not too old."""
_MIN_DESIRED_SPEED_MPS = 1e-6
"""Below this desired speed the heading component of the formation error is 0 (undefined)."""


class WorldError(RuntimeError):
    """A misuse of a running world (e.g. a command for an agent without a plant)."""


class Divergence(WorldError):
    """A plant left the finite state space or exceeded the speed bound."""


# ---------------------------------------------------------------------------------------------
# Outputs


class Measurement(NamedTuple):
    """Everything the world offers at the sample instant t.

    :param own: each agent's own motion, by id (agents with a plant only).
    :param links: the samples delivered at t, by edge (source, target): the source's pose in the
        target's body frame and the source's motion, both taken at the sample's ``t`` (older
        than the delivery instant under a delay).
    :param links_up: per agent with a plant, the sources whose sample was delivered at t (sorted;
        the ``links_up`` field of the agent's own motion; the sample's own stamp is in ``links``).
    :param gnss: a vehicle leader's world position, None for a virtual leader.
    """

    t: float
    own: dict[int, Motion]
    links: dict[tuple[int, int], NeighborSample]
    links_up: dict[int, tuple[int, ...]]
    gnss: tuple[float, float] | None


class VehicleTruth(NamedTuple):
    """One vehicle's true state (the VehicleState message).

    formation_error: Eq. (5) for x, y with the weights in force; theta: the heading error
    relative to the desired velocity direction (see :meth:`World.ground_truth`); zeros for the leader.
    """

    id: int
    vehicle_type: str
    x: float
    y: float
    theta: float
    v_x: float
    v_y: float
    omega: float
    actuators: tuple[float, ...]
    formation_error: tuple[float, float, float]


class CommandRejected(NamedTuple):
    """A command that never reached the plant; the agent's last valid command is held."""

    id: int
    t: float
    command: tuple[float, ...]
    reason: str


# ---------------------------------------------------------------------------------------------
# The world




def _disturbance_cache(texts: tuple[str, str, str], where: str) -> tuple[DisturbanceFn, dict[float, Any]]:
    """A memoised t -> (delta_x, delta_y, delta_omega); agents with the same texts share it.

    Every plant is integrated on the same stage times, so one evaluation serves all of them.
    """
    try:
        fx, fy, fw = (Expression.parse(text).value for text in texts)
    except ExpressionError as err:
        raise WorldConfigError(f"{where}: disturbance: {err}") from None
    cache: dict[float, tuple[float, float, float]] = {}

    def disturbance(t: float) -> tuple[float, float, float]:
        value = cache.get(t)
        if value is None:
            value = cache[t] = (fx(t), fy(t), fw(t))
        return value

    return disturbance, cache


class _Plant:
    """Mutable per-agent simulation state."""

    def __init__(self, config: AgentConfig, disturbance: DisturbanceFn, seed: int) -> None:
        self.id = config.id
        self.vehicle = config.vehicle
        x, y, theta = config.initial_pose
        self.state: State = (float(x), float(y), float(theta), 0.0, 0.0, 0.0)
        current = config.current_mps2 if config.vehicle.kind in CURRENT_KINDS else 0.0
        self.disturbance = with_current(disturbance, current) if current else disturbance
        self.actuator_min = config.actuator_min
        self.actuator_max = config.actuator_max
        self.command: tuple[float, float] = (0.0, 0.0)
        self.commanded_at = 0.0
        """When the last valid command was applied [s] (the start counts as a zero command)."""
        self.unsent_s = 0.0
        """Of the time since then, how much was in steps whose sample went to no agent [s]."""
        self.noise = config.noise
        # The spawn key keeps this stream apart from the per-edge loss generators [seed, j, i].
        self.rng = (np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(config.id,)))
                    if config.noise.active else None)

    def draw(self, links: int) -> tuple[tuple[float, ...], list[tuple[float, float, float]]]:
        """One instant's noise: on the own motion (``SensorNoise.motion_std`` order) and on the
        ranging of each incoming edge, by slot (dx, dy, dtheta)."""
        n, rng = self.noise, self.rng
        assert rng is not None, "draw() is for active noise only"
        values = rng.standard_normal(7 + 3 * links).tolist()
        motion = tuple(sigma * v for sigma, v in zip(n.motion_std, values))
        position, heading = n.relative_position_m, n.relative_heading_rad
        ranging = [(position * values[k], position * values[k + 1], heading * values[k + 2])
                   for k in range(7, 7 + 3 * links, 3)]
        return motion, ranging


def _noisy_motion(motion: Motion, noise: Sequence[float]) -> Motion:
    """The motion as the agent senses it: ``noise`` (``SensorNoise.motion_std`` order) on every field but t."""
    heading, v_x, v_y, omega, dv_x, dv_y, domega = noise
    return Motion(motion.t, motion.heading + heading, motion.v_x + v_x, motion.v_y + v_y, motion.omega + omega,
                  motion.dv_x + dv_x, motion.dv_y + dv_y, motion.domega + domega)


class _Link:
    """One edge with its faults and, if it has a delay, a history of samples."""

    def __init__(self, config: EdgeConfig, faults: list[FaultConfig], seed: int, period: float) -> None:
        self.source, self.target = config.source, config.target
        self.weight = float(config.weight)
        self.offset = config.offset
        self.breaks = [f for f in faults if f.kind == "break"]
        self.losses = [f for f in faults if f.kind == "loss"]
        self.delays = [(f, round(f.value / period)) for f in faults if f.kind == "delay"]
        self.rng = np.random.default_rng([seed, config.source, config.target]) if self.losses else None
        depth = max((steps for _, steps in self.delays), default=0)
        self.history: deque[NeighborSample] | None = deque(maxlen=depth + 1) if depth else None
        self.last_delivered = -math.inf

    def broken(self, t: float) -> bool:
        """True while a break is active: the edge is out of force."""
        return bool(self.breaks) and any(f.active(t) for f in self.breaks)

    def deliver(self, sample: NeighborSample, t: float) -> NeighborSample | None:
        """The sample this edge delivers at t, given the one taken now; None if nothing arrives."""
        if self.history is not None:
            self.history.append(sample)
        if self.broken(t):
            return None
        steps = max((steps for f, steps in self.delays if f.active(t)), default=0) if self.delays else 0
        if steps:
            history = self.history
            assert history is not None  # kept whenever the edge has a delay
            if steps >= len(history):
                return None
            sample = history[-1 - steps]
        if self.losses:
            rng = self.rng
            assert rng is not None  # made with the losses
            for loss in self.losses:
                if loss.active(t) and rng.random() < loss.value:
                    return None
        if sample.t <= self.last_delivered:  # a delay began: the older samples are overtaken
            return None
        self.last_delivered = sample.t
        return sample


def _renormalised(links: Sequence[_Link]) -> dict[int, float]:
    """w_ij / sum of the links' w_ij, by source (Eq. (5)'s weights over the edges in force)."""
    total = sum(link.weight for link in links)
    return {link.source: link.weight / total for link in links}


class World:
    """All plants, measurements, link faults, command guards and the ground truth (Eq. (5)).

    :param config: the world to simulate.
    :raises WorldConfigError: if the configuration is inconsistent.
    """

    def __init__(self, config: WorldConfig) -> None:
        validate(config)
        self.config = config
        self._period = float(config.control_period_s)
        self._k = 0
        caches: dict[tuple[str, str, str], tuple[DisturbanceFn, dict]] = {}
        self._plants: dict[int, _Plant] = {}
        for agent in sorted(config.agents, key=lambda a: a.id):
            delta_x, delta_y, delta_omega = agent.disturbance
            texts = (delta_x, delta_y, delta_omega)
            if texts not in caches:
                caches[texts] = _disturbance_cache(texts, f"agent {agent.id}")
            self._plants[agent.id] = _Plant(agent, caches[texts][0], config.seed)
        self._caches = [cache for _, cache in caches.values()]
        self._virtual_path = config.leader.path if config.leader.type == "virtual" else None
        faults: dict[tuple[int, int], list[FaultConfig]] = {}
        for fault in config.faults:
            faults.setdefault((fault.source, fault.target), []).append(fault)
        self._links = [_Link(e, faults.get((e.source, e.target), []), config.seed, self._period)
                       for e in sorted(config.edges, key=lambda e: (e.target, e.source))]
        self._incoming: dict[int, list[_Link]] = {}
        for link in self._links:
            self._incoming.setdefault(link.target, []).append(link)
        self._slot = {(link.source, link.target): slot
                      for links in self._incoming.values() for slot, link in enumerate(links)}
        """Index of each edge among its target's incoming edges (its place in the noise draw)."""
        self._edge = {(link.source, link.target): link for link in self._links}
        self._nominal_weights = {i: _renormalised(links) for i, links in self._incoming.items()
                                 if not any(link.breaks for link in links)}
        """The weights of every agent none of whose edges can break, computed once: they hold while
        no vehicle is silenced."""
        self._measurement: Measurement | None = None
        self._divergence: Divergence | None = None
        self.rejected: dict[int, int] = {i: 0 for i in self._plants}
        """Number of rejected commands per agent."""
        self._silent: set[int] = set()
        self.timed_out: set[int] = set()
        """Agents whose actuator watchdog holds them now (their command is older than command_timeout_s)."""

    @property
    def t(self) -> float:
        """The current time t_k = k * control_period_s [s]."""
        return self._k * self._period

    @property
    def agent_ids(self) -> tuple[int, ...]:
        """Ids of the agents with a plant, ascending."""
        return tuple(self._plants)

    def state(self, agent_id: int) -> State:
        """The true state [x, y, theta, v_x, v_y, omega] of an agent with a plant."""
        return self._plant(agent_id).state

    def _plant(self, agent_id: int) -> _Plant:
        plant = self._plants.get(agent_id)
        if plant is None:
            raise WorldError(f"agent {agent_id} has no plant (agents: {', '.join(map(str, self._plants))})")
        return plant

    # -- liveness -------------------------------------------------------------------------------

    def set_silent(self, agent_id: int, silent: bool) -> None:
        """Agent j's node is dead (``silent``) or alive again: its outgoing edges deliver nothing meanwhile.

        Takes effect from the next instant measured (the current one, once measured, is kept).

        :raises WorldError: for an id that is no vehicle of the world.
        """
        self._plant(agent_id)
        if silent:
            self._silent.add(agent_id)
        else:
            self._silent.discard(agent_id)

    @property
    def silent(self) -> frozenset[int]:
        """Agents whose broadcast is silenced now."""
        return frozenset(self._silent)

    def command_age(self, agent_id: int) -> float:
        """How old agent i's last valid command is at the current instant [s]."""
        return self.t - self._plant(agent_id).commanded_at

    # -- measurements ---------------------------------------------------------------------------

    def _motion(self, agent_id: int, t: float) -> tuple[float, float, float, Motion]:
        """World position and motion of any agent (a virtual leader included) at t."""
        plant = self._plants.get(agent_id)
        if plant is None:
            path = self._virtual_path
            assert path is not None, f"agent {agent_id} has neither a plant nor a virtual path"
            x, y = path.position(t)
            ref = reference_motion(path, t)
            return x, y, ref.heading, ref
        state = plant.state
        deriv = plant.vehicle.plant_derivative(state, plant.command, plant.disturbance(t))
        return state[0], state[1], state[2], Motion(t, state[2], state[3], state[4], state[5],
                                                    deriv[3], deriv[4], deriv[5])

    def measure(self) -> Measurement:
        """What the world offers at the current instant (taken once per instant, then cached).

        :returns: own motions, delivered link samples, links_up and a vehicle leader's GNSS.
        """
        if self._measurement is not None and self._measurement.t == self.t:
            return self._measurement
        t = self.t
        poses: dict[int, tuple[float, float, float, Motion]] = {i: self._motion(i, t) for i in self._plants}
        if self._virtual_path is not None:
            poses[LEADER_ID] = self._motion(LEADER_ID, t)
        ranging: dict[int, list[tuple[float, float, float]]] = {}
        for i, plant in self._plants.items():
            if plant.rng is not None:
                motion_noise, ranging[i] = plant.draw(len(self._incoming.get(i, ())))
                x, y, theta, m = poses[i]
                poses[i] = (x, y, theta, _noisy_motion(m, motion_noise))
        links: dict[tuple[int, int], NeighborSample] = {}
        links_up: dict[int, list[int]] = {i: [] for i in self._plants}
        silent = self._silent
        for link in self._links:
            x_j, y_j, theta_j, motion_j = poses[link.source]
            x_i, y_i, theta_i, _ = poses[link.target]
            c, s = math.cos(theta_i), math.sin(theta_i)
            ex, ey = x_j - x_i, y_j - y_i
            dx, dy, dtheta = c * ex + s * ey, -s * ex + c * ey, theta_j - theta_i
            noise = ranging.get(link.target)
            if noise is not None:
                n_dx, n_dy, n_dtheta = noise[self._slot[(link.source, link.target)]]
                dx, dy, dtheta = dx + n_dx, dy + n_dy, dtheta + n_dtheta
            taken = NeighborSample(link.source, RelativePose(dx, dy, wrap_angle(dtheta)), motion_j)
            # The history and the loss draws advance whether or not the source is silent.
            delivered = link.deliver(taken, t)
            if delivered is not None and link.source not in silent:
                links[(link.source, link.target)] = delivered
                links_up[link.target].append(link.source)
        leader = self._plants.get(LEADER_ID)
        gnss = (leader.state[0], leader.state[1]) if leader is not None else None
        self._measurement = Measurement(t, {i: pose[3] for i, pose in poses.items() if i in self._plants},
                                        links, {i: tuple(sorted(up)) for i, up in links_up.items()}, gnss)
        return self._measurement

    # -- stepping -------------------------------------------------------------------------------

    def _guard(self, plant: _Plant, command: Sequence[float], t: float) -> CommandRejected | None:
        """None if the command may reach the plant, else why not."""
        names = plant.vehicle.actuator_names
        try:
            values = tuple(map(float, command))
        except (TypeError, ValueError):
            return CommandRejected(plant.id, t, (), f"not a sequence of numbers: {command!r}")
        reason = None
        if len(values) != len(names):
            reason = f"expected {len(names)} actuator values ({', '.join(names)}), got {len(values)}"
        elif not all(map(math.isfinite, values)):
            reason = "not finite: " + ", ".join(f"{n} = {v}" for n, v in zip(names, values))
        else:
            for n, v, low, high in zip(names, values, plant.actuator_min or (-math.inf,) * 2,
                                       plant.actuator_max or (math.inf,) * 2):
                if v < low:
                    reason = f"{n} = {v:g} below its minimum {low:g}"
                    break
                if v > high:
                    reason = f"{n} = {v:g} above its maximum {high:g}"
                    break
        return None if reason is None else CommandRejected(plant.id, t, values, reason)

    def step(self, commands: Mapping[int, Sequence[float]], sample_sent: bool = True) -> list[CommandRejected]:
        """Apply the commands and integrate every plant over one control period.

        A command with a non-finite value, the wrong length or a value outside the agent's
        actuator limits never reaches the plant: it is rejected, counted in ``rejected`` and
        the agent's last valid command is held; so is the last command of an agent that sent none,
        until the actuator watchdog (``command_timeout_s``) applies ``on_command_timeout``.

        :param commands: physical inputs per agent id, in ``vehicle.actuator_names`` order.
        :param sample_sent: False when the sample of this instant went to no agent (a realtime step
            that the simulator integrated late, while catching up: docs/realtime.md). No agent
            could answer it, so it does not age any command for the watchdog: the watchdog
            takes a vehicle whose agent failed to answer, not one whose simulator fell behind.
        :returns: the rejected commands of this step (for the node to log).
        :raises WorldError: for a command to an agent without a plant.
        :raises Divergence: "diverged: agent N at t = X.XXX s" when a state is not finite or a
            body speed exceeds ``max_speed_mps``; the world is left at that instant (its ground
            truth is available) and every later ``step`` raises the same.
        """
        if self._divergence is not None:
            raise self._divergence
        self.measure()  # link histories and loss draws must not depend on whether the caller measured
        t0 = self.t
        events = []
        for agent_id, command in commands.items():
            plant = self._plant(agent_id)
            rejected = self._guard(plant, command, t0)
            if rejected is None:
                plant.command = (float(command[0]), float(command[1]))
                plant.commanded_at, plant.unsent_s = t0, 0.0
            else:
                self.rejected[agent_id] += 1
                events.append(rejected)
        self._watchdog(t0)
        period, substep = self._period, self.config.max_substep_s
        if not sample_sent:
            for plant in self._plants.values():
                plant.unsent_s += period
        for plant in self._plants.values():
            plant.state = integrate(plant.vehicle, plant.state, plant.command, t0, period, plant.disturbance, substep)
        for cache in self._caches:
            cache.clear()
        self._k += 1
        bound = self.config.max_speed_mps
        for plant in self._plants.values():
            state = plant.state
            if not all(map(math.isfinite, state)) or math.hypot(state[3], state[4]) > bound:
                self._divergence = Divergence(f"diverged: agent {plant.id} at t = {self.t:.3f} s")
                raise self._divergence
        return events

    def _watchdog(self, t0: float) -> None:
        """Apply ``on_command_timeout`` to every vehicle whose last valid command is too old at t0
        (counting only the steps whose sample went out, see ``step``)."""
        timeout = self.config.command_timeout_s
        if timeout is None:
            return
        for plant in self._plants.values():
            if t0 - plant.commanded_at - plant.unsent_s > timeout + _TIME_TOLERANCE_S:
                self.timed_out.add(plant.id)
                if self.config.on_command_timeout == "zero":
                    plant.command = (0.0, 0.0)
            else:
                self.timed_out.discard(plant.id)

    # -- ground truth ---------------------------------------------------------------------------

    def weights_in_force(self, agent_id: int) -> dict[int, float]:
        """w_ij renormalised over agent i's edges that are not broken now (Eq. (5)).

        An edge from a silenced (dead) source counts as broken. Loss and delay do not change the
        weights. With every edge broken the nominal weights are kept, so the formation error still
        says how far the agent is from its place.

        :returns: source id -> weight, summing to 1; empty for the leader.
        """
        return dict(self._weights_in_force(agent_id))

    def _weights_in_force(self, agent_id: int) -> Mapping[int, float]:
        """:meth:`weights_in_force`, possibly the shared precomputed dict (read it, never change it)."""
        if not self._silent and agent_id in self._nominal_weights:
            return self._nominal_weights[agent_id]
        links = self._incoming.get(agent_id, [])
        t = self.t
        return _renormalised([link for link in links if not link.broken(t) and link.source not in self._silent]
                             or links)

    def ground_truth(self) -> list[VehicleTruth]:
        """Every vehicle's true state at the current instant, the leader first.

        formation_error: x, y components are e_i = p_i - sum_j w_ij (p_j + d_ij(t)) (Eq. (5))
        with ``weights_in_force``; the theta component is wrap(theta_i - atan2(u_y, u_x)) with
        u = sum_j w_ij (p_j' + d_ij'(t)) the desired velocity, i.e. the heading error against
        the direction a vessel or robot points along at steady state (0 when |u| < 1e-6 m/s; for
        a PVTOL follower only indicative). The leader's is (0, 0, 0).

        :returns: one entry per vehicle; a virtual leader has vehicle_type ``virtual`` and no actuators.
        """
        t = self.t
        world: dict[int, tuple[float, float, float, float, float]] = {}
        truths: dict[int, tuple[int, str, float, float, float, float, float, float, tuple[float, ...]]] = {}
        if self._virtual_path is not None:
            x, y = self._virtual_path.position(t)
            ref = reference_motion(self._virtual_path, t)
            c, s = math.cos(ref.heading), math.sin(ref.heading)
            world[LEADER_ID] = (x, y, ref.heading, c * ref.v_x - s * ref.v_y, s * ref.v_x + c * ref.v_y)
            truths[LEADER_ID] = (LEADER_ID, "virtual", x, y, ref.heading, ref.v_x, ref.v_y, ref.omega, ())
        for plant in self._plants.values():
            x, y, theta, v_x, v_y, omega = plant.state
            c, s = math.cos(theta), math.sin(theta)
            world[plant.id] = (x, y, theta, c * v_x - s * v_y, s * v_x + c * v_y)
            truths[plant.id] = (plant.id, plant.vehicle.kind, x, y, theta, v_x, v_y, omega, plant.command)
        links = self._edge
        result = []
        for agent_id in sorted(truths):
            weights = self._weights_in_force(agent_id)
            if not weights:
                error = (0.0, 0.0, 0.0)
            else:
                x_i, y_i, theta_i, _, _ = world[agent_id]
                qbar_x = qbar_y = u_x = u_y = 0.0
                for source, w in weights.items():
                    (d_x, d_y), (dd_x, dd_y), _ = links[(source, agent_id)].offset.evaluate(t)
                    x_j, y_j, _, vx_j, vy_j = world[source]
                    qbar_x += w * (x_j + d_x)
                    qbar_y += w * (y_j + d_y)
                    u_x += w * (vx_j + dd_x)
                    u_y += w * (vy_j + dd_y)
                heading_error = (wrap_angle(theta_i - math.atan2(u_y, u_x))
                                 if math.hypot(u_x, u_y) >= _MIN_DESIRED_SPEED_MPS else 0.0)
                error = (x_i - qbar_x, y_i - qbar_y, heading_error)
            result.append(VehicleTruth(*truths[agent_id], error))
        return result
