"""DDPG: actions, the hand-written backward pass against autograd, one update against an
autograd reference, the hand-written kernels against the autograd fallback, Polyak updates,
the replay buffer and TD targets (truncation bootstraps, termination does not), exploration
noise, TD3's options, checkpoints that resume bit for bit, and learning Pendulum."""

import copy

import gymnasium as gym
import numpy as np
import pytest
import torch
import torch.nn.functional as F
from gymnasium.spaces import Box

from rl.envs.mirror import Mirror
from rl.learning.ddpg import DDPG, MLP, DDPGBatch, DDPGConfig, OrnsteinUhlenbeckNoise, ReplayBuffer
from rl.learning.ddpg_kernels import FixedBatchPass, stack_mlps

OBS_DIM, ACT_DIM = 5, 2
SPACES = (
    Box(-np.inf, np.inf, (OBS_DIM,), np.float32),
    Box(-1.0, 1.0, (ACT_DIM,), np.float32),
)
SMALL = {"hidden": (16, 16), "batch_size": 8, "buffer_size": 64, "learning_starts": 10}
MIRROR = Mirror(  # two legs' values swapped, one lateral value negated
    np.array([1, 0, 2, 4, 3]),
    np.array([1, 1, -1, 1, 1], np.float32),
    np.array([1, 0]),
    np.array([1, 1], np.float32),
)


def pendulum() -> gym.Env:
    return gym.wrappers.RescaleAction(gym.make("Pendulum-v1"), np.float32(-1.0), np.float32(1.0))


def fill(agent: DDPG, n: int, seed: int = 1) -> None:
    """n random transitions, every fifth one terminal."""
    rng = np.random.default_rng(seed)
    for i in range(n):
        agent.store(
            rng.standard_normal(agent.obs_dim),
            rng.uniform(-1.0, 1.0, agent.act_dim),
            float(rng.standard_normal()),
            rng.standard_normal(agent.obs_dim),
            terminated=i % 5 == 4,
            truncated=False,
        )


def parameters(agent: DDPG) -> list[torch.Tensor]:
    modules = (agent.actor, agent.critic, agent.actor_target, agent.critic_target)
    return [p.detach().clone() for m in modules for p in m.parameters()]


def tensors(state: object) -> list[torch.Tensor]:
    """The tensors in a (nested) state_dict, in order: a FusedAdam's step count and moments,
    or torch.optim.Adam's per-parameter step counts and moments."""
    if isinstance(state, torch.Tensor):
        return [state]
    if isinstance(state, dict):
        state = list(state.values())
    if isinstance(state, list | tuple):
        return [t for v in state for t in tensors(v)]
    return []


@pytest.mark.parametrize("kernels", [True, False])
def test_actions_are_float32_in_bounds(kernels):
    agent = DDPG(SPACES, DDPGConfig(**SMALL, gaussian_sigma=5.0, kernels=kernels), seed=0)
    obs = np.full(OBS_DIM, 100.0)
    warm_up = agent.act(obs, explore=True)
    agent.num_timesteps = agent.config.learning_starts
    noisy = [agent.act(obs, explore=True) for _ in range(20)]
    for action in [warm_up, *noisy, agent.act(obs, explore=False)]:
        assert action.shape == (ACT_DIM,) and action.dtype == np.float32
        assert np.all(np.abs(action) <= 1.0)
    assert any(np.any(np.abs(a) == 1.0) for a in noisy)  # sigma 5: clipped
    single, state = agent.predict(obs)
    batch, _ = agent.predict(np.stack([obs, -obs, np.zeros(OBS_DIM)]))
    assert state is None and batch.shape == (3, ACT_DIM)
    np.testing.assert_allclose(single, agent.act(obs, explore=False), rtol=1e-6)
    # a batch takes other matrix-product kernels: equal to float32 rounding of actions in [-1, 1]
    np.testing.assert_allclose(batch[0], single, rtol=1e-6, atol=1e-6)


def test_denormal_floats_are_flushed_unless_asked_not_to():
    def tiny_product() -> float:
        return (torch.tensor([1e-20]) * torch.tensor([1e-20])).item()  # 1e-40 is denormal

    DDPG(SPACES, DDPGConfig(**SMALL, flush_denormal=False))
    assert tiny_product() == pytest.approx(1e-40, rel=1e-2)
    DDPG(SPACES, DDPGConfig(**SMALL))
    assert tiny_product() == 0.0
    DDPG(SPACES, DDPGConfig(**SMALL, flush_denormal=None))  # leaves the setting alone
    assert tiny_product() == 0.0


