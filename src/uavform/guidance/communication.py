"""Imperfect communication on the graph's links: what each UAV knows of its neighbours.

The paper assumes every UAV knows its neighbours' exact states instantly. Here each UAV
broadcasts its (navigated) position and velocity every 1/``update_rate_hz`` to each graph
neighbour over a directed link j -> i. Each message is lost (Bernoulli, or bursty by a
two-state Gilbert-Elliott chain per link advanced at every broadcast) or delivered after
``latency_s`` plus a uniform jitter in [0, ``latency_jitter_s``]. A receiver keeps the
newest message it has (by send time; a late, older message does not overwrite a newer
one) and holds it, or extrapolates it to the present with the sent velocity
(``hold: extrapolate``). Until a first message arrives, the receiver knows the sender's
initial state (the formation is briefed before take-off).

The reference reaches the UAVs with access over the same kind of link (``reference_link``),
as if broadcast by a ground station; otherwise it is known exactly.

Faults (sim/faults.py) silence links: a lost UAV sends nothing from then on, and during a
link blackout nothing is sent or delivered on the links to and from the blacked-out UAV
(every link and the reference's under a blackout of all). A message in flight when its link
goes silent is lost. The receiver is not told: it holds (or extrapolates) what it last
received, and only the message's age (``ages``) shows the silence.

All draws come from one generator seeded by the run's seed: runs are deterministic (the
draws are made for silenced links too, so a fault changes nothing else on the other links).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uavform import streams
from uavform.config.scenario import Communication


@dataclass
class _Batch:
    """Messages broadcast at one instant on every link."""

    send_time: float
    deliver_time: np.ndarray  # (E,), inf where lost
    p: np.ndarray  # (E,3)
    v: np.ndarray  # (E,3)


class LinkSet:
    """Directed links src -> dst with their loss state, pending messages and last received."""

    def __init__(self, cfg: Communication, src: np.ndarray, dst: np.ndarray, p0, v0, rng):
        self.cfg = cfg
        self.src, self.dst = src, dst
        self.rng = rng
        self.period = 1.0 / cfg.update_rate_hz
        self.next_send = 0.0
        n_links = len(src)
        self.bad = np.zeros(n_links, dtype=bool)  # Gilbert-Elliott state per link
        self.stamp = np.zeros(n_links)
        self.p = np.array(p0, dtype=float)
        self.v = np.array(v0, dtype=float)
        self.pending: list[_Batch] = []
        self.sent = 0
        self.delivered = 0

    def _lost(self) -> np.ndarray:
        cfg = self.cfg.loss
        n_links = len(self.src)
        if cfg.model == "none":
            return np.zeros(n_links, dtype=bool)
        if cfg.model == "bernoulli":
            return self.rng.random(n_links) < cfg.probability
        flip = self.rng.random(n_links)
        self.bad = np.where(self.bad, flip >= cfg.burst_exit_probability, flip < cfg.burst_enter_probability)
        p_loss = np.where(self.bad, cfg.loss_in_burst, cfg.probability)
        return self.rng.random(n_links) < p_loss

    def update(self, t: float, p_send: np.ndarray, v_send: np.ndarray, silent: np.ndarray | None = None) -> None:
        """Broadcast if a send is due at ``t`` (p_send/v_send per link), then deliver;
        ``silent`` (per link) marks links on which nothing is sent or delivered now."""
        cfg = self.cfg
        if t + 1e-9 >= self.next_send:
            self.next_send = (np.floor((t + 1e-9) / self.period) + 1) * self.period
            lost = self._lost()
            delay = cfg.latency_s + cfg.latency_jitter_s * self.rng.random(len(self.src))
            if silent is not None:
                lost = lost | silent
                self.sent += int((~silent).sum())
            else:
                self.sent += len(self.src)
            self.pending.append(_Batch(t, np.where(lost, np.inf, t + delay), p_send.copy(), v_send.copy()))
        keep = []
        for batch in self.pending:
            if silent is not None:  # in flight when the link fell silent: lost
                batch.deliver_time = np.where(silent, np.inf, batch.deliver_time)
            arrived = (batch.deliver_time <= t + 1e-9) & (batch.send_time > self.stamp - 1e-12)
            arrived &= np.isfinite(batch.deliver_time)
            if arrived.any():
                self.p[arrived], self.v[arrived] = batch.p[arrived], batch.v[arrived]
                self.stamp[arrived] = batch.send_time
                self.delivered += int(arrived.sum())
                batch.deliver_time = np.where(arrived, np.inf, batch.deliver_time)
            if np.isfinite(batch.deliver_time).any():
                keep.append(batch)
        self.pending = keep

    def known(self, t: float):
        """What each link's receiver knows of its sender now: (p, v) per link."""
        if self.cfg.hold == "extrapolate":
            return self.p + self.v * (t - self.stamp)[:, None], self.v
        return self.p, self.v


