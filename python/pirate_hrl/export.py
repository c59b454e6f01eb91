"""PyTorch policies back into the tool: :func:`export_onnx` writes ``NAME.onnx`` and its card
``NAME.json`` as ``policies/ONNX.md`` wants them, then loads the pair with the tool's own
loader, so a model that ``pirate eval`` would refuse fails here, with the loader's message.

The module maps the raw observation ``obs`` ``[batch, N]`` to ``(mean, log_std)``, each
``[batch, 12]`` (roles ``flat`` and ``skill``), or to ``logits`` ``[batch, 3]`` (role
``master``). A Stable-Baselines3 ``ActorCriticPolicy`` (or the algorithm holding it, e.g.
``PPO``) is taken as is: its actor (features, policy MLP, action head) is exported, with its
state-independent ``log_std`` expanded to the batch.
"""

from __future__ import annotations

import json
import os
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from . import _native
from .spaces import KINEMATIC_LEN, KINEMATIC_ROBOT_LEN, SKILLS

#: The card's fields (``policies/ONNX.md``); any other is refused.
CARD_FIELDS = ("name", "role", "skill", "state_set", "frame", "obs_len", "depth", "training", "skills", "notes")
#: The ``training`` object's fields, all required.
TRAINING_FIELDS = ("command", "seed", "steps", "config")
ROLES = ("flat", "skill", "master")
#: The largest depth image side a card may declare.
MAX_DEPTH_SIDE = 1024


def _target(path_or_name: str | os.PathLike[str], models_dir: str | os.PathLike[str] | None) -> Path:
    """``DIR/NAME.onnx`` for a path (with or without ``.onnx``) or a bare name."""
    text = os.fspath(path_or_name)
    path = Path(text)
    if path.suffix in (".onnx", ".json"):
        path = path.with_suffix("")
    if os.sep not in text and (os.altsep is None or os.altsep not in text):
        path = Path(models_dir if models_dir is not None else _native.models_dir()) / path.name
    if not path.name:
        raise ValueError(f"no model name in {text!r}")
    return path.with_suffix(".onnx")


def _int(value: Any, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"card field `{what}` must be an integer, got {value!r}")
    return value


def build_card(name: str, card: Mapping[str, Any]) -> dict[str, Any]:
    """The full card for model ``name`` from ``card`` (``name`` and ``obs_len`` are filled in
    when absent); ``ValueError`` names an unknown, missing or wrong field."""
    unknown = sorted(set(card) - set(CARD_FIELDS))
    if unknown:
        raise ValueError(f"unknown card fields {unknown}; a card has {', '.join(CARD_FIELDS)}")
    out: dict[str, Any] = {"name": card.get("name", name)}
    if out["name"] != name:
        raise ValueError(f"card `name` {out['name']!r} must equal the file name {name!r}")
    role = card.get("role")
    if role not in ROLES:
        raise ValueError(f"card field `role` must be one of {', '.join(ROLES)}, got {role!r}")
    out["role"] = role
    skill = card.get("skill")
    if role == "skill":
        if skill not in SKILLS:
            raise ValueError(f"a skill card's `skill` must be one of {', '.join(SKILLS)}, got {skill!r}")
        out["skill"] = skill
    elif skill is not None:
        raise ValueError(f"card field `skill` is only for role skill, not {role}")
    state_set = card.get("state_set")
    if state_set not in ("kinematic", "visual"):
        raise ValueError(f"card field `state_set` must be kinematic or visual, got {state_set!r}")
    out["state_set"] = state_set
    frame = card.get("frame", "world")
    if frame not in ("world", "robot"):
        raise ValueError(f"card field `frame` must be world or robot, got {frame!r}")
    if "frame" in card:
        out["frame"] = frame
    pixels = 0
    depth = card.get("depth")
    if depth is not None and (not isinstance(depth, Mapping) or sorted(depth) != ["height", "width"]):
        raise ValueError(f"card field `depth` must be {{'width': W, 'height': H}}, got {depth!r}")
    if state_set == "visual":
        width, height = (32, 32) if depth is None else (depth.get("width"), depth.get("height"))
        for side, v in (("width", width), ("height", height)):
            if not 1 <= _int(v, f"depth.{side}") <= MAX_DEPTH_SIDE:
                raise ValueError(f"card field `depth.{side}` must be in 1..={MAX_DEPTH_SIDE}, got {v}")
        pixels = width * height
    obs_len = (KINEMATIC_ROBOT_LEN if frame == "robot" else KINEMATIC_LEN) + pixels
    if _int(card.get("obs_len", obs_len), "obs_len") != obs_len:
        raise ValueError(
            f"card field `obs_len` is {card['obs_len']}, the {state_set} state set in the {frame} frame gives {obs_len}"
        )
    out["obs_len"] = obs_len
    if depth is not None:
        if state_set != "visual":
            raise ValueError("card field `depth` is only for the visual state set")
        out["depth"] = {"width": depth["width"], "height": depth["height"]}
    out["training"] = _training(card.get("training"))
    skills = card.get("skills")
    if skills is not None:
        if role != "master":
            raise ValueError(f"card field `skills` is only for role master, not {role}")
        if not isinstance(skills, Mapping) or sorted(skills) != sorted(SKILLS):
            raise ValueError(f"card field `skills` must map each of {', '.join(SKILLS)} to a source")
        out["skills"] = {k: str(skills[k]) for k in SKILLS}
    if card.get("notes") is not None:
        out["notes"] = str(card["notes"])
    return out


