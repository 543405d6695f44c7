"""DDPG's update without autograd: hand-written forward and backward passes of the `MLP`s in
preallocated buffers (`FixedBatchPass`), one fused Adam kernel call per network (`FusedAdam`),
and the steps of `DDPG.update` and `DDPG.act` built from them (`KernelSteps`).

They exist for speed. On networks as small as this project's, the bookkeeping of autograd and
torch.optim around each operation costs more than its arithmetic; these do the same arithmetic
without it, in buffers allocated once. That is what makes guidewalk's DDPG faster than
Stable-Baselines3's, which `guidewalk bench train` measures at identical settings.

They compute what `rl.learning.ddpg` writes out with autograd through `MLP.forward` and
torch.optim.Adam, which `DDPGConfig(kernels=False)` runs instead: the same TD target, mean
squared TD error, actor loss -mean Q(s, mu(s)) and Adam steps, equal to float32 rounding
(tests/test_ddpg.py compares the two).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

import numpy as np
import torch
from numpy.typing import NDArray
from torch import Tensor, nn

if TYPE_CHECKING:
    from rl.learning.ddpg import DDPG, MLP

__all__ = ["FixedBatchPass", "FusedAdam", "KernelSteps"]

_add_relu_ = torch.ops.aten._add_relu_
"""In place x <- relu(x + bias): the fused op of torch's own CPU fusions."""


class FixedBatchPass:
    """An `MLP`'s forward and backward passes, written out by hand, on batches of one fixed
    size, in preallocated buffers and without autograd (call under torch.no_grad()).

    This is where the speed is: at 64-64, these passes and `FusedAdam` cut DDPG's update to two
    thirds of its time through autograd and torch.optim (the tests check both against those).
    Each layer's input is one buffer: the layer below writes its output straight into its
    columns, followed by the extra input's columns at `join`, so no concatenation is needed.
    Parameter gradients go into each parameter's `.grad`, which the caller preallocates and an
    optimiser reads. The parameters must be updated in place (optimisers, Polyak and
    `load_state_dict` do), not replaced.
    """

    def __init__(self, mlp: MLP, batch_size: int) -> None:
        # Held here because fetching parameters through nn.Module attributes is slow.
        self.weights = [layer.weight for layer in mlp.layers]
        self.biases = [layer.bias for layer in mlp.layers]
        self._weights_t = [w.t() for w in self.weights]
        self.n_extra, self.join, self.tanh = mlp.n_extra, mlp.join, mlp.tanh
        self.inputs = [torch.zeros(batch_size, w.shape[1]) for w in self.weights]
        """Each layer's input: the previous layer's ReLU output (the network input for layer 0),
        then the extra input's columns at layer `join`."""
        self.output = torch.zeros(batch_size, self.weights[-1].shape[0])
        n_main = [
            w.shape[1] - (self.n_extra if i == self.join else 0) for i, w in enumerate(self.weights)
        ]
        self._main = [x[:, :n] for x, n in zip(self.inputs, n_main, strict=True)]
        self._extra = self.inputs[self.join][:, n_main[self.join] :]
        self._grad_main = [torch.zeros(batch_size, n) for n in n_main]
        self._grad_extra = torch.zeros(batch_size, self.n_extra)
        self._grad_output = torch.zeros_like(self.output)
        self._grad_weight_0_t = torch.zeros(self.weights[0].shape[1], self.weights[0].shape[0])

    def forward(self, x: Tensor, extra: Tensor | None = None) -> Tensor:
        """The network's output (the `output` buffer, valid until the next forward)."""
        self._main[0].copy_(x)
        if self.n_extra:
            self._extra.copy_(extra)
        w_t, b = self._weights_t, self.biases
        for i in range(len(w_t) - 1):
            # one pass for bias and ReLU after the product: addmm would first copy the bias
            # into the output (a pass of its own), then relu_ make another
            _add_relu_(torch.mm(self.inputs[i], w_t[i], out=self._main[i + 1]), b[i])
        torch.addmm(b[-1], self.inputs[-1], w_t[-1], out=self.output)
        return self.output.tanh_() if self.tanh else self.output

    def backward(
        self, grad_output: Tensor, param_grads: bool = True, extra_grad: bool = False
    ) -> Tensor:
        """Back-propagate dL/d(output) through the last forward: dL/dW and dL/db into the
        parameters' .grad if param_grads; returns the dL/d(extra) buffer, filled if extra_grad.
        It goes down only as far as these need (without param_grads, to layer `join`)."""
        g = grad_output
        if self.tanh:
            g = torch.ops.aten.tanh_backward.grad_input(
                g, self.output, grad_input=self._grad_output
            )
        lowest = 0 if param_grads else self.join
        for i in range(len(self.weights) - 1, lowest - 1, -1):
            w, b = self.weights[i], self.biases[i]
            if param_grads:
                if i == 0:  # for a narrow input MKL computes x^T g far faster than g^T x
                    torch.mm(self.inputs[0].t(), g, out=self._grad_weight_0_t)
                    w.grad.copy_(self._grad_weight_0_t.t())
                else:
                    torch.mm(g.t(), self.inputs[i], out=w.grad)
                torch.sum(g, 0, out=b.grad)
            n_main = self._main[i].shape[1]
            if extra_grad and i == self.join:
                torch.mm(g, w[:, n_main:], out=self._grad_extra)
            if i > lowest:
                grad = torch.mm(g, w[:, :n_main], out=self._grad_main[i])
                # ReLU's backward: pass the gradient where the layer's input (a ReLU output) > 0.
                g = torch.ops.aten.threshold_backward.grad_input(
                    grad, self._main[i], 0.0, grad_input=grad
                )
        return self._grad_extra


