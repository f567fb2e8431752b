"""One batched forward pass for frozen meta policies of many pool snapshots at once.

Why: in a tracker phase (and in fine-tuning) the 8 games each face a team drawn from a pool of up
to 41 snapshots, so a step holds up to 8 distinct target and 8 distinct distractor policies. Run
one by one through SB3's ``get_distribution`` that is ~16 small forward calls a step, each paying
Python and dispatch overhead for a handful of rows: in a profile of fine-tuning, 63 % of the time
went there. A :class:`SnapshotBank` keeps the parameters of every snapshot of one layout stacked in
tensors and runs all agents, whatever snapshot drives them, through one grouped pass: agents are
arranged as ``(snapshots in play, agents per snapshot)`` and every layer becomes one batched
matrix product with each group's own weights.

The pass is written out for the meta network of :mod:`sb3_avt.policies.meta` only (Bi-GRU over the
valid prefix of the poses, optional tracker-action one-hot, one actor LSTM, a linear actor head);
:func:`bankable` says whether a policy has that shape, and anything else stays with
:class:`~sb3_avt.common.actors.SB3Actor`. ``tests/test_snapshot_bank.py`` pins logits, states and
actions against sb3_contrib's ``get_distribution`` for a batch mixing snapshots, agent counts and
episode starts.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import torch as th

from sb3_avt.policies.meta import PoseSequenceExtractor, extra_inputs

_GRU_KEYS = ("weight_ih_l0", "weight_hh_l0", "bias_ih_l0", "bias_hh_l0")


def bankable(policy: Any) -> bool:
    """Whether ``policy`` is a meta policy the bank can run (extractor, LSTM and heads of that shape)."""
    extractor = getattr(policy, "features_extractor", None)
    lstm = getattr(policy, "lstm_actor", None)
    if not isinstance(extractor, PoseSequenceExtractor) or lstm is None:
        return False
    if extra_inputs(extractor):
        return False  # a tracker reading more than the poses (issues 14, 39) runs through SB3Actor
    pi_net = getattr(getattr(policy, "mlp_extractor", None), "policy_net", None)
    return (
        getattr(policy, "pi_features_extractor", extractor) is extractor
        and lstm.num_layers == 1
        and lstm.batch_first is False
        and pi_net is not None
        and not list(pi_net.parameters())
        and isinstance(getattr(policy, "action_net", None), th.nn.Linear)
    )


class SnapshotBank:
    """Stacked parameters of meta-policy snapshots, run in one grouped forward pass.

    A bank may mix roles whose networks have the same layout (target and distractor snapshots:
    both append the tracker's action); each snapshot keeps its own weights.

    Args:
        use_tracker_action: whether the extractor appends the tracker's action (target and
            distractor); every snapshot added must agree.
    """

    def __init__(self, use_tracker_action: bool) -> None:
        self.use_tracker_action = use_tracker_action
        self._params: list[dict[str, th.Tensor]] = []
        self._stacked: dict[str, th.Tensor] | None = None
        self._gathered: dict[tuple[int, ...], dict[str, th.Tensor]] = {}
        self.hidden_size: int | None = None
        self.max_agents: int | None = None

    def __len__(self) -> int:
        return len(self._params)

    def add(self, policy: Any) -> int:
        """Copy ``policy``'s parameters into the bank; returns its slot."""
        if not bankable(policy):
            raise TypeError(f"{type(policy).__name__} is not a meta policy the bank can run; use SB3Actor")
        extractor = policy.features_extractor
        if extractor.use_tracker_action != self.use_tracker_action:
            raise ValueError(
                f"snapshot has use_tracker_action={extractor.use_tracker_action}, the bank "
                f"{self.use_tracker_action}: one bank holds one network layout"
            )
        gru, lstm = extractor.gru, policy.lstm_actor
        if self.hidden_size is None:
            self.hidden_size, self.max_agents = lstm.hidden_size, extractor.max_agents
        elif (lstm.hidden_size, extractor.max_agents) != (self.hidden_size, self.max_agents):
            raise ValueError("snapshot's LSTM size or pose rows differ from the bank's")
        with th.no_grad():
            p = {f"gru_f_{k}": getattr(gru, k) for k in _GRU_KEYS}
            p |= {f"gru_b_{k}": getattr(gru, f"{k}_reverse") for k in _GRU_KEYS}
            p |= {f"lstm_{k}": getattr(lstm, k) for k in _GRU_KEYS}
            p |= {"head_weight": policy.action_net.weight, "head_bias": policy.action_net.bias}
            self._params.append({k: v.detach().to("cpu", th.float32).clone() for k, v in p.items()})
        self._stacked = None
        self._gathered.clear()
        return len(self._params) - 1

    def _stack(self) -> dict[str, th.Tensor]:
        if self._stacked is None:
            self._stacked = {k: th.stack([p[k] for p in self._params]) for k in self._params[0]}
        return self._stacked

    def _weights(self, stacked: dict[str, th.Tensor], uniq: th.Tensor) -> dict[str, th.Tensor]:
        """The stacked parameters of the snapshots in play, cached: the set changes only at resets."""
        key = tuple(uniq.tolist())
        cached = self._gathered.get(key)
        if cached is None:
            if len(self._gathered) >= 8:
                self._gathered.pop(next(iter(self._gathered)))
            cached = self._gathered[key] = {k: v[uniq] for k, v in stacked.items()}
        return cached

    @th.no_grad()
    def logits(
        self,
        obs: Mapping[str, np.ndarray],
        slots: np.ndarray,
        state: tuple[np.ndarray, np.ndarray],
        starts: np.ndarray,
    ) -> tuple[th.Tensor, tuple[th.Tensor, th.Tensor]]:
        """Action logits and next actor-LSTM state of a batch of agents.

        Args:
            obs: the grounded-state batch (``poses (B, rows, 5)``, ``mask (B, rows)``, and
                ``tracker_action (B, 7)`` when the role reads it).
            slots: ``(B,)`` bank slot of each agent's snapshot.
            state: actor-LSTM ``(h, c)``, each ``(B, hidden)``, entering this step.
            starts: ``(B,)`` episode starts (the state is zeroed first, as in sb3_contrib).

        Returns:
            ``logits (B, 7)`` and the new ``(h, c)``.
        """
        if not self._params:
            raise RuntimeError("the bank is empty: add() a snapshot first")
        P = self._stack()
        slots_t = th.as_tensor(np.asarray(slots), dtype=th.long)
        uniq, group = th.unique(slots_t, return_inverse=True)
        counts = th.bincount(group, minlength=len(uniq))
        n_groups, width, batch = len(uniq), int(counts.max()), len(slots_t)
        order = th.argsort(group, stable=True)
        rank = th.empty(batch, dtype=th.long)
        rank[order] = th.arange(batch) - (th.cumsum(counts, 0) - counts)[group[order]]
        W = self._weights(P, uniq)

        def grouped(x: th.Tensor) -> th.Tensor:  # (B, ...) -> (groups, width, ...), zero-padded
            out = x.new_zeros((n_groups, width, *x.shape[1:]))
            out[group, rank] = x
            return out

        poses = th.as_tensor(obs["poses"], dtype=th.float32)
        lengths = th.as_tensor(obs["mask"], dtype=th.float32).sum(1).round().long().clamp(1, poses.shape[1])
        x, n = grouped(poses), grouped(lengths)  # (U, G, T, F), (U, G)
        T = int(lengths.max())  # rows at or past every prefix change no state: skip them
        feats = [self._gru(x, n, W, "gru_f", range(T)), self._gru(x, n, W, "gru_b", range(T - 1, -1, -1))]
        if self.use_tracker_action:
            feats.append(grouped(th.as_tensor(obs["tracker_action"], dtype=th.float32)))
        feat = th.cat(feats, dim=-1)  # (U, G, 2 * 64 [+ 7])

        keep = 1.0 - th.as_tensor(np.asarray(starts), dtype=th.float32)[:, None]
        h = grouped(th.as_tensor(state[0], dtype=th.float32) * keep)
        c = grouped(th.as_tensor(state[1], dtype=th.float32) * keep)
        gates = th.baddbmm(
            (W["lstm_bias_ih_l0"] + W["lstm_bias_hh_l0"])[:, None],
            feat,
            W["lstm_weight_ih_l0"].transpose(1, 2),
        ) + th.bmm(h, W["lstm_weight_hh_l0"].transpose(1, 2))
        i, f, g, o = gates.chunk(4, dim=-1)
        c = th.sigmoid(f) * c + th.sigmoid(i) * th.tanh(g)
        h = th.sigmoid(o) * th.tanh(c)
        logits = th.baddbmm(W["head_bias"][:, None], h, W["head_weight"].transpose(1, 2))
        return logits[group, rank], (h[group, rank], c[group, rank])

    @staticmethod
    def _gru(
        x: th.Tensor, n: th.Tensor, W: dict[str, th.Tensor], name: str, steps: Sequence[int]
    ) -> th.Tensor:
        """One GRU direction over the valid prefix (rows ``t < n``) of each grouped sequence.

        Rows past the prefix leave the state untouched, so the forward direction ends on row
        ``n - 1`` and the backward one starts there from zeros: what ``pack_padded_sequence`` gives.
        The gates are PyTorch's GRU equations, written with as few tensor calls a step as possible
        (each costs more in dispatch than in arithmetic at these sizes).
        """
        U, G, T, F = x.shape
        w_hh = W[f"{name}_weight_hh_l0"].transpose(1, 2)
        hidden = w_hh.shape[1]
        gi = th.baddbmm(
            W[f"{name}_bias_ih_l0"][:, None],
            x.reshape(U, G * T, F),
            W[f"{name}_weight_ih_l0"].transpose(1, 2),
        ).reshape(U, G, T, 3 * hidden)
        b_hh = W[f"{name}_bias_hh_l0"][:, None]
        valid = (th.arange(T)[None, None, :] < n[..., None])[..., None]  # (U, G, T, 1)
        h = x.new_zeros((U, G, hidden))
        two = 2 * hidden
        for t in steps:
            gh = th.baddbmm(b_hh, h, w_hh)
            git = gi[:, :, t]
            rz = th.sigmoid(git[..., :two] + gh[..., :two])
            cand = th.tanh(git[..., two:] + rz[..., :hidden] * gh[..., two:])
            # (1 - z) * cand + z * h, kept only on the valid prefix
            h = th.where(valid[:, :, t], cand + rz[..., hidden:] * (h - cand), h)
        return h


