"""DDPG's update without autograd, for K learners at once: hand-written forward and backward
passes of K stacked `MLP`s in preallocated buffers (`FixedBatchPass`), one fused Adam kernel call
per optimiser step of all K (`FusedAdam`), and the steps of `DDPG.update` and `DDPG.act` built
from them (`KernelSteps`).

They exist for speed. On networks as small as this project's, the bookkeeping of autograd and
torch.optim around each operation costs more than its arithmetic; these do the same arithmetic
without it, in buffers allocated once. That is what makes guidewalk's DDPG faster than
Stable-Baselines3's, which `guidewalk bench train` measures at identical settings.

K independent learners of one shape (`rl.learning.ddpg.DDPGBatch`, seeds trained together) share
the work further: `stack_mlps` moves their networks' parameters into [K, out, in] and [K, out]
tensors, of which each learner's parameters become slices, and each product of an update is one
batched `bmm`/`baddbmm` over the K learners. A lone `DDPG` is the same code with K = 1.

They compute what `rl.learning.ddpg` writes out with autograd through `MLP.forward` and
torch.optim.Adam, which `DDPGConfig(kernels=False)` runs instead: the same TD target, mean
squared TD error, actor loss -mean Q(s, mu(s)) and Adam steps, equal to float32 rounding
(tests/test_ddpg.py compares the two). Each learner of a stack computes what it would alone,
bit for bit on this project's machine (tests/test_ddpg_batch.py checks it): `FixedBatchPass`
picks its products and `FusedAdam` its tensors for that.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import torch
from numpy.typing import ArrayLike, NDArray
from torch import Tensor

if TYPE_CHECKING:
    from rl.envs.mirror import Mirror
    from rl.learning.ddpg import DDPG, MLP, DDPGConfig

__all__ = [
    "FixedBatchPass",
    "FusedAdam",
    "KernelSteps",
    "MLPStack",
    "check_mirror_maps",
    "stack_mlps",
]

_add_relu_ = torch.ops.aten._add_relu_
"""In place x <- relu(x + bias): the fused op of torch's own CPU fusions."""


def check_mirror_maps(config: DDPGConfig, mirror: Mirror | None) -> None:
    """ValueError for an update with the mirror loss but no mirror maps (an agent loaded to
    act has none)."""
    if config.mirror_loss and mirror is None:
        raise ValueError("the mirror loss needs the mirror maps: an env with mirror(), or mirror=")


def _stack(tensors: Sequence[Tensor]) -> Tensor:
    """One [K, ...] tensor of the values of `tensors`, which become its slices (views)."""
    stack = torch.stack([t.detach() for t in tensors])
    for k, t in enumerate(tensors):
        t.data = stack[k]
    return stack


@dataclass
class MLPStack:
    """K `MLP`s of one shape as stacked tensors, [K, out, in] weights and [K, out] biases, and
    their gradients, of which the networks' parameters and `.grad`s are the slices."""

    weights: list[Tensor]
    biases: list[Tensor]
    weight_grads: list[Tensor]
    bias_grads: list[Tensor]
    n_extra: int
    join: int
    tanh: bool

    @property
    def params(self) -> list[Tensor]:
        """Weights and biases, layer by layer: the order of `MLP.parameters()`."""
        return [t for pair in zip(self.weights, self.biases, strict=True) for t in pair]


def stack_mlps(mlps: Sequence[MLP]) -> MLPStack:
    """Move the parameters of `mlps` (one shape) into an `MLPStack`, with zero gradients that
    `FixedBatchPass.backward` writes and an optimiser reads. Parameters must afterwards be
    updated in place (optimisers, Polyak and `load_state_dict` do), not replaced."""
    first = mlps[0]
    stacks = []
    for name in ("weight", "bias"):
        for i in range(len(first.layers)):
            params = [getattr(m.layers[i], name) for m in mlps]
            stack = _stack(params)
            grad = torch.zeros_like(stack)
            for k, p in enumerate(params):
                p.grad = grad[k]
            stacks.append((stack, grad))
    n = len(first.layers)
    return MLPStack(
        weights=[s for s, _ in stacks[:n]],
        biases=[s for s, _ in stacks[n:]],
        weight_grads=[g for _, g in stacks[:n]],
        bias_grads=[g for _, g in stacks[n:]],
        n_extra=first.n_extra,
        join=first.join,
        tanh=first.tanh,
    )