def test_spaces_are_checked():
    with pytest.raises(ValueError, match="Box"):
        DDPG((SPACES[0], Box(-2.0, 2.0, (ACT_DIM,), np.float32)), DDPGConfig(**SMALL))
    with pytest.raises(ValueError, match="action_layer"):
        DDPGConfig(hidden=(8, 8), action_layer=2)


@pytest.mark.parametrize("join", [0, 1])
def test_hand_written_backward_matches_autograd(join):
    generator = torch.Generator().manual_seed(0)
    actor = MLP(OBS_DIM, (7, 6), ACT_DIM, generator, 0.1, tanh=True)
    critic = MLP(OBS_DIM, (7, 6), 1, generator, 0.1, n_extra=ACT_DIM, join=join)
    obs, action = torch.randn(4, OBS_DIM), torch.rand(4, ACT_DIM).requires_grad_()
    for net, extra in ((actor, None), (critic, action)):
        for p in net.parameters():
            p.grad = torch.zeros_like(p)
        out = net(obs, extra)
        grad_out = torch.randn_like(out)
        inputs = [*net.parameters(), *([] if extra is None else [extra])]
        expected = torch.autograd.grad(out, inputs, grad_out)
        batch_pass = FixedBatchPass(stack_mlps([net]), 4)  # a stack of K = 1 network
        stacked_extra = None if extra is None else extra.detach()[None]
        with torch.no_grad():
            torch.testing.assert_close(batch_pass.forward(obs[None], stacked_extra)[0], out)
            grad_extra = batch_pass.backward(grad_out[None], extra_grad=extra is not None)[0]
        for want, p in zip(expected, net.parameters(), strict=False):
            torch.testing.assert_close(p.grad, want)
        if extra is not None:
            torch.testing.assert_close(grad_extra, expected[-1])
            with torch.no_grad():  # only as far down as the action needs
                grad_extra = batch_pass.backward(
                    grad_out[None], param_grads=False, extra_grad=True
                )[0]
            torch.testing.assert_close(grad_extra, expected[-1])


def mirror_error(actor: MLP, obs: torch.Tensor) -> torch.Tensor:
    """Yu, Turk & Liu's mirror-symmetry loss: mean |mu(s) - M_a mu(M_s s)|^2."""
    m = MIRROR
    images = actor(obs[:, m.obs_perm] * torch.from_numpy(m.obs_sign))
    return (
        (actor(obs) - images[:, m.act_perm] * torch.from_numpy(m.act_sign)).square().sum(1).mean()
    )