class Network:
    """The communication of one run: neighbour views for the law, and the reference."""

    def __init__(self, cfg: Communication, laplacian: np.ndarray, reference_mask: np.ndarray,
                 p0: np.ndarray, v0: np.ndarray, ref_p0, ref_v, seed: int):
        self.cfg = cfg
        self.n = len(laplacian)
        rng = streams.generator("communication", seed)
        dst, src = np.nonzero(laplacian < 0)  # receiver i, sender j for each edge, both ways
        self.links = LinkSet(cfg, src, dst, p0[src], v0[src], rng)
        self.has_reference = reference_mask
        self.ref_targets = np.flatnonzero(reference_mask)
        self.ref_link = None
        if cfg.reference_link and len(self.ref_targets):
            k = len(self.ref_targets)
            self.ref_link = LinkSet(cfg, np.zeros(k, int), self.ref_targets,
                                    np.tile(ref_p0, (k, 1)), np.tile(ref_v, (k, 1)), rng)

    def neighbour_views(self, t: float, p: np.ndarray, v: np.ndarray, silent: np.ndarray | None = None):
        """(n, n, 3) arrays: row i holds what UAV i knows of each UAV (its own true row for j = i;
        non-neighbours' entries are unused by the law). ``silent`` (n,) marks the UAVs whose
        radio is silent now (lost or blacked out): nothing to or from them."""
        links = self.links
        on_silent = None if silent is None or not silent.any() else silent[links.src] | silent[links.dst]
        links.update(t, p[links.src], v[links.src], on_silent)
        kp, kv = links.known(t)
        view_p = np.broadcast_to(p, (self.n, self.n, 3)).copy()
        view_v = np.broadcast_to(v, (self.n, self.n, 3)).copy()
        view_p[links.dst, links.src] = kp
        view_v[links.dst, links.src] = kv
        return view_p, view_v

    def reference_views(self, t: float, ref_p: np.ndarray, ref_v: np.ndarray, silent: np.ndarray | None = None):
        """(n,3) reference position and velocity as each UAV with access knows them (the
        receivers in ``silent`` (n,) hear nothing now)."""
        p = np.tile(ref_p, (self.n, 1))
        v = np.tile(ref_v, (self.n, 1))
        if self.ref_link is not None:
            k = len(self.ref_targets)
            on_silent = None if silent is None or not silent.any() else silent[self.ref_targets]
            self.ref_link.update(t, np.tile(ref_p, (k, 1)), np.tile(ref_v, (k, 1)), on_silent)
            kp, kv = self.ref_link.known(t)
            p[self.ref_targets], v[self.ref_targets] = kp, kv
        return p, v

    def ages(self, t: float) -> np.ndarray:
        """(n, n): how old UAV i's latest message from neighbour j is, s (0 on the diagonal,
        NaN for non-neighbours)."""
        age = np.full((self.n, self.n), np.nan)
        np.fill_diagonal(age, 0.0)
        age[self.links.dst, self.links.src] = t - self.links.stamp
        return age

    def delivery_ratio(self) -> float:
        return self.links.delivered / self.links.sent if self.links.sent else 1.0
