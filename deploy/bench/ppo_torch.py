#!/usr/bin/env python3
"""The PyTorch (CPU) side of `darl bench nn`: one full PPO update on Hopper-sized nets,
the same shapes and work as ours (learner/src/ppo.rs): a 10,000-sample rollout (20 envs
x 500 steps, made-up transitions), V(s) and V(s') forwards, reward scaling by the return
std, GAE, then 10 epochs x 5 minibatches of 2,000: the policy (11 -> 256 -> 128 -> 3,
ReLU, ReLU, Tanh mean, state-independent log-std; clipped surrogate, per-minibatch
advantage normalization, gradient-norm clip 0.5, Adam 3e-4) and the value net (11 -> 256
-> 128 -> 1, MSE to the GAE returns, clip 0.5, Adam 1.5e-4). Prints one JSON line with
the best of 5 timed updates after a warm-up.
Usage: python ppo_torch.py --threads 1|2"""
import argparse, json, math, time
import numpy as np
import torch
from torch import nn

p = argparse.ArgumentParser()
p.add_argument("--threads", type=int, default=1)
args = p.parse_args()
torch.set_num_threads(args.threads)
torch.set_num_interop_threads(1)
torch.manual_seed(0)
rng = np.random.default_rng(0)

T, N, OD, AD = 500, 20, 11, 3
total = T * N
obs = torch.tensor(rng.uniform(-1, 1, (total, OD)), dtype=torch.float32)
next_obs = torch.tensor(rng.uniform(-1, 1, (total, OD)), dtype=torch.float32)
actions = torch.tensor(rng.uniform(-1, 1, (total, AD)), dtype=torch.float32)
logp_old = torch.tensor(rng.uniform(-1.5, -0.5, total) * AD, dtype=torch.float32)
rewards = rng.uniform(0, 1, total).astype(np.float32)
step = np.arange(total) // N
done = (step % 100 == 99)
terminated = (step % 300 == 299)


def mlp(out, last):
    return nn.Sequential(nn.Linear(OD, 256), nn.ReLU(), nn.Linear(256, 128), nn.ReLU(), nn.Linear(128, out), *last)


policy = mlp(AD, [nn.Tanh()])
log_std = nn.Parameter(torch.full((AD,), -0.5))
value = mlp(1, [])
pol_opt = torch.optim.Adam(list(policy.parameters()) + [log_std], lr=3e-4)
val_opt = torch.optim.Adam(value.parameters(), lr=1.5e-4)


def update():
    with torch.no_grad():
        v = value(obs).squeeze(1).numpy()
        v_next = value(next_obs).squeeze(1).numpy()
    # Reward scaling by the running std of the discounted return, then GAE (time-major).
    ret, scaled = np.zeros(N, np.float32), np.empty_like(rewards)
    for t in range(T):
        s = slice(t * N, (t + 1) * N)
        ret = ret * 0.99 + rewards[s]
        scaled[s] = rewards[s]
        ret[done[s]] = 0.0
    scaled /= max(float(np.std(scaled)), 1e-8)
    adv = np.zeros(total, np.float32)
    last = np.zeros(N, np.float32)
    for t in reversed(range(T)):
        s = slice(t * N, (t + 1) * N)
        nonterm = 1.0 - terminated[s]
        cont = 1.0 - done[s]
        delta = scaled[s] + 0.99 * v_next[s] * nonterm - v[s]
        last = delta + 0.99 * 0.95 * cont * last
        adv[s] = last
    adv_t = torch.tensor(adv)
    returns = adv_t + torch.tensor(v)
    mb = total // 5
    for _ in range(10):
        idx = torch.randperm(total)
        for k in range(5):
            j = idx[k * mb:(k + 1) * mb]
            mean = policy(obs[j])
            std = log_std.exp()
            logp = (-0.5 * ((actions[j] - mean) / std) ** 2 - log_std - 0.5 * math.log(2 * math.pi)).sum(1)
            ratio = (logp - logp_old[j]).exp()
            a = adv_t[j]
            a = (a - a.mean()) / (a.std() + 1e-8)
            loss = -torch.min(ratio * a, ratio.clamp(0.8, 1.2) * a).mean()
            pol_opt.zero_grad()
            loss.backward()
            nn.utils.clip_grad_norm_(list(policy.parameters()) + [log_std], 0.5)
            pol_opt.step()
        # The value epochs with their own permutation, as ours.
        idx = torch.randperm(total)
        for k in range(5):
            j = idx[k * mb:(k + 1) * mb]
            vloss = ((value(obs[j]).squeeze(1) - returns[j]) ** 2).mean()
            val_opt.zero_grad()
            vloss.backward()
            nn.utils.clip_grad_norm_(value.parameters(), 0.5)
            val_opt.step()


update()
best = math.inf
for _ in range(5):
    t0 = time.perf_counter()
    update()
    best = min(best, time.perf_counter() - t0)
flops_row = lambda sizes: sum(2 * a * b for a, b in zip(sizes, sizes[1:]))
pol_f, val_f = flops_row([OD, 256, 128, AD]), flops_row([OD, 256, 128, 1])
flops = total * (2 * val_f + 10 * 3 * (pol_f + val_f))
print(json.dumps({"engine": "pytorch", "torch": torch.__version__, "threads": args.threads,
                  "ppo_update_seconds": best, "ppo_update_samples_per_sec": total / best,
                  "mlp_gflops": flops / best / 1e9}))
