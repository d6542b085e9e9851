#!/usr/bin/python3
"""PyTorch (CPU, one thread) baseline of `surgym bench learner`.

A server for the C++ benchmark: it reads commands on stdin, one a line, and answers each with
one line of JSON on stdout, so one warm process serves every round and neither start-up nor
imports are in any timing:

  info               -> {"torch": version, "threads": 1, "blas": path of the BLAS it loaded}
  mlp REPS WARMUP    -> {"ms": [REPS wall times], "cpu_ms": their CPU time}: PPO updates
                        (batch 2048, minibatch 64, 4 epochs)
  cnn REPS WARMUP    -> the same for the CNN encoder's forward + backward, batch 64 of 128x128x3
  ddpg REPS WARMUP   -> the same for DDPG updates (batch 256, 3 x 256 actor and critic, targets)
  quit (or EOF)      -> exits

WARMUP untimed repetitions run before the timed ones. The C++ side starts this script with
OMP_NUM_THREADS, OPENBLAS_NUM_THREADS and MKL_NUM_THREADS = 1, and with OpenBLAS first on
LD_LIBRARY_PATH where it is installed (Debian's torch otherwise runs its Linear layers on the
reference BLAS). The computations mirror what agents::ppo::Ppo::update,
agents::nn::Conv2d/Linear/Relu and agents::ddpg::DdpgHer::train_batch do (see
benchmarks/learner.cc).
"""

import json
import sys
import time

import torch
from torch import nn

torch.set_num_threads(1)
torch.manual_seed(0)

# PPO update: ActorCritic for Box(16) -> Discrete(5), hidden "64,64", relu (separate bodies).
OBS, ACTIONS, HIDDEN = 16, 5, 64
BATCH, MINIBATCH, EPOCHS = 2048, 64, 4
CLIP, ENT_COEF, VF_COEF, MAX_GRAD_NORM, LR = 0.2, 0.01, 0.5, 0.5, 3e-4


def mlp(out):
    return nn.Sequential(nn.Linear(OBS, HIDDEN), nn.ReLU(), nn.Linear(HIDDEN, HIDDEN), nn.ReLU(),
                         nn.Linear(HIDDEN, out))


class Ppo:
    def __init__(self):
        self.actor, self.critic = mlp(ACTIONS), mlp(1)
        self.params = list(self.actor.parameters()) + list(self.critic.parameters())
        self.optimizer = torch.optim.Adam(self.params, lr=LR, eps=1e-5)
        # A rollout: normalised observations (as the C++ rollout stores them), the behaviour
        # policy's log-probs and values from the initial network, random advantages and returns.
        self.obs = torch.randn(BATCH, OBS)
        self.actions = torch.randint(0, ACTIONS, (BATCH,))
        with torch.no_grad():
            logp = torch.log_softmax(self.actor(self.obs), dim=-1)
            self.logp = logp.gather(1, self.actions[:, None]).squeeze(1)
            self.values = self.critic(self.obs).squeeze(1)
        self.advantages = torch.randn(BATCH)
        self.returns = self.values + self.advantages

    def update(self):
        for _ in range(EPOCHS):
            order = torch.randperm(BATCH)
            for first in range(0, BATCH, MINIBATCH):
                mb = order[first:first + MINIBATCH]
                logits = self.actor(self.obs[mb])
                logp_all = torch.log_softmax(logits, dim=-1)
                actions = self.actions[mb]
                logp = logp_all.gather(1, actions[:, None]).squeeze(1)
                entropy = -(logp_all.exp() * logp_all).sum(-1)
                value = self.critic(self.obs[mb]).squeeze(1)

                log_ratio = logp - self.logp[mb]
                ratio = log_ratio.exp()
                with torch.no_grad():  # the statistics Ppo::update reports
                    approx_kl = ((ratio - 1) - log_ratio).mean()
                    clipfrac = ((ratio - 1).abs() > CLIP).float().mean()
                adv = self.advantages[mb]
                adv = (adv - adv.mean()) / (adv.std() + 1e-8)
                pg_loss = torch.max(-adv * ratio, -adv * ratio.clamp(1 - CLIP, 1 + CLIP)).mean()

                ret, old_value = self.returns[mb], self.values[mb]
                v_unclipped = (value - ret) ** 2
                v_clipped = old_value + (value - old_value).clamp(-CLIP, CLIP)
                v_loss = 0.5 * torch.max(v_unclipped, (v_clipped - ret) ** 2).mean()
                loss = pg_loss - ENT_COEF * entropy.mean() + VF_COEF * v_loss

                self.optimizer.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(self.params, MAX_GRAD_NORM)
                self.optimizer.step()
        return approx_kl.item() + clipfrac.item()


