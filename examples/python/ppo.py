"""A short PPO (PyTorch, Debian's python3-torch) on vertiport.VectorEnv, evaluated with the
metrics of `vertiport run` (vertiport.evaluate: episodes 0..N-1 of the seed, the C++ summary).

    PYTHONPATH=build/python /usr/bin/python3 examples/python/ppo.py --iterations 30

Decentralised actor, parameters shared by every UAV (SPEC section 4): a DeepSet over the
padded entity rows (masked mean) next to the ego features, a Gaussian head squashed into the
a_max box; the critic has the same architecture. Truncation at the horizon is treated as an
end (no bootstrap): the final observation is gone after VectorEnv's auto-reset.

--check CONTROLLER (default potential) first evaluates a C++ controller both ways, through
the Python loop and through `vertiport run`, and prints both summaries' rates: they are equal
because both fly the same episodes and summarise with the same code.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import torch
from torch import nn

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "build", "python"))
import vertiport  # noqa: E402

PAPER = os.path.join(ROOT, "data", "scenarios", "paper.yaml")


class DeepSetActorCritic(nn.Module):
    def __init__(self, layout, a_max, hidden=64, embed=32):
        super().__init__()
        self.k = layout["max_entities"]
        self.e0, self.m0 = layout["entities"][0], layout["entity_mask"][0]
        self.a_max = a_max

        def tower():
            return nn.ModuleDict({
                "phi": nn.Sequential(nn.Linear(9 + 15, hidden), nn.ReLU(), nn.Linear(hidden, embed), nn.ReLU()),
                "rho": nn.Sequential(nn.Linear(9 + embed, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU()),
            })

        self.actor, self.critic = tower(), tower()
        self.mu = nn.Linear(hidden, 3)
        self.value = nn.Linear(hidden, 1)
        self.log_std = nn.Parameter(torch.full((3,), -0.7))

    def _features(self, tower, obs):
        ego = obs[:, :9]
        ents = obs[:, self.e0:self.e0 + 15 * self.k].reshape(-1, self.k, 15)
        mask = obs[:, self.m0:self.m0 + self.k].unsqueeze(-1)
        z = tower["phi"](torch.cat([ego.unsqueeze(1).expand(-1, self.k, -1), ents], dim=-1))
        pooled = (z * mask).sum(1) / mask.sum(1).clamp(min=1.0)
        return tower["rho"](torch.cat([ego, pooled], dim=-1))

    def dist(self, obs):
        mean = torch.tanh(self.mu(self._features(self.actor, obs))) * self.a_max
        return torch.distributions.Normal(mean, self.log_std.exp())

    def v(self, obs):
        return self.value(self._features(self.critic, obs)).squeeze(-1)


def train(args):
    torch.manual_seed(args.seed)
    venv = vertiport.VectorEnv(args.envs, PAPER, seed=args.seed, **args.overrides)
    net = DeepSetActorCritic(venv.layout, venv.config["a_max"])
    opt = torch.optim.Adam(net.parameters(), lr=args.lr, betas=(0.9, 0.999))
    n, u, d = venv.observations.shape
    T = args.horizon
    obs_buf = torch.zeros(T, n, u, d)
    act_buf = torch.zeros(T, n, u, 3)
    logp_buf = torch.zeros(T, n, u)
    rew_buf = torch.zeros(T, n, u)
    end_buf = torch.zeros(T, n, u)
    valid_buf = torch.zeros(T, n, u, dtype=torch.bool)
    val_buf = torch.zeros(T + 1, n, u)
    obs_t = torch.from_numpy(venv.observations)          # shares memory with the env's buffer
    mask_t = torch.from_numpy(venv.agent_mask)
    rew_t, term_t, trunc_t = (torch.from_numpy(x) for x in (venv.rewards, venv.terminated, venv.truncated))
    act_np = venv.actions
    start = time.perf_counter()
    successes = collisions = ended = 0
    for it in range(args.iterations):
        with torch.no_grad():
            for t in range(T):
                obs_buf[t] = obs_t
                valid_buf[t] = mask_t
                flat = obs_buf[t].reshape(n * u, d)
                dist = net.dist(flat)
                a = dist.sample()
                logp_buf[t] = dist.log_prob(a).sum(-1).reshape(n, u)
                val_buf[t] = net.v(flat).reshape(n, u)
                act_buf[t] = a.reshape(n, u, 3)
                act_np[:] = act_buf[t].numpy()
                venv.step()
                rew_buf[t] = rew_t.float() * args.reward_scale
                end_buf[t] = (term_t | trunc_t).float()
                successes += int((venv.events & vertiport.envs.EVENT_SUCCESS).astype(bool).sum())
                collisions += int((venv.events & vertiport.envs.EVENT_COLLISION).astype(bool).sum())
                ended += int((venv.terminated | venv.truncated).sum())
            val_buf[T] = net.v(obs_t.reshape(n * u, d)).reshape(n, u)
            # GAE per (env, UAV) slot; a slot that ended has no successor value.
            adv = torch.zeros(T, n, u)
            last = torch.zeros(n, u)
            for t in reversed(range(T)):
                nonterminal = 1.0 - end_buf[t]
                delta = rew_buf[t] + args.gamma * val_buf[t + 1] * nonterminal - val_buf[t]
                last = delta + args.gamma * args.lam * nonterminal * last
                last = torch.where(valid_buf[t], last, torch.zeros_like(last))
                adv[t] = last
            ret = adv + val_buf[:T]
        v = valid_buf.reshape(-1)
        b_obs, b_act = obs_buf.reshape(-1, d)[v], act_buf.reshape(-1, 3)[v]
        b_logp, b_adv, b_ret = logp_buf.reshape(-1)[v], adv.reshape(-1)[v], ret.reshape(-1)[v]
        b_adv = (b_adv - b_adv.mean()) / (b_adv.std() + 1e-8)
        for _ in range(args.epochs):
            perm = torch.randperm(b_obs.shape[0])
            for i in range(0, len(perm), args.minibatch):
                idx = perm[i:i + args.minibatch]
                dist = net.dist(b_obs[idx])
                ratio = (dist.log_prob(b_act[idx]).sum(-1) - b_logp[idx]).exp()
                pg = -torch.min(ratio * b_adv[idx], ratio.clamp(1 - args.clip, 1 + args.clip) * b_adv[idx]).mean()
                vloss = 0.5 * (net.v(b_obs[idx]) - b_ret[idx]).pow(2).mean()
                loss = pg + vloss - args.entropy * dist.entropy().sum(-1).mean()
                opt.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(net.parameters(), 0.5)
                opt.step()
        if (it + 1) % args.log_every == 0 or it + 1 == args.iterations:
            print(f"iter {it + 1:4d}  agent steps {venv.agent_steps:9d}  missions ended {ended:6d}  "
                  f"success {successes / max(ended, 1):6.1%}  collision {collisions / max(ended, 1):6.1%}  "
                  f"wall {time.perf_counter() - start:6.1f} s", flush=True)
            successes = collisions = ended = 0
    return net


def policy_of(net):
    def policy(env, obs):
        agents = list(env.agents)
        with torch.no_grad():
            x = torch.from_numpy(np.stack([obs[a] for a in agents]))
            a = net.dist(x).mean.numpy().astype(np.float64)
        return {ag: a[i] for i, ag in enumerate(agents)}

    policy.__name__ = "python:ppo"
    return policy


def rates(s):
    return (f"success {s['success_rate']:.4f} collision {s['collision_rate']:.4f} timeout {s['timeout_rate']:.4f} "
            f"arrival mean {s['arrival_time_s']['mean']:.3f} s  episode reward mean {s['episode_reward']['mean']:.1f}")


def check_both_ways(name, episodes, seed, overrides):
    binary = os.path.join(ROOT, "build", "apps", "vertiport")
    py = vertiport.evaluate(name, PAPER, episodes=episodes, seed=seed, **overrides)
    print(f"{name} through the Python loop:  {rates(py)}")
    if overrides:
        print("(overrides given: `vertiport run` reads the scenario file only, comparison skipped)")
        return
    with tempfile.TemporaryDirectory() as out:
        subprocess.run([binary, "run", "--scenario", PAPER, "--controller", name, "--episodes", str(episodes),
                        "--seed", str(seed), "--out", out], check=True, capture_output=True)
        with open(os.path.join(out, "summary.json")) as f:
            cpp = json.load(f)
    print(f"{name} through `vertiport run`:  {rates(cpp)}")
    same = all(py[k] == cpp[k] for k in ("counts", "rates", "arrival_time_s", "episode_reward", "min_clearance_m",
                                          "boundary_violations", "env_steps"))
    print(f"identical counts, rates, arrival times, rewards, clearance, env steps: {same}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--iterations", type=int, default=30)
    ap.add_argument("--envs", type=int, default=32)
    ap.add_argument("--horizon", type=int, default=128, help="VectorEnv steps per iteration")
    ap.add_argument("--epochs", type=int, default=4)
    ap.add_argument("--minibatch", type=int, default=2048)
    ap.add_argument("--lr", type=float, default=3e-4)
    ap.add_argument("--gamma", type=float, default=0.99)
    ap.add_argument("--lam", type=float, default=0.95)
    ap.add_argument("--clip", type=float, default=0.2)
    ap.add_argument("--entropy", type=float, default=0.01)
    ap.add_argument("--reward-scale", type=float, default=0.01)
    ap.add_argument("--log-every", type=int, default=5)
    ap.add_argument("--seed", type=int, default=1000, help="training seed (disjoint from the evaluation seed)")
    ap.add_argument("--eval-episodes", type=int, default=20)
    ap.add_argument("--eval-seed", type=int, default=1)
    ap.add_argument("--check", default="potential", help="C++ controller evaluated both ways ('' to skip)")
    ap.add_argument("--save", default="", help="write the trained network's state_dict here")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="scenario override, e.g. --set num_nces=2 (see vertiport.OVERRIDES)")
    args = ap.parse_args()
    args.overrides = {k: float(v) for k, v in (s.split("=", 1) for s in args.set)}
    torch.set_num_threads(1)
    if args.check:
        check_both_ways(args.check, args.eval_episodes, args.eval_seed, args.overrides)
    net = train(args)
    if args.save:
        torch.save(net.state_dict(), args.save)
    s = vertiport.evaluate(policy_of(net), PAPER, episodes=args.eval_episodes, seed=args.eval_seed, **args.overrides)
    print(f"PPO policy ({args.eval_episodes} episodes, seed {args.eval_seed}): {rates(s)}")


if __name__ == "__main__":
    main()