class FixedBatchPass:
    """An `MLPStack`'s forward and backward passes, written out by hand, on [K, batch, .]
    inputs of one fixed batch size, in preallocated buffers and without autograd (call under
    torch.no_grad()).

    This is where the speed is: at 64-64, these passes and `FusedAdam` cut DDPG's update to two
    thirds of its time through autograd and torch.optim (the tests check both against those).
    Each layer's input is one buffer: the layer below writes its output straight into its
    columns, followed by the extra input's columns at `join`, so no concatenation is needed.
    Parameter gradients go into the stack's gradient tensors.
    """

    def __init__(self, stack: MLPStack, batch_size: int) -> None:
        self.stack = stack
        k = stack.weights[0].shape[0]
        self._weights_t = [w.transpose(1, 2) for w in stack.weights]
        self.n_extra, self.join, self.tanh = stack.n_extra, stack.join, stack.tanh
        self.inputs = [torch.zeros(k, batch_size, w.shape[2]) for w in stack.weights]
        """Each layer's input: the previous layer's ReLU output (the network input for layer 0),
        then the extra input's columns at layer `join`."""
        self.output = torch.zeros(k, batch_size, stack.weights[-1].shape[1])
        n_main = [
            w.shape[2] - (self.n_extra if i == self.join else 0)
            for i, w in enumerate(stack.weights)
        ]
        self._main = [x[:, :, :n] for x, n in zip(self.inputs, n_main, strict=True)]
        self._extra = self.inputs[self.join][:, :, n_main[self.join] :]
        self._grad_main = [torch.zeros(k, batch_size, n) for n in n_main]
        self._grad_extra = torch.zeros(k, batch_size, self.n_extra)
        self._grad_output = torch.zeros_like(self.output)
        self._grad_weight_0_t = torch.zeros_like(self._weights_t[0])
        # The forward products, chosen so that each network of a stack computes what it would
        # alone, bit for bit, and a lone one what it did before stacks existed. One network, or
        # one observation each (acting): torch.mm per network, since bmm computes products
        # under 400 multiply-adds in a loop of its own where mm calls MKL. Otherwise one bmm,
        # but a one-column layer (the critic's output) as the row out^T = w x^T, which MKL's
        # batched kernel rounds as mm rounds x w^T (where it rounds x w^T otherwise).
        outs = [*self._main[1:], self.output]
        biases = [b.unsqueeze(1) for b in stack.biases]
        layers = list(zip(self.inputs, self._weights_t, outs, biases, strict=True))
        self._outs, self._biases = outs, biases
        if k == 1 or batch_size == 1:
            self._mm, self._addmm = torch.mm, torch.addmm
            self._products = [[tuple(t[j] for t in layer) for j in range(k)] for layer in layers]
        else:
            self._mm, self._addmm = torch.bmm, torch.baddbmm
            self._products = [
                [(w_t.transpose(1, 2), x.transpose(1, 2), out.view(k, 1, batch_size), bias)]
                if w_t.shape[2] == 1
                else [(x, w_t, out, bias)]
                for x, w_t, out, bias in layers
            ]
        """Per layer, the (left, right, out, bias) of its products left @ right -> out."""

    def forward(self, x: Tensor, extra: Tensor | None = None) -> Tensor:
        """The networks' outputs (the `output` buffer, valid until the next forward)."""
        self._main[0].copy_(x)
        if self.n_extra:
            self._extra.copy_(extra)
        for i in range(len(self._products) - 1):
            for left, right, product, _ in self._products[i]:
                self._mm(left, right, out=product)
            # one pass for bias and ReLU after the products: addmm would first copy the bias
            # into the output (a pass of its own), then relu_ make another
            _add_relu_(self._outs[i], self._biases[i])
        for left, right, product, bias in self._products[-1]:
            self._addmm(bias, left, right, out=product)
        return self.output.tanh_() if self.tanh else self.output

    def backward(
        self, grad_output: Tensor, param_grads: bool = True, extra_grad: bool = False
    ) -> Tensor:
        """Back-propagate dL/d(output) through the last forward: dL/dW and dL/db into the
        stack's gradients if param_grads; returns the dL/d(extra) buffer, filled if extra_grad.
        It goes down only as far as these need (without param_grads, to layer `join`)."""
        g = grad_output
        if self.tanh:
            g = torch.ops.aten.tanh_backward.grad_input(
                g, self.output, grad_input=self._grad_output
            )
        s = self.stack
        lowest = 0 if param_grads else self.join
        for i in range(len(s.weights) - 1, lowest - 1, -1):
            w = s.weights[i]
            if param_grads:
                if i == 0:  # for a narrow input MKL computes x^T g far faster than g^T x
                    torch.bmm(self.inputs[0].transpose(1, 2), g, out=self._grad_weight_0_t)
                    s.weight_grads[0].copy_(self._grad_weight_0_t.transpose(1, 2))
                else:  # matmul: for a one-column layer it rounds each network's as mm would
                    product = torch.matmul if w.shape[1] == 1 else torch.bmm
                    product(g.transpose(1, 2), self.inputs[i], out=s.weight_grads[i])
                torch.sum(g, 1, out=s.bias_grads[i])
            n_main = self._main[i].shape[2]
            if extra_grad and i == self.join:
                torch.bmm(g, w[:, :, n_main:], out=self._grad_extra)
            if i > lowest:
                # a one-column layer's (the critic's output) is an outer product: mul rounds
                # it as bmm does, a third of the time
                product = torch.mul if w.shape[1] == 1 else torch.bmm
                grad = product(g, w[:, :, :n_main], out=self._grad_main[i])
                # ReLU's backward: pass the gradient where the layer's input (a ReLU output) > 0.
                g = torch.ops.aten.threshold_backward.grad_input(
                    grad, self._main[i], 0.0, grad_input=grad
                )
        return self._grad_extra


