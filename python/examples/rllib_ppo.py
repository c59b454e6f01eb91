"""PPO with Ray RLlib on the PIRATE environment, with the paper's Table III settings, over
many env runners: the same file runs on one machine and on a cluster.

One machine (a local Ray instance on loopback)::

    ray start --head --node-ip-address 127.0.0.1 --port 6379 --num-cpus 2
    python python/examples/rllib_ppo.py --address 127.0.0.1:6379 --env-runners 2
    ray stop

A cluster: every node needs this repository's package (``pip install ./python``; the
same wheel everywhere), then::

    # on the head node (reachable from the others at HEAD_IP)
    ray start --head --node-ip-address HEAD_IP --port 6379
    # on every other node
    ray start --address HEAD_IP:6379 --node-ip-address NODE_IP
    # anywhere on the cluster (usually the head)
    python python/examples/rllib_ppo.py --address HEAD_IP:6379 --env-runners 32

Only ``--address`` and ``--env-runners`` change: Ray places one env runner (one CPU, one
environment each by default) on whichever node has a free CPU, and the learner stays with
this script. ``--steps`` or ``--iterations`` bound a run; ``--export NAME`` writes the
trained policy as an ONNX agent of ``pirate eval`` (``policies/ONNX.md``).

Settings (Table III): clip 0.2, GAE lambda 0.99, entropy 0.005, train batch 1000 and
minibatch 300. The learning rate defaults to 1e-4, the Table III grid value this project's
training configs use, because the paper's 1e-5 barely moves at small budgets (``--lr 1e-5``
gives the paper's). Where the paper is silent the Rust trainer's values apply: gamma 0.99,
value coefficient 0.5, 10 SGD passes, gradient-norm clip 0.5. The network is RLlib's MLP
with the paper's kinematic sizes (128, 128, 64, tanh) for both state sets; the paper's
convolutions on the depth image are not reproduced here.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from typing import Any

import gymnasium as gym

import pirate_hrl


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The command line."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument(
        "--address",
        default="auto",
        help="Ray address HOST:PORT, 'auto' (RAY_ADDRESS or the running local instance) "
        "or 'local' (start Ray in this process)",
    )
    p.add_argument("--env-runners", type=int, default=2, help="env runners (Ray actors, one CPU each)")
    p.add_argument("--envs-per-runner", type=int, default=1, help="environments per env runner")
    p.add_argument("--iterations", type=int, default=100, help="stop after this many training iterations")
    p.add_argument(
        "--steps", type=int, default=None, help="stop once this many environment steps are sampled"
    )
    p.add_argument("--kind", choices=["flat", "skill", "master"], default="flat", help="which environment")
    p.add_argument("--scenario", default=None, help="scenario name or .toml path (default: the kind's)")
    p.add_argument("--skill", default="clamp-drive", help="the skill of --kind skill")
    p.add_argument("--skills", default="scripted", help="the skills of --kind master ('scripted' or a card)")
    p.add_argument("--state-set", choices=["kinematic", "visual"], default="visual")
    p.add_argument("--noise", type=float, default=0.0, help="sensor noise level")
    p.add_argument("--lr", type=float, default=1e-4, help="learning rate (the paper: 1e-5)")
    p.add_argument("--seed", type=int, default=1, help="run seed; episode seeds start at 1000 + seed")
    p.add_argument("--export", default=None, metavar="NAME", help="export the policy as agent NAME")
    p.add_argument(
        "--models-dir",
        default=None,
        help="where --export writes (default: $PIRATE_MODELS_DIR or policies/models)",
    )
    return p.parse_args(argv)


def make_env(config: dict[str, Any]) -> gym.Env:
    """The environment an env runner steps, from the run's env config."""
    options = dict(config)
    kind = options.pop("kind")
    if kind == "skill":
        return pirate_hrl.make_skill(options.pop("skill"), **options)
    if kind == "master":
        return pirate_hrl.make_master(options.pop("skills"), **options)
    return pirate_hrl.make(options.pop("scenario") or "dynamic-5-junction", **options)