class FusedAdam:
    """Adam (Kingma & Ba 2015) with L2 weight decay, as torch.optim.Adam(fused=True) computes
    it, in one call of torch's fused kernel per step: on networks this small torch.optim's
    bookkeeping around that kernel costs more than the kernel (a fifth of an update at 64-64).
    It reads the gradients from the parameters' .grad."""

    def __init__(
        self, params: Iterable[nn.Parameter], lr: float, weight_decay: float = 0.0
    ) -> None:
        self.params = list(params)
        self.lr, self.weight_decay = lr, weight_decay
        self.exp_avgs = [torch.zeros_like(p) for p in self.params]
        self.exp_avg_sqs = [torch.zeros_like(p) for p in self.params]
        self.steps = torch.zeros(())
        """Steps taken, shared by all parameters (the kernel takes it once per parameter)."""

    @torch.no_grad()
    def step(self) -> None:
        self.steps.add_(1.0)
        torch._fused_adam_(
            self.params,
            [p.grad for p in self.params],
            self.exp_avgs,
            self.exp_avg_sqs,
            [],
            [self.steps] * len(self.params),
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
    """What a `DDPG` agent with config.kernels computes with its networks, through
    `FixedBatchPass`es of them and its `FusedAdam` optimisers: `act` is `DDPG.predict` for one
    observation; `td_target`, `critic_step` and `actor_step` are `DDPG.td_target`,
    `DDPG._critic_step` and `DDPG._actor_step`. Results are buffers that the next call of the
    same method overwrites."""

    def __init__(self, agent: DDPG) -> None:
        c = self.config = agent.config
        self.generator = agent.generator
        self.actor_optimizer, self.critic_optimizer = agent.actor_optimizer, agent.critic_optimizer
        for p in [*agent.actor.parameters(), *agent.critic.parameters()]:
            p.grad = torch.zeros_like(p)  # written by FixedBatchPass.backward, read by FusedAdam
        batch = c.batch_size
        self._actor_pass = FixedBatchPass(agent.actor, batch)
        self._critic_passes = [FixedBatchPass(q, batch) for q in agent.critic]
        self._actor_target_pass = FixedBatchPass(agent.actor_target, batch)
        self._critic_target_passes = [FixedBatchPass(q, batch) for q in agent.critic_target]
        self._act_pass = FixedBatchPass(agent.actor, 1)
        self._target = torch.zeros(batch, 1)
        self._grad_q = torch.zeros(batch, 1)
        self._target_policy_noise = torch.zeros(batch, agent.act_dim)

    @torch.no_grad()
    def act(self, obs: Tensor) -> NDArray[np.float32]:
        """mu(obs) for one observation."""
        return self._act_pass.forward(obs)[0].numpy().copy()

    @torch.no_grad()
    def td_target(self, rewards: Tensor, next_obs: Tensor, nonterminal: Tensor) -> Tensor:
        c = self.config
        next_actions = self._actor_target_pass.forward(next_obs)
        if c.target_policy_noise > 0.0:
            noise = self._target_policy_noise.normal_(
                0.0, c.target_policy_noise, generator=self.generator
            )
            next_actions.add_(noise.clamp_(-c.target_noise_clip, c.target_noise_clip))
            next_actions.clamp_(-1.0, 1.0)
        q1, *q2 = (q.forward(next_obs, next_actions) for q in self._critic_target_passes)
        next_q = torch.minimum(q1, q2[0], out=self._target) if q2 else q1
        return torch.addcmul(rewards, nonterminal, next_q, value=c.gamma, out=self._target)

    @torch.no_grad()
    def critic_step(self, obs: Tensor, actions: Tensor, target: Tensor) -> Tensor:
        batch = 1.0 / self.config.batch_size
        critic_losses = []
        for q in self._critic_passes:
            error = torch.sub(q.forward(obs, actions), target, out=self._grad_q)
            critic_losses.append(error.square().mean())
            q.backward(error.mul_(2.0 * batch))  # d mean(error^2) / dQ
        self.critic_optimizer.step()
        return sum(critic_losses[1:], critic_losses[0])

    @torch.no_grad()
    def actor_step(self, obs: Tensor) -> Tensor:
        batch = 1.0 / self.config.batch_size
        q = self._critic_passes[0]
        loss = -q.forward(obs, self._actor_pass.forward(obs)).mean()
        dq_da = q.backward(self._grad_q.fill_(-batch), param_grads=False, extra_grad=True)
        self._actor_pass.backward(dq_da)
        self.actor_optimizer.step()
        return loss