class FusedAdam:
    """Adam (Kingma & Ba 2015) with L2 weight decay, as torch.optim.Adam(fused=True) computes
    it, in one call of torch's fused kernel per step: on networks this small torch.optim's
    bookkeeping around that kernel costs more than the kernel (a fifth of an update at 64-64).
    It reads the gradients from the parameters' .grad.

    `FusedAdam.stack` makes one optimiser of several (one per learner of a batch): its step is
    one kernel call on all their tensors, each as its own step would take it (the kernel
    rounds a tensor's tail otherwise than its vectorised body, so a stacked [K, ...] tensor
    would not round as its slices), and each can still step alone."""

    def __init__(self, params: Iterable[Tensor], lr: float, weight_decay: float = 0.0) -> None:
        self.params = list(params)
        self.lr, self.weight_decay = lr, weight_decay
        self.exp_avgs = [torch.zeros_like(p) for p in self.params]
        self.exp_avg_sqs = [torch.zeros_like(p) for p in self.params]
        self.steps = torch.zeros(())
        """Steps taken, shared by all parameters (the kernel takes it once per parameter)."""
        self._counts = self.steps
        """What `step` increments: `steps`, or a stack's members' `steps` as one tensor."""
        self._steps = [self.steps] * len(self.params)

    @classmethod
    def stack(cls, optimizers: Sequence[FusedAdam]) -> FusedAdam:
        """One optimiser stepping all of `optimizers` (of one lr and weight decay) at once; their
        step counts become slices of one tensor, incremented in one call."""
        stacked = cls([], optimizers[0].lr, optimizers[0].weight_decay)
        stacked._counts = _stack([o.steps for o in optimizers])
        for o in optimizers:
            stacked.params += o.params
            stacked.exp_avgs += o.exp_avgs
            stacked.exp_avg_sqs += o.exp_avg_sqs
            stacked._steps += [o.steps] * len(o.params)
        return stacked

    @torch.no_grad()
    def step(self) -> None:
        self._counts.add_(1.0)
        torch._fused_adam_(
            self.params,
            [p.grad for p in self.params],
            self.exp_avgs,
            self.exp_avg_sqs,
            [],
            self._steps,
            lr=self.lr,
            beta1=0.9,
            beta2=0.999,
            weight_decay=self.weight_decay,
            eps=1e-8,
            amsgrad=False,
            maximize=False,
        )

    def state_dict(self) -> dict[str, Any]:
        """The step count and both moments: the live tensors, as torch's state_dicts give."""
        return {"steps": self.steps, "exp_avgs": self.exp_avgs, "exp_avg_sqs": self.exp_avg_sqs}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.steps.copy_(state["steps"])
        for ours, theirs in zip(
            self.exp_avgs + self.exp_avg_sqs, state["exp_avgs"] + state["exp_avg_sqs"], strict=True
        ):
            ours.copy_(theirs)