@pytest.mark.parametrize(("mirror_loss", "prior_loss"), [(0.0, 0.0), (4.0, 0.0), (4.0, 0.4)])
@pytest.mark.parametrize("kernels", [True, False])
@pytest.mark.parametrize("twin_critics", [False, True])
def test_update_matches_an_autograd_reference(twin_critics, kernels, mirror_loss, prior_loss):
    """One update against the textbook: autograd, F.mse_loss, torch's plain Adam (and the
    mirror-symmetry loss and the prior's pull written out)."""
    config = DDPGConfig(
        **SMALL,
        twin_critics=twin_critics,
        critic_weight_decay=1e-2,
        tau=0.1,
        kernels=kernels,
        mirror_loss=mirror_loss,
        prior_loss=prior_loss,
    )
    agent = DDPG(SPACES, config, seed=0, mirror=MIRROR)
    fill(agent, 30)
    prior = copy.deepcopy(agent.actor)
    with torch.no_grad():
        for p in prior.parameters():
            p.add_(0.3 * torch.randn(p.shape, generator=torch.Generator().manual_seed(1)))
    agent.set_prior(prior.state_dict())
    actor, critic = copy.deepcopy(agent.actor), copy.deepcopy(agent.critic)
    actor_target, critic_target = (
        copy.deepcopy(agent.actor_target),
        copy.deepcopy(agent.critic_target),
    )
    index = copy.deepcopy(agent.rng).integers(0, agent.buffer.size, config.batch_size)
    b = agent.buffer
    obs, actions, rewards, next_obs, nonterminal = (
        torch.from_numpy(a[index]) for a in (b.obs, b.actions, b.rewards, b.next_obs, b.nonterminal)
    )
    losses = agent.update()

    with torch.no_grad():
        next_actions = actor_target(next_obs)
        next_q = torch.stack([q(next_obs, next_actions) for q in critic_target]).min(0).values
        target = rewards + config.gamma * nonterminal * next_q
    critic_loss = sum(F.mse_loss(q(obs, actions), target) for q in critic)
    critic_opt = torch.optim.Adam(critic.parameters(), config.critic_lr, weight_decay=1e-2)
    critic_opt.zero_grad()
    critic_loss.backward()
    critic_opt.step()
    q = critic[0](obs, actor(obs))
    pull = (actor(obs) - prior(obs).detach()).square().sum(1).mean()
    actor_loss = (
        -q.mean()
        + mirror_loss * mirror_error(actor, obs)
        + prior_loss * q.detach().abs().mean() * pull
    )
    actor_opt = torch.optim.Adam(actor.parameters(), config.actor_lr)
    actor_opt.zero_grad()
    actor_loss.backward()
    actor_opt.step()

    torch.testing.assert_close(losses["critic_loss"], critic_loss.detach())
    torch.testing.assert_close(losses["actor_loss"], actor_loss.detach())
    for ours, reference in ((agent.actor, actor), (agent.critic, critic)):
        for p, want in zip(ours.parameters(), reference.parameters(), strict=True):
            torch.testing.assert_close(p.detach(), want.detach())
    for ours, online, old in (
        (agent.actor_target, actor, actor_target),
        (agent.critic_target, critic, critic_target),
    ):
        for p, new, before in zip(
            ours.parameters(), online.parameters(), old.parameters(), strict=True
        ):
            torch.testing.assert_close(p, 0.9 * before + 0.1 * new.detach())


@pytest.mark.parametrize("updates", [1, 50])
@pytest.mark.parametrize("make", [DDPGConfig, DDPGConfig.td3], ids=["ddpg", "td3"])
def test_kernels_match_the_autograd_fallback(make, updates):
    """The same seed and config with and without the hand-written kernels give the same losses
    and networks, to float32 rounding, and draw the same random numbers. Measured largest
    differences, DDPG and TD3 alike: none after 1 update (bit for bit here); after 50, 6e-8 in
    the parameters (online and target) and 2.4e-7 in the losses."""
    options = {**SMALL, "critic_weight_decay": 1e-2, "action_layer": 1}
    runs = []
    for kernels in (True, False):
        agent = DDPG(SPACES, make(**options, kernels=kernels), seed=0)
        fill(agent, 40)
        initial = parameters(agent)
        runs.append((agent, [agent.update() for _ in range(updates)]))
    (fused, fused_losses), (plain, plain_losses) = runs
    assert plain._kernels is None
    assert not all(map(torch.equal, parameters(plain), initial))
    for p, want in zip(parameters(fused), parameters(plain), strict=True):
        torch.testing.assert_close(p, want, rtol=1e-5, atol=1e-6)
    for ours, theirs in zip(fused_losses, plain_losses, strict=True):
        assert ours.keys() == theirs.keys()  # the actor moves on the same updates
        for name, loss in ours.items():
            torch.testing.assert_close(loss, theirs[name], rtol=1e-5, atol=1e-6)
    assert fused.rng.bit_generator.state == plain.rng.bit_generator.state
    assert torch.equal(fused.generator.get_state(), plain.generator.get_state())


@pytest.mark.parametrize("kernels", [True, False])
def test_the_mirror_loss_makes_the_policy_symmetric(kernels):
    obs = torch.from_numpy(np.random.default_rng(2).standard_normal((256, OBS_DIM))).float()
    errors = []
    for weight in (0.0, 4.0):
        config = DDPGConfig(**SMALL, final_init=None, kernels=kernels, mirror_loss=weight)
        agent = DDPG(SPACES, config, seed=0, mirror=MIRROR)
        fill(agent, 60)
        before = float(mirror_error(agent.actor, obs).detach())
        for _ in range(300):
            agent.update()
        errors.append(float(mirror_error(agent.actor, obs).detach()) / before)
    # measured: the asymmetry grows 200-fold without the loss and falls to 0.045 of its start
    assert errors[0] > 10.0 and errors[1] < 0.1