class BankActor:
    """An :class:`~sb3_avt.common.actors.Actor` for one snapshot held in a :class:`SnapshotBank`.

    Behaves like ``SB3Actor`` (per-agent recurrent state, ``reset`` / ``forget``, sampled or most
    likely actions). Its ``batch_group`` (the bank) lets :class:`~sb3_avt.selfplay.vec_env.SelfPlayVecEnv`
    run all actors of one bank in a single :func:`act_many` call.
    """

    def __init__(self, bank: SnapshotBank, slot: int, deterministic: bool = False) -> None:
        self.bank = bank
        self.batch_group = bank
        self.slot = slot
        self.deterministic = deterministic
        self._state: dict[str, tuple[th.Tensor, th.Tensor] | None] = {}

    def reset(self, agents: Sequence[str]) -> None:
        for a in agents:
            self._state[a] = None

    def forget(self, agents: Sequence[str]) -> None:
        for a in agents:
            self._state.pop(a, None)

    def act(self, observations: Mapping[str, Any]) -> dict[str, int]:
        return act_many([(self, observations)])[0]


def act_many(requests: Sequence[tuple[BankActor, Mapping[str, Any]]]) -> list[dict[str, int]]:
    """Actions for several ``(actor, {agent: obs})`` requests on one bank, in one forward pass."""
    rows = [(actor, a, o) for actor, observations in requests for a, o in observations.items()]
    if not rows:
        return [{} for _ in requests]
    bank = rows[0][0].bank
    if any(actor.bank is not bank for actor, _, _ in rows):
        raise ValueError("act_many() takes actors of one bank")
    hidden = bank.hidden_size
    zeros = th.zeros(hidden)
    states = [actor._state.get(a) for actor, a, _ in rows]
    starts = np.array([s is None for s in states])
    h = th.stack([zeros if s is None else s[0] for s in states])
    c = th.stack([zeros if s is None else s[1] for s in states])
    keys = rows[0][2].keys()
    obs = {k: np.stack([o[k] for _, _, o in rows]) for k in keys}
    logits, (h, c) = bank.logits(obs, np.array([actor.slot for actor, _, _ in rows]), (h, c), starts)
    # Categorical(logits=logits).sample() without the distribution object: the same multinomial
    # draw from the softmax, minus its argument checks.
    sampled = th.multinomial(th.softmax(logits, dim=1), 1, True).flatten().tolist()
    greedy = logits.argmax(dim=1).tolist()
    out: dict[int, dict[str, int]] = {id(actor): {} for actor, _ in requests}
    for k, ((actor, a, _), hk, ck) in enumerate(zip(rows, h.unbind(0), c.unbind(0), strict=True)):
        actor._state[a] = (hk, ck)
        out[id(actor)][a] = greedy[k] if actor.deterministic else sampled[k]
    return [out[id(actor)] for actor, _ in requests]