def _training(training: Any) -> dict[str, Any]:
    if not isinstance(training, Mapping):
        raise ValueError(f"card field `training` must be an object with {', '.join(TRAINING_FIELDS)}")
    fields = sorted(set(training) ^ set(TRAINING_FIELDS))
    if fields:
        raise ValueError(
            f"card field `training` must have exactly {', '.join(TRAINING_FIELDS)}; check {fields}"
        )
    command, config = training["command"], training["config"]
    if not isinstance(command, str) or not command.strip():
        raise ValueError("card field `training.command` must be a non-empty string")
    if not isinstance(config, str):
        raise ValueError("card field `training.config` must be a string (a config path or its text)")
    seed, steps = _int(training["seed"], "training.seed"), _int(training["steps"], "training.steps")
    if seed < 0 or steps < 0:
        raise ValueError("card fields `training.seed` and `training.steps` must be non-negative")
    return {"command": command, "seed": seed, "steps": steps, "config": config}


def _module(policy: Any, role: str) -> Any:
    """The module to export: ``policy`` itself, or the actor of an SB3 policy or algorithm."""
    import torch

    sb3 = getattr(policy, "policy", policy)
    if not all(hasattr(sb3, a) for a in ("mlp_extractor", "action_net", "pi_features_extractor")):
        if not isinstance(policy, torch.nn.Module):
            raise ValueError(
                f"cannot export {type(policy).__name__}: give a torch.nn.Module or an SB3 policy"
            )
        return policy

    class Sb3Actor(torch.nn.Module):
        """An SB3 actor-critic policy's actor: obs → (mean, log_std) or logits."""

        def __init__(self, inner: Any) -> None:
            super().__init__()
            self.inner = inner

        def forward(self, obs: torch.Tensor) -> Any:
            features = self.inner.pi_features_extractor(obs)
            out = self.inner.action_net(self.inner.mlp_extractor.forward_actor(features))
            if role == "master":
                return out
            return out, self.inner.log_std.expand_as(out)

    if role != "master" and not hasattr(sb3, "log_std"):
        raise ValueError(
            "this SB3 policy has no Gaussian log_std: a flat or skill card needs a Box action space"
        )
    return Sb3Actor(sb3)