@pytest.mark.parametrize("kernels", [True, False])
def test_a_mirror_loss_waits_for_its_start(kernels):
    obs = torch.from_numpy(np.random.default_rng(2).standard_normal((256, OBS_DIM))).float()
    agents = []
    for weight, start in ((0.0, 0), (4.0, 120), (4.0, 0)):
        config = DDPGConfig(
            **SMALL, final_init=None, kernels=kernels, mirror_loss=weight, mirror_loss_start=start
        )
        agents.append(DDPG(SPACES, config, seed=0, mirror=MIRROR))
        fill(agents[-1], 60)
        for _ in range(100):
            agents[-1].update()
    without, waiting, from_start = agents
    # until its start the delayed loss trains as none, bit for bit
    assert all(map(torch.equal, parameters(waiting), parameters(without)))
    assert waiting.mirror_weight == 0.0 and from_start.mirror_weight == 4.0
    fill(waiting, 60)  # past its start at 120 transitions
    before = float(mirror_error(waiting.actor, obs).detach())
    for _ in range(300):
        waiting.update()
    assert waiting.mirror_weight == 4.0
    assert float(mirror_error(waiting.actor, obs).detach()) < 0.2 * before
    with pytest.raises(ValueError, match="mirror_loss_start"):
        DDPGConfig(mirror_loss_start=-1)


@pytest.mark.parametrize("kernels", [True, False])
def test_a_mirror_loss_policy_loads_to_act_but_learns_only_with_mirror_maps(kernels, tmp_path):
    config = DDPGConfig(**SMALL, mirror_loss=1.0, kernels=kernels)
    trained = DDPG(SPACES, config, seed=0, mirror=MIRROR)
    fill(trained, 30)
    trained.update()
    trained.save(tmp_path / "policy.pt")
    loaded = DDPG.load(tmp_path / "policy.pt")  # as `guidewalk evaluate` loads it
    obs = np.ones(OBS_DIM, np.float32)
    np.testing.assert_array_equal(loaded.predict(obs)[0], trained.predict(obs)[0])
    fill(loaded, 30)
    with pytest.raises(ValueError, match="mirror maps"):
        loaded.update()
    with pytest.raises(ValueError, match="mirror maps"):
        DDPGBatch([loaded]).update([0])
    with pytest.raises(ValueError, match="mirror_loss"):
        DDPGConfig(mirror_loss=-1.0)


@pytest.mark.parametrize("tau", [0.0, 1.0])
def test_soft_update_extremes(tau):
    agent = DDPG(SPACES, DDPGConfig(**SMALL, tau=tau), seed=0)
    fill(agent, 30)
    targets_before = [p.clone() for p in agent._targets]
    agent.update()
    for target, online, before in zip(agent._targets, agent._online, targets_before, strict=True):
        assert torch.equal(target, online.detach() if tau == 1.0 else before)
    assert not all(torch.equal(a, b) for a, b in zip(agent._online, targets_before, strict=True))


def test_replay_buffer_wraps_around():
    buffer = ReplayBuffer(capacity=3, obs_dim=1, act_dim=1, batch_size=4)
    for i in range(5):
        buffer.add([i], [i / 10], float(i), [i + 1], terminated=i == 3)
    assert (buffer.pos, buffer.size) == (2, 3)
    np.testing.assert_array_equal(buffer.obs[:, 0], [3, 4, 2])
    np.testing.assert_array_equal(buffer.rewards[:, 0], [3, 4, 2])
    np.testing.assert_array_equal(buffer.nonterminal[:, 0], [0, 1, 1])
    obs, _, rewards, next_obs, _ = buffer.sample(np.random.default_rng(0))
    assert obs.shape == (4, 1) and set(obs[:, 0].tolist()) <= {2.0, 3.0, 4.0}
    torch.testing.assert_close(rewards, obs)
    torch.testing.assert_close(next_obs, obs + 1)
    restored = ReplayBuffer(capacity=3, obs_dim=1, act_dim=1, batch_size=4)
    restored.load_state_dict(buffer.state_dict())
    assert (restored.pos, restored.size) == (2, 3)
    np.testing.assert_array_equal(restored.next_obs, buffer.next_obs)