class Cnn:
    """ActorCritic's image encoder: conv 8x8/4 (16), ReLU, conv 4x4/2 (32), ReLU, dense 128."""

    def __init__(self):
        side = ((128 - 8) // 4 + 1 - 4) // 2 + 1  # 14
        self.net = nn.Sequential(nn.Conv2d(3, 16, 8, stride=4), nn.ReLU(),
                                 nn.Conv2d(16, 32, 4, stride=2), nn.ReLU(), nn.Flatten(),
                                 nn.Linear(32 * side * side, 128), nn.ReLU())
        self.x = torch.rand(64, 3, 128, 128)  # no gradient wanted for the input
        self.upstream = torch.randn(64, 128)  # a fixed dL/doutput

    def step(self):
        self.net.zero_grad()
        (self.net(self.x) * self.upstream).sum().backward()


# DDPG + HER update: actor and critic MLPs 3 x 256 (relu), a goal env's 25 inputs (PickAndPlace:
# 19 + 3 + 3) and 4 actions, batch 256; targets from the target networks, clipped as baselines.
D_OBS, D_ACTIONS, D_HIDDEN, D_BATCH, D_GAMMA, D_L2 = 25, 4, 256, 256, 0.98, 1.0


def mlp3(inputs, out):
    return nn.Sequential(nn.Linear(inputs, D_HIDDEN), nn.ReLU(), nn.Linear(D_HIDDEN, D_HIDDEN),
                         nn.ReLU(), nn.Linear(D_HIDDEN, D_HIDDEN), nn.ReLU(),
                         nn.Linear(D_HIDDEN, out))


class Ddpg:
    def __init__(self):
        self.actor, self.critic = mlp3(D_OBS, D_ACTIONS), mlp3(D_OBS + D_ACTIONS, 1)
        self.target_actor = mlp3(D_OBS, D_ACTIONS)
        self.target_critic = mlp3(D_OBS + D_ACTIONS, 1)
        self.target_actor.load_state_dict(self.actor.state_dict())
        self.target_critic.load_state_dict(self.critic.state_dict())
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=1e-3, eps=1e-8)
        self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=1e-3, eps=1e-8)
        self.obs, self.next_obs = torch.randn(D_BATCH, D_OBS), torch.randn(D_BATCH, D_OBS)
        self.actions = torch.rand(D_BATCH, D_ACTIONS) * 2 - 1
        self.rewards = -(torch.rand(D_BATCH, 1) < 0.8).float()

    def update(self):
        with torch.no_grad():
            next_u = torch.tanh(self.target_actor(self.next_obs))
            q_next = self.target_critic(torch.cat([self.next_obs, next_u], 1))
            y = (self.rewards + D_GAMMA * q_next).clamp(-1 / (1 - D_GAMMA), 0)
        u = torch.tanh(self.actor(self.obs))
        actor_loss = -self.critic(torch.cat([self.obs, u], 1)).mean() + D_L2 * (u ** 2).mean()
        self.actor_opt.zero_grad()
        actor_loss.backward()
        q = self.critic(torch.cat([self.obs, self.actions], 1))
        critic_loss = ((q - y) ** 2).mean()
        self.critic_opt.zero_grad()
        critic_loss.backward()
        self.actor_opt.step()
        self.critic_opt.step()
        return critic_loss.item()


def blas_libraries():
    """The BLAS libraries this process has loaded (torch's Linear layers run on them)."""
    found = []
    with open("/proc/self/maps") as maps:
        for line in maps:
            path = line.split()[-1]
            name = path.rsplit("/", 1)[-1].lower()
            if ("blas" in name or name.startswith("libmkl")) and path not in found:
                found.append(path)
    return ", ".join(found) or "none found"


def timed(fn, reps, warmup):
    """Wall times (ms) of `reps` calls after `warmup` untimed ones, and the CPU time (ms, all
    threads) of the timed calls: about the wall time when torch keeps to one thread."""
    for _ in range(warmup):
        fn()
    out = []
    cpu = time.process_time()
    for _ in range(reps):
        start = time.perf_counter()
        fn()
        out.append((time.perf_counter() - start) * 1e3)
    return {"ms": out, "cpu_ms": (time.process_time() - cpu) * 1e3}


def main():
    models = {}
    for line in sys.stdin:
        words = line.split()
        if not words:
            continue
        if words[0] == "quit":
            break
        try:
            if words[0] == "info":
                reply = {"torch": torch.__version__, "threads": torch.get_num_threads(),
                         "blas": blas_libraries()}
            elif words[0] in ("mlp", "cnn", "ddpg") and len(words) == 3:
                if words[0] not in models:
                    models[words[0]] = {"mlp": Ppo, "cnn": Cnn, "ddpg": Ddpg}[words[0]]()
                model = models[words[0]]
                fn = model.step if words[0] == "cnn" else model.update
                reply = timed(fn, int(words[1]), int(words[2]))
            else:
                reply = {"error": "unknown command: " + line.strip()}
        except Exception as e:  # reported by the C++ side
            reply = {"error": "%s: %s" % (type(e).__name__, e)}
        sys.stdout.write(json.dumps(reply) + "\n")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