def env_config(args: argparse.Namespace) -> dict[str, Any]:
    """The env runners' env config."""
    config: dict[str, Any] = {"kind": args.kind, "state_set": args.state_set, "noise": args.noise}
    if args.kind == "skill":
        config["skill"] = args.skill
    elif args.kind == "master":
        config["skills"] = args.skills
    if args.kind == "flat" or args.scenario is not None:
        config["scenario"] = args.scenario
    return config


def ppo_config(args: argparse.Namespace) -> Any:
    """The RLlib PPO configuration: Table III, the Rust trainer's values where it is silent."""
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig

    return (
        PPOConfig()
        .framework("torch")
        .environment("pirate_hrl", env_config=env_config(args))
        .env_runners(num_env_runners=args.env_runners, num_envs_per_env_runner=args.envs_per_runner)
        .learners(num_learners=0)
        .training(
            lr=args.lr,
            clip_param=0.2,
            lambda_=0.99,
            entropy_coeff=0.005,
            train_batch_size_per_learner=1000,
            minibatch_size=300,
            gamma=0.99,
            vf_loss_coeff=0.5,
            num_epochs=10,
            grad_clip=0.5,
        )
        .rl_module(model_config=DefaultModelConfig(fcnet_hiddens=[128, 128, 64], fcnet_activation="tanh"))
        .debugging(seed=1000 + args.seed)
    )


def export(algo: Any, args: argparse.Namespace, steps: int) -> str:
    """Writes the trained policy as agent ``args.export``; the model's path."""
    import torch

    master = args.kind == "master"

    class Actor(torch.nn.Module):
        """The RL module's inference pass: obs → (mean, log_std), or logits for a master."""

        def __init__(self, module: Any) -> None:
            super().__init__()
            self.module = module

        def forward(self, obs: torch.Tensor) -> Any:
            inputs = self.module.forward_inference({"obs": obs})["action_dist_inputs"]
            return inputs if master else torch.chunk(inputs, 2, dim=-1)

    probe = make_env(env_config(args))
    frame = probe.unwrapped.config["frame"]
    probe.close()
    card: dict[str, Any] = {
        "role": "master" if master else "skill" if args.kind == "skill" else "flat",
        "state_set": args.state_set,
        "frame": frame,
        "training": {
            "command": shlex.join([sys.executable, *sys.argv]),
            "seed": args.seed,
            "steps": steps,
            "config": "python/examples/rllib_ppo.py",
        },
        "notes": f"RLlib PPO, {args.env_runners} env runners",
    }
    if args.kind == "skill":
        card["skill"] = args.skill
    if master and args.skills != "scripted":
        card["notes"] += f"; trained over skills {args.skills}"
    path = pirate_hrl.export_onnx(
        Actor(algo.get_module()), args.export, card=card, models_dir=args.models_dir
    )
    return str(path)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Trains; prints and returns a JSON summary (steps, wall time, throughput, return)."""
    import ray
    from ray.rllib.utils.metrics import (
        ENV_RUNNER_RESULTS,
        EPISODE_RETURN_MEAN,
        NUM_ENV_STEPS_SAMPLED_LIFETIME,
    )
    from ray.tune.registry import register_env

    args = parse_args(argv)
    ray.init(address=None if args.address == "local" else args.address, log_to_driver=False)
    register_env("pirate_hrl", make_env)
    algo = ppo_config(args).build_algo()
    start = time.perf_counter()
    steps, iterations, returns = 0, 0, float("nan")
    while iterations < args.iterations and (args.steps is None or steps < args.steps):
        result = algo.train()
        iterations += 1
        runners = result.get(ENV_RUNNER_RESULTS, {})
        steps = int(runners.get(NUM_ENV_STEPS_SAMPLED_LIFETIME, steps))
        returns = float(runners.get(EPISODE_RETURN_MEAN, returns))
    wall_s = time.perf_counter() - start
    summary: dict[str, Any] = {
        "env_runners": args.env_runners,
        "iterations": iterations,
        "env_steps": steps,
        "wall_s": round(wall_s, 2),
        "env_steps_per_s": round(steps / wall_s, 1),
        "episode_return_mean": returns,
    }
    if args.export:
        summary["exported"] = export(algo, args, steps)
    algo.stop()
    ray.shutdown()
    print(json.dumps(summary))
    return summary


if __name__ == "__main__":
    main()