def test_td_target_bootstraps_on_truncation_not_termination():
    config = DDPGConfig(**{**SMALL, "batch_size": 3}, gamma=0.9)
    agent = DDPG(SPACES, config, seed=0)
    rng = np.random.default_rng(0)
    next_obs = rng.standard_normal((3, OBS_DIM)).astype(np.float32)
    flags = [(True, False), (False, True), (False, False)]  # terminated, truncated, neither
    for s, (terminated, truncated) in zip(next_obs, flags, strict=True):
        agent.store(np.zeros(OBS_DIM), np.zeros(ACT_DIM), 2.0, s, terminated, truncated)
    b = agent.buffer
    np.testing.assert_array_equal(b.nonterminal[:3, 0], [0.0, 1.0, 1.0])
    target = agent.td_target(
        *(torch.from_numpy(a[:3]) for a in (b.rewards, b.next_obs, b.nonterminal))
    )
    with torch.no_grad():
        s = torch.from_numpy(next_obs)
        q = agent.critic_target[0](s, agent.actor_target(s))[:, 0].numpy()
    np.testing.assert_allclose(
        target[:, 0].numpy(), [2.0, 2.0 + 0.9 * q[1], 2.0 + 0.9 * q[2]], rtol=1e-6
    )
    assert target[0, 0] == 2.0


def test_twin_critics_take_the_smaller_target_and_smoothing_is_clipped():
    config = DDPGConfig(**SMALL, twin_critics=True, target_policy_noise=10.0, target_noise_clip=0.3)
    agent = DDPG(SPACES, config, seed=0)
    rng = np.random.default_rng(0)
    rewards = torch.ones(8, 1)
    next_obs = torch.from_numpy(rng.standard_normal((8, OBS_DIM)).astype(np.float32))
    nonterminal = torch.ones(8, 1)
    generator = torch.Generator()
    generator.set_state(agent.generator.get_state())
    target = agent.td_target(rewards, next_obs, nonterminal).clone()
    with torch.no_grad():
        noise = torch.empty(8, ACT_DIM).normal_(0.0, 10.0, generator=generator).clamp(-0.3, 0.3)
        next_actions = (agent.actor_target(next_obs) + noise).clamp(-1.0, 1.0)
        q1, q2 = (q(next_obs, next_actions) for q in agent.critic_target)
    assert not torch.equal(q1, q2) and noise.abs().max() == 0.3
    torch.testing.assert_close(target, 1.0 + config.gamma * torch.minimum(q1, q2))


def test_ornstein_uhlenbeck_reverts_to_zero():
    theta, sigma = 0.15, 0.2
    noise = OrnsteinUhlenbeckNoise(theta, sigma, 20_000, np.random.default_rng(0))
    noise.x[:] = 1.0
    for t in range(1, 61):
        x = noise()
        if t in (5, 20, 60):  # E x_t = (1 - theta)^t, over 20000 independent processes
            assert abs(x.mean() - (1.0 - theta) ** t) < 0.02
    stationary = sigma / np.sqrt(1.0 - (1.0 - theta) ** 2)
    assert abs(x.std() / stationary - 1.0) < 0.03
    lag1 = np.corrcoef(x, noise())[0, 1]  # temporally correlated, unlike white noise
    assert abs(lag1 - (1.0 - theta)) < 0.02
    noise.reset()
    assert not noise.x.any()

    agent = DDPG(SPACES, DDPGConfig(**SMALL, noise="ou"), seed=0)
    agent.num_timesteps = agent.config.learning_starts
    agent.act(np.zeros(OBS_DIM), explore=True)
    assert agent.noise.x.any()
    agent.store(np.zeros(OBS_DIM), np.zeros(ACT_DIM), 0.0, np.zeros(OBS_DIM), False, True)
    assert not agent.noise.x.any()  # reset when the episode ends, truncated or terminated