def _declare_output_widths(onnx_path: Path, widths: dict[str, int]) -> None:
    """Declares each output ``[batch, width]``: the exporter leaves a width symbolic when it
    comes from a runtime shape (e.g. ``log_std.expand(batch, 12)``), and the contract wants the
    number. (The loader then checks the graph really computes that shape.)"""
    import onnx

    model = onnx.load(str(onnx_path))
    for output in model.graph.output:
        if output.name not in widths:
            continue
        dims = output.type.tensor_type.shape.dim
        if len(dims) != 2:
            width = widths[output.name]
            raise ValueError(
                f"output `{output.name}` has {len(dims)} dimensions, the contract wants [batch, {width}]"
            )
        dims[0].dim_param = "batch"
        dims[1].dim_value = widths[output.name]
    onnx.save(model, str(onnx_path))


def _check_input_width(policy: Any, card: Mapping[str, Any]) -> None:
    """Refuses a policy whose observation space (where it has one, as an SB3 model does) is
    not the card's ``obs_len`` wide, naming both, before the exporter fails on the shapes."""
    shape = getattr(getattr(policy, "observation_space", None), "shape", None)
    if shape is None or len(shape) != 1 or shape[0] == card["obs_len"]:
        return
    frame = card.get("frame", "world")
    raise ValueError(
        f"the policy takes {shape[0]} observation values, the card ({card['state_set']}, {frame} frame) "
        f"gives {card['obs_len']}: set the card's `frame` (and `depth`) to the env's "
        f"(`env.unwrapped.config['frame']`)"
    )


def export_onnx(
    policy: Any,
    path_or_name: str | os.PathLike[str],
    *,
    card: Mapping[str, Any],
    models_dir: str | os.PathLike[str] | None = None,
    opset: int = 17,
) -> Path:
    """Writes ``NAME.onnx`` and ``NAME.json`` and checks them as the tool loads them.

    ``path_or_name``: ``DIR/NAME`` (``.onnx`` optional), or a bare ``NAME`` written to
    ``models_dir`` (default ``$PIRATE_MODELS_DIR`` or the repository's ``policies/models``),
    where ``pirate eval --agent NAME`` finds it. ``card``: the fields of ``policies/ONNX.md``
    (``role``, ``skill`` for a skill, ``state_set``, ``frame`` for the robot frame, ``depth`` for a
    non-default camera,
    ``training`` with ``command``, ``seed``, ``steps``, ``config``, and optionally ``skills``
    and ``notes``); ``name`` and ``obs_len`` are filled in. Returns the ``.onnx`` path.
    """
    import torch

    onnx_path = _target(path_or_name, models_dir)
    full = build_card(onnx_path.stem, card)
    _check_input_width(policy, full)
    module = _module(policy, full["role"])
    outputs = ["logits"] if full["role"] == "master" else ["mean", "log_std"]
    onnx_path.parent.mkdir(parents=True, exist_ok=True)
    card_path = onnx_path.with_suffix(".json")
    device = next(iter(module.parameters()), torch.zeros(0)).device
    training = module.training
    module.eval()
    try:
        with torch.no_grad(), warnings.catch_warnings():
            # The TorchScript exporter (dynamo=False) writes one self-contained file of plain
            # ONNX ops at the opset asked for; newer torch warns that it is the legacy one.
            warnings.simplefilter("ignore", DeprecationWarning)
            torch.onnx.export(
                module,
                (torch.zeros(1, full["obs_len"], dtype=torch.float32, device=device),),
                str(onnx_path),
                input_names=["obs"],
                output_names=outputs,
                dynamic_axes={name: {0: "batch"} for name in ["obs", *outputs]},
                opset_version=opset,
                dynamo=False,
            )
    finally:
        module.train(training)
    _declare_output_widths(onnx_path, {name: 3 if name == "logits" else 12 for name in outputs})
    card_path.write_text(json.dumps(full, indent=2) + "\n")
    try:
        _native.check_model(str(card_path))
    except ValueError:
        onnx_path.unlink(missing_ok=True)
        card_path.unlink(missing_ok=True)
        raise
    return onnx_path