class KernelSteps:
    """What K `DDPG` agents of one config (but for their seeds) and spaces compute with their
    networks, through `FixedBatchPass`es of their stacked networks and stacked `FusedAdam`s:
    `act` is `DDPG.predict` for one observation each, `update` is `DDPG.update` for those of
    them that are due, `td_target` is `DDPG.td_target`. Each agent keeps its own generators,
    replay buffer and counters; `update` draws from each due agent's as its solo update would.
    Results are buffers that the next call of the same method overwrites.

    Building it moves the agents' parameters, gradients and Adam moments into the stacks (their
    values kept), so an agent belongs to the `KernelSteps` built last with it."""

    def __init__(self, agents: Sequence[DDPG]) -> None:
        self.agents = list(agents)
        c = self.config = agents[0].config
        shape = (c, agents[0].obs_dim, agents[0].act_dim)
        if any((a.config, a.obs_dim, a.act_dim) != shape for a in agents):
            raise ValueError("the learners of a batch need one config and one pair of spaces")
        n_critics = len(agents[0].critic)
        self.actor = stack_mlps([a.actor for a in agents])
        self.critics = [stack_mlps([a.critic[i] for a in agents]) for i in range(n_critics)]
        self.actor_target = stack_mlps([a.actor_target for a in agents])
        self.critic_targets = [
            stack_mlps([a.critic_target[i] for a in agents]) for i in range(n_critics)
        ]
        self.actor_optimizer = FusedAdam.stack([a.actor_optimizer for a in agents])
        self.critic_optimizer = FusedAdam.stack([a.critic_optimizer for a in agents])
        online = [self.actor, *self.critics]
        targets = [self.actor_target, *self.critic_targets]
        self._online = [p for s in online for p in s.params]
        self._targets = [p for s in targets for p in s.params]
        k, batch, obs_dim, act_dim = len(agents), c.batch_size, agents[0].obs_dim, agents[0].act_dim
        self._actor_pass = FixedBatchPass(self.actor, batch)
        self._critic_passes = [FixedBatchPass(q, batch) for q in self.critics]
        self._actor_target_pass = FixedBatchPass(self.actor_target, batch)
        self._critic_target_passes = [FixedBatchPass(q, batch) for q in self.critic_targets]
        self._act_pass = FixedBatchPass(self.actor, 1)
        self.mirror = agents[0].mirror
        if self.mirror is not None:  # mu of the mirrored minibatch, and a place for its grads
            m = self.mirror
            self._mirror_maps = tuple(
                torch.from_numpy(a) for a in (m.obs_perm, m.obs_sign, m.act_perm, m.act_sign)
            )
            self._mirror_pass = FixedBatchPass(self.actor, batch)
            self._grad_images = torch.zeros(k, batch, act_dim)
            self._actor_grads = [*self.actor.weight_grads, *self.actor.bias_grads]
            self._mirror_grads = [torch.zeros_like(g) for g in self._actor_grads]
            self._mirror_weights = torch.zeros(k, 1, 1)
        self.batch = tuple(torch.zeros(k, batch, n) for n in (obs_dim, act_dim, 1, obs_dim, 1))
        """(obs, actions, rewards, next_obs, nonterminal) of every agent's minibatch."""
        self._rows = [tuple(t[i] for t in self.batch) for i in range(k)]
        self._target = torch.zeros(k, batch, 1)
        self._grad_q = torch.zeros(k, batch, 1)
        self._target_policy_noise = torch.zeros(k, batch, act_dim)
        self._noise_rows = list(self._target_policy_noise)
        self._obs = torch.zeros(k, obs_dim)
        self._obs_rows = self._obs.numpy()  # numpy's row assignment casts and is fast
        self._priors: list[MLP | None] = []
        """The priors that `_prior_batch` stacks (held, so that none is another's by id)."""
        self._prior_batch: FixedBatchPass | None = None
        for i, agent in enumerate(agents):
            agent.index, agent._kernels = i, self

    @torch.no_grad()
    def act(self, observations: Mapping[int, ArrayLike]) -> NDArray[np.float32]:
        """mu(obs) of every agent, [K, act_dim], for `observations` by agent index (the other
        agents' rows are for their last observations)."""
        for i, obs in observations.items():
            self._obs_rows[i] = obs
        return self._act_pass.forward(self._obs.unsqueeze(1))[:, 0].numpy().copy()

    @torch.no_grad()
    def update(self, due: Sequence[int]) -> list[dict[str, Tensor]]:
        """`DDPG.update` of the agents at indices `due`: each samples its own minibatch; all
        K are computed together (the others' results are thrown away); returns their losses.
        When every agent is due and all have taken the same number of steps, each optimiser
        and the Polyak update make one call for all; otherwise each due agent's own."""
        check_mirror_maps(self.config, self.mirror)
        agents = self.agents
        for i in due:
            agents[i].buffer.sample(agents[i].rng, out=self._rows[i])
        together = len(due) == len(agents) and len({a.n_updates for a in agents}) == 1
        obs, actions, rewards, next_obs, nonterminal = self.batch
        target = self.td_target(rewards, next_obs, nonterminal, due)
        critic_losses = self._critic_step(obs, actions, target, due, together)
        losses = {i: {"critic_loss": critic_losses[i]} for i in due}
        for i in due:
            agents[i].n_updates += 1
        moved = [i for i in due if agents[i].n_updates % self.config.policy_delay == 0]
        if moved:
            acting = [i for i in moved if agents[i].n_updates > self.config.actor_start]
            actor_losses = self._actor_step(obs, acting, together) if acting else []
            if together:
                torch._foreach_lerp_(self._targets, self._online, self.config.tau)
            for i in moved:
                if not together:
                    agents[i].soft_update()
            for i in acting:
                losses[i]["actor_loss"] = actor_losses[i]
        return [losses[i] for i in due]

    @torch.no_grad()
    def td_target(
        self, rewards: Tensor, next_obs: Tensor, nonterminal: Tensor, due: Sequence[int]
    ) -> Tensor:
        """`DDPG.td_target` of every agent on [K, batch, .] tensors; target policy noise is
        drawn from the generators of the agents `due` only."""
        c = self.config
        next_actions = self._actor_target_pass.forward(next_obs)
        if c.target_policy_noise > 0.0:
            for i in due:
                self._noise_rows[i].normal_(
                    0.0, c.target_policy_noise, generator=self.agents[i].generator
                )
            noise = self._target_policy_noise
            next_actions.add_(noise.clamp_(-c.target_noise_clip, c.target_noise_clip))
            next_actions.clamp_(-1.0, 1.0)
        q1, *q2 = (q.forward(next_obs, next_actions) for q in self._critic_target_passes)
        next_q = torch.minimum(q1, q2[0], out=self._target) if q2 else q1
        return torch.addcmul(rewards, nonterminal, next_q, value=c.gamma, out=self._target)

    def _step(self, stacked: FusedAdam, own: str, due: Sequence[int], together: bool) -> None:
        if together:
            stacked.step()
        else:
            for i in due:
                getattr(self.agents[i], own).step()

    def _critic_step(
        self, obs: Tensor, actions: Tensor, target: Tensor, due: Sequence[int], together: bool
    ) -> list[Tensor]:
        """An Adam step of the due agents' critics on their mean squared TD errors; returns
        every agent's sum of those errors."""
        batch = 1.0 / self.config.batch_size
        critic_losses = []
        for q in self._critic_passes:
            error = torch.sub(q.forward(obs, actions), target, out=self._grad_q)
            critic_losses.append(error.square().mean((1, 2)))
            q.backward(error.mul_(2.0 * batch))  # d mean(error^2) / dQ
        self._step(self.critic_optimizer, "critic_optimizer", due, together)
        return list(sum(critic_losses[1:], critic_losses[0]).unbind())

    def _actor_step(self, obs: Tensor, due: Sequence[int], together: bool) -> list[Tensor]:
        """An Adam step of the due agents' actors on -mean Q(s, mu(s)) of the (first) critic;
        returns every agent's loss."""
        batch = 1.0 / self.config.batch_size
        q = self._critic_passes[0]
        actions = self._actor_pass.forward(obs)
        values = q.forward(obs, actions)
        loss = -values.mean((1, 2))
        dq_da = q.backward(self._grad_q.fill_(-batch), param_grads=False, extra_grad=True)
        if self.config.prior_loss and all(agent.prior is not None for agent in self.agents):
            loss += self._prior_gradient(obs, actions, values, dq_da)
        weights = [] if self.mirror is None else [a.mirror_weight for a in self.agents]
        if not any(weights):
            self._actor_pass.backward(dq_da)
        else:
            self._mirror_weights[:, 0, 0] = torch.tensor(weights)
            loss += self._mirror_backward(obs, actions, dq_da)
        self._step(self.actor_optimizer, "actor_optimizer", due, together)
        return list(loss.unbind())

    def _prior_gradient(
        self, obs: Tensor, actions: Tensor, values: Tensor, dq_da: Tensor
    ) -> Tensor:
        """Add the gradients of the prior's pull, w mean|Q| mean |mu(s) - mu_0(s)|^2
        (`DDPGConfig.prior_loss`), to dq_da (through `actions` = mu(obs)); returns it per
        agent."""
        diff = actions - self._prior_pass().forward(obs)
        weight = self.config.prior_loss * values.abs().mean((1, 2), keepdim=True)
        dq_da.add_(diff * weight * (2.0 / self.config.batch_size))
        return weight[:, 0, 0] * diff.square().sum(2).mean(1)

    def _prior_pass(self) -> FixedBatchPass:
        """The forward pass of the agents' stacked priors, built again when an agent's prior
        is another object (`DDPG.set_prior` makes a new one)."""
        priors = [agent.prior for agent in self.agents]
        if len(priors) != len(self._priors) or any(
            ours is not theirs for ours, theirs in zip(self._priors, priors, strict=True)
        ):
            self._priors = priors
            self._prior_batch = FixedBatchPass(stack_mlps(priors), self.config.batch_size)
        return self._prior_batch

    def _mirror_backward(self, obs: Tensor, actions: Tensor, dq_da: Tensor) -> Tensor:
        """The actor's gradients of -mean Q (dq_da, through `actions` = mu(obs)) plus those of
        the mirror-symmetry loss w mean |mu(s) - M_a mu(M_s s)|^2, which it returns per agent:
        the mirrored minibatch's pass writes its part, the minibatch's pass then overwrites
        the gradients with its own, and the first part is added back."""
        obs_perm, obs_sign, act_perm, act_sign = self._mirror_maps
        weight = self._mirror_weights  # [K, 1, 1]: each agent's `mirror_weight`
        images = self._mirror_pass.forward(obs[:, :, obs_perm] * obs_sign)
        diff = actions - images[:, :, act_perm] * act_sign
        scale = weight * (2.0 / self.config.batch_size)
        self._grad_images[:, :, act_perm] = diff * act_sign * -scale
        self._mirror_pass.backward(self._grad_images)
        torch._foreach_copy_(self._mirror_grads, self._actor_grads)
        self._actor_pass.backward(dq_da.add_(diff * scale))
        torch._foreach_add_(self._actor_grads, self._mirror_grads)
        return weight[:, 0, 0] * diff.square().sum(2).mean(1)