def test_save_load_round_trip(tmp_path):
    agent = DDPG(pendulum(), DDPGConfig(**{**SMALL, "hidden": (32, 32)}, noise="ou"), seed=3)
    agent.learn(60)
    obs = np.random.default_rng(0).standard_normal((10, 3)).astype(np.float32)
    agent.save(tmp_path / "agent.pt")
    loaded = DDPG.load(tmp_path / "agent.pt")
    assert loaded.config == agent.config and loaded.num_timesteps == 60
    np.testing.assert_array_equal(loaded.predict(obs)[0], agent.predict(obs)[0])
    assert loaded.buffer.size == 0  # left out by default
    agent.save(tmp_path / "full.pt", include_buffer=True)
    full = DDPG.load(tmp_path / "full.pt", env=pendulum())
    np.testing.assert_array_equal(full.buffer.obs, agent.buffer.obs)
    full.learn(5)


@pytest.mark.parametrize("via", ["state_dict", "file"])
@pytest.mark.parametrize(
    "config",
    [
        DDPGConfig(**SMALL),
        DDPGConfig.td3(**SMALL, noise="ou"),
        DDPGConfig.td3(**SMALL, kernels=False),
    ],
    ids=["ddpg", "td3-ou", "td3-autograd"],
)
def test_checkpoint_resumes_bit_for_bit(config, via, tmp_path):
    """Train N steps, checkpoint, train M more; a fresh agent (another seed) loaded from the
    checkpoint on a copy of the env then takes the same actions and ends with the same bits."""

    def run(agent, env, obs, steps):
        actions = []
        for _ in range(steps):
            action = agent.act(obs, explore=True)
            next_obs, reward, terminated, truncated, _ = env.step(action)
            agent.observe(obs, action, float(reward), next_obs, terminated, truncated)
            obs = env.reset()[0] if terminated or truncated else next_obs
            actions.append(action)
        return obs, np.array(actions)

    env = pendulum()
    agent = DDPG(env, config, seed=0)
    obs, _ = run(agent, env, env.reset(seed=0)[0], 230)  # past an episode end (200)
    env_copy, obs_copy = copy.deepcopy(env), obs.copy()
    if via == "file":
        agent.save(tmp_path / "checkpoint.pt", include_buffer=True)
    else:
        checkpoint = agent.state_dict()
    _, actions = run(agent, env, obs, 60)

    if via == "file":
        resumed = DDPG.load(tmp_path / "checkpoint.pt")
    else:
        resumed = DDPG(env_copy, config, seed=1)
        resumed.load_state_dict(checkpoint)
    _, resumed_actions = run(resumed, env_copy, obs_copy, 60)
    np.testing.assert_array_equal(resumed_actions, actions)
    for p, q in zip(parameters(resumed), parameters(agent), strict=True):
        assert torch.equal(p, q)
    for name in ("actor_optimizer", "critic_optimizer"):
        ours, theirs = getattr(resumed, name).state_dict(), getattr(agent, name).state_dict()
        for a, b in zip(tensors(ours), tensors(theirs), strict=True):
            assert torch.equal(a, b)
    assert resumed.rng.bit_generator.state == agent.rng.bit_generator.state
    assert torch.equal(resumed.generator.get_state(), agent.generator.get_state())


def test_learn_stops_when_the_callback_says_so():
    agent = DDPG(pendulum(), DDPGConfig(**SMALL), seed=0)
    agent.learn(100, callback=lambda a, info: a.num_timesteps < 25)
    assert agent.num_timesteps == 25


def mean_return(agent: DDPG, episodes: int = 5) -> float:
    env = pendulum()
    returns = []
    for i in range(episodes):
        obs, _ = env.reset(seed=100 + i)
        total, done = 0.0, False
        while not done:
            obs, reward, terminated, truncated, _ = env.step(agent.predict(obs)[0])
            total, done = total + float(reward), terminated or truncated
        returns.append(total)
    return float(np.mean(returns))


@pytest.mark.slow
@pytest.mark.parametrize(
    ("config", "steps"),
    [
        (DDPGConfig(hidden=(64, 64), learning_starts=1000), 5000),
        (DDPGConfig.td3(hidden=(64, 64), learning_starts=1000), 6000),
    ],
    ids=["ddpg", "td3"],
)
def test_learns_pendulum(config, steps):
    """Random, zero and untrained policies score -1300 to -1400 on these starts; a swing-up -150.
    At these budgets seeds 0-4 reached -150 to -770 (DDPG; seed 0: -150) and -485 (TD3)."""
    agent = DDPG(pendulum(), config, seed=0)
    assert mean_return(agent) < -900
    agent.learn(steps)
    assert mean_return(agent) > -800
