"""The Proprioceptive Transformer (PT) and its MLP / LSTM ablations, as a LeRobot policy.

Tokens (the paper's): each of the T history steps [joint position, joint velocity] is one token,
[previous action, previous joint command] one, the goal command one: T + 2 tokens, each a linear
projection to ``dim_model``, plus sinusoidal positional embeddings over the sequence.  The
transformer appends learnable [CLS] queries, one per head (action, object position, clean joint
position, clean joint velocity), and reads each head from its own query.  The MLP flattens the
same tokens; the LSTM runs over them; both feed every head from one latent.

Training loss: L_BC + lambda_p L_obj + lambda_q L_q + lambda_v L_v, each a mean squared error on
normalized quantities (the action by LeRobot's processor, the reconstruction targets by the
dataset statistics the network keeps as buffers).

The shape is LeRobot's ACT: the network ``PT`` is a plain ``nn.Module`` over positional tensors
(it traces and exports), and ``PTPolicy`` holds it as ``self.model`` and adds LeRobot's contract.
"""

from __future__ import annotations

import math
import warnings
from collections import deque

import torch
from lerobot.policies.pretrained import PreTrainedPolicy
from lerobot.policies.utils import log_model_loading_keys, populate_queues
from lerobot.utils.constants import ACTION
from lerobot.utils.device_utils import resolve_safetensors_device
from safetensors.torch import load_file
from torch import Tensor, nn

from orca_lerobot import hand, schema
from orca_lerobot.policies.pt.configuration_pt import GOAL, PREV_ACTION, PREV_COMMAND, RECON_TARGETS, PTConfig

HEADS = (ACTION, *RECON_TARGETS)  # the action, then the reconstructions (one [CLS] query each)


def sinusoidal_embedding(length: int, dim: int) -> Tensor:
    pos = torch.arange(length, dtype=torch.float32)[:, None]
    freq = torch.exp(torch.arange(0, dim, 2, dtype=torch.float32) * (-math.log(10000.0) / dim))
    pe = torch.zeros(length, dim)
    pe[:, 0::2] = torch.sin(pos * freq)
    pe[:, 1::2] = torch.cos(pos * freq)
    return pe


def mlp_width(in_dim: int, out_dim: int, layers: int, budget: int) -> int:
    """Hidden width of an MLP with ``layers`` hidden layers whose parameter count is ``budget``."""
    # params(w) = in*w + w + (layers-1)*(w*w + w) + w*out + out: solve the quadratic in w
    a = layers - 1
    b = in_dim + 1 + (layers - 1) + out_dim
    c = out_dim - budget
    if a == 0:
        return max(1, round(-c / b))
    return max(1, round((-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)))


class Tokenizer(nn.Module):
    """Observation groups -> T + 2 tokens with positional embeddings."""

    def __init__(self, cfg: PTConfig, dims: dict[str, int]):
        super().__init__()
        self.history = nn.Linear(dims["history"], cfg.dim_model)
        self.context = nn.Linear(dims["context"], cfg.dim_model)
        self.command = nn.Linear(dims["command"], cfg.dim_model)
        self.register_buffer("pos", sinusoidal_embedding(cfg.n_obs_steps + 2, cfg.dim_model), persistent=False)

    def forward(self, history: Tensor, context: Tensor, command: Tensor) -> Tensor:
        tokens = torch.cat([self.history(history), self.context(context)[:, None], self.command(command)[:, None]], 1)
        return tokens + self.pos


class EncoderLayer(nn.Module):
    """Pre-norm transformer encoder layer (as ``nn.TransformerEncoderLayer(norm_first=True)``,
    GELU), with attention written as two matmuls: at 16 tokens PyTorch's CPU flash-attention
    backward took 42% of a training step. ``n_out`` computes only the last ``n_out`` positions'
    outputs (keys and values still see every token): the last layer needs only the queries."""

    def __init__(self, cfg: PTConfig):
        super().__init__()
        d = cfg.dim_model
        self.n_heads, self.dropout = cfg.n_heads, cfg.dropout
        self.norm1, self.norm2 = nn.LayerNorm(d), nn.LayerNorm(d)
        self.qkv = nn.Linear(d, 3 * d)
        self.out = nn.Linear(d, d)
        self.ff = nn.Sequential(nn.Linear(d, cfg.dim_feedforward), nn.GELU(), nn.Linear(cfg.dim_feedforward, d))

    def forward(self, x: Tensor, n_out: int | None = None) -> Tensor:
        b, n, d = x.shape
        q, k, v = self.qkv(self.norm1(x)).view(b, n, 3, self.n_heads, d // self.n_heads).permute(2, 0, 3, 1, 4)
        if n_out is not None:
            q, x = q[:, :, -n_out:], x[:, -n_out:]
        attn = torch.softmax((q @ k.transpose(-1, -2)) * (d // self.n_heads) ** -0.5, dim=-1)
        attn = nn.functional.dropout(attn, self.dropout, self.training)
        h = (attn @ v).transpose(1, 2).reshape(b, -1, d)
        x = x + nn.functional.dropout(self.out(h), self.dropout, self.training)
        return x + nn.functional.dropout(self.ff(self.norm2(x)), self.dropout, self.training)


class TransformerEncoder(nn.Module):
    def __init__(self, cfg: PTConfig, n_queries: int):
        super().__init__()
        self.layers = nn.ModuleList(EncoderLayer(cfg) for _ in range(cfg.n_encoder_layers))
        self.queries = nn.Parameter(torch.randn(1, n_queries, cfg.dim_model) * 0.02)
        self.norm = nn.LayerNorm(cfg.dim_model)
        self.n_queries = n_queries

    def forward(self, tokens: Tensor) -> Tensor:
        x = torch.cat([tokens, self.queries.expand(len(tokens), -1, -1)], 1)
        for i, layer in enumerate(self.layers):
            x = layer(x, self.n_queries if i == len(self.layers) - 1 else None)
        return self.norm(x)  # (B, n_queries, D)


class MLPEncoder(nn.Module):
    """Flattened tokens through an MLP sized to the transformer's parameter count."""

    def __init__(self, cfg: PTConfig, n_tokens: int, budget: int, layers: int = 3):
        super().__init__()
        in_dim = n_tokens * cfg.dim_model
        width = mlp_width(in_dim, cfg.dim_model, layers, budget)
        dims = [in_dim] + [width] * layers
        blocks: list[nn.Module] = []
        for a, b in zip(dims[:-1], dims[1:], strict=True):
            blocks += [nn.Linear(a, b), nn.GELU()]
        blocks.append(nn.Linear(width, cfg.dim_model))
        self.net = nn.Sequential(*blocks)

    def forward(self, tokens: Tensor) -> Tensor:
        return self.net(tokens.flatten(1))[:, None]  # (B, 1, D)


class LSTMEncoder(nn.Module):
    def __init__(self, cfg: PTConfig):
        super().__init__()
        self.lstm = nn.LSTM(cfg.dim_model, cfg.dim_model, cfg.lstm_layers, batch_first=True)
        self.norm = nn.LayerNorm(cfg.dim_model)

    def forward(self, tokens: Tensor) -> Tensor:
        out, _ = self.lstm(tokens)
        return self.norm(out[:, -1:])  # (B, 1, D)


def transformer_parameter_count(cfg: PTConfig, n_queries: int) -> int:
    return sum(p.numel() for p in TransformerEncoder(cfg, n_queries).parameters())


def head_sizes() -> dict[str, int]:
    """Each head's width, from the joint table (the action and the clean joint state: one per
    joint) and the schema (the cube position)."""
    recon = {name: schema.PRIVILEGED_FEATURES[key]["shape"][0] for name, key in RECON_TARGETS.items()}
    return {ACTION: hand.NUM_JOINTS, **recon}


class PT(nn.Module):
    """The network, a plain module over positional tensors (it traces and exports): the joint
    history windows (B, T, 17) and the last frame's previous action, previous command (B, 17) and
    goal (B, 6), all normalized -> one output per head in ``head_names`` order, the action and the
    reconstructions in normalized units. ``PTPolicy`` adds LeRobot's contract around it, as
    ``ACTPolicy`` does around ``ACT``."""

    def __init__(self, config: PTConfig, dataset_stats: dict | None = None):
        super().__init__()
        pos_key, vel_key = config.history_keys
        feats = config.input_features
        dims = {
            "history": feats[pos_key].shape[0] + feats[vel_key].shape[0],
            "context": feats[PREV_ACTION].shape[0] + feats[PREV_COMMAND].shape[0],
            "command": feats[GOAL].shape[0],
        }
        self.head_names = HEADS if config.reconstruction else (ACTION,)
        sizes = head_sizes()
        self.tokenizer = Tokenizer(config, dims)
        n_tokens = config.n_obs_steps + 2
        if config.encoder == "transformer":
            self.encoder: nn.Module = TransformerEncoder(config, len(self.head_names))
        elif config.encoder == "mlp":
            self.encoder = MLPEncoder(config, n_tokens, transformer_parameter_count(config, len(self.head_names)))
        else:
            self.encoder = LSTMEncoder(config)
        self.heads = nn.ModuleDict({h: nn.Linear(config.dim_model, sizes[h]) for h in self.head_names})
        self._init_target_stats(dataset_stats, sizes)

    def _init_target_stats(self, stats: dict | None, sizes: dict[str, int]) -> None:
        """Mean/std of the reconstruction targets, kept as buffers so that they ship with the weights."""
        for name, key in RECON_TARGETS.items():
            dim = sizes[name]
            mean, std = torch.zeros(dim), torch.ones(dim)
            if stats is not None and key in stats:
                mean = torch.as_tensor(stats[key]["mean"], dtype=torch.float32).reshape(dim)
                std = torch.as_tensor(stats[key]["std"], dtype=torch.float32).reshape(dim).clamp_min(1e-6)
            self.register_buffer(f"{name}_mean", mean)
            self.register_buffer(f"{name}_std", std)

    def normalize_target(self, name: str, x: Tensor) -> Tensor:
        return (x - getattr(self, f"{name}_mean")) / getattr(self, f"{name}_std")

    def denormalize_target(self, name: str, x: Tensor) -> Tensor:
        return x * getattr(self, f"{name}_std") + getattr(self, f"{name}_mean")

    def forward(
        self, joint_pos: Tensor, joint_vel: Tensor, prev_action: Tensor, prev_command: Tensor, goal: Tensor
    ) -> tuple[Tensor, ...]:
        history = torch.cat([joint_pos, joint_vel], -1)
        context = torch.cat([prev_action, prev_command], -1)
        tokens = self.tokenizer(history, context, goal)
        latent = self.encoder(tokens)  # (B, n_queries or 1, D)
        return tuple(self.heads[h](latent[:, min(i, latent.shape[1] - 1)]) for i, h in enumerate(self.head_names))


def upgrade_state_dict(state: dict[str, Tensor]) -> dict[str, Tensor]:
    """Weights saved before the network was its own module (``tokenizer.*``, ``encoder.*``,
    ``heads.*`` and the target statistics at the policy's top level) under today's ``model.``."""
    if any(k.startswith("model.") for k in state):
        return state
    return {f"model.{k}": v for k, v in state.items()}


class PTPolicy(PreTrainedPolicy):
    """LeRobot's contract around :class:`PT`: batches as dicts of normalized features, the
    observation window at inference, the losses, the reconstructions in physical units."""

    config_class = PTConfig
    name = "pt"

    def __init__(self, config: PTConfig, dataset_stats: dict | None = None, **kwargs):
        super().__init__(config)
        config.validate_features()
        self.config = config
        self.model = PT(config, dataset_stats)
        self.last_reconstruction: dict[str, Tensor] = {}
        self._traced: dict[tuple, torch.jit.ScriptModule] = {}
        self.reset()

    @classmethod
    def _load_as_safetensor(cls, model: PTPolicy, model_file: str, map_location: str, strict: bool) -> PTPolicy:
        """LeRobot's loading, with the shipped policies' older parameter names mapped to today's."""
        from safetensors import safe_open

        with safe_open(model_file, framework="pt") as f:
            current = any(k.startswith("model.") for k in f.keys())
        if current:
            return super()._load_as_safetensor(model, model_file, map_location, strict)
        state = upgrade_state_dict(load_file(model_file, device=resolve_safetensors_device(map_location)))
        missing, unexpected = model.load_state_dict(state, strict=strict)
        log_model_loading_keys(missing, unexpected)
        return model

    # ------------------------------------------------------------------ LeRobot policy API
    def get_optim_params(self) -> dict:
        return self.parameters()

    def reset(self) -> None:
        """Clear the observation window: the next frame fills it, as the dataset pads an episode's start."""
        self._queues = {k: deque(maxlen=self.config.n_obs_steps) for k in self.config.input_features}

    def _inputs(self, batch: dict[str, Tensor]) -> tuple[Tensor, ...]:
        """:class:`PT`'s inputs from a batch: the history keys' windows (B, T, d), the last frame
        of the others (given as (B, T, d) or (B, d))."""
        pos_key, vel_key = self.config.history_keys
        last = [batch[k][:, -1] if batch[k].dim() == 3 else batch[k] for k in (PREV_ACTION, PREV_COMMAND, GOAL)]
        return (batch[pos_key], batch[vel_key], *last)

    def _encode(self, batch: dict[str, Tensor]) -> dict[str, Tensor]:
        """Head outputs by name (normalized) for a batch of windows."""
        return dict(zip(self.model.head_names, self.model(*self._inputs(batch)), strict=True))

    def forward(self, batch: dict[str, Tensor]) -> tuple[Tensor, dict]:
        out = self._encode(batch)
        target = batch[ACTION]
        target = target[:, 0] if target.dim() == 3 else target
        bc = nn.functional.mse_loss(out[ACTION], target)
        loss, logs = bc, {"loss_bc": bc.item()}
        if self.config.reconstruction:
            weights = {
                "object_pos": self.config.lambda_obj,
                "joint_pos": self.config.lambda_q,
                "joint_vel": self.config.lambda_v,
            }
            for name, key in RECON_TARGETS.items():
                if key not in batch:
                    raise KeyError(f"reconstruction needs '{key}' in the training data (a simulated dataset)")
                t = batch[key]
                t = t[:, -1] if t.dim() == 3 else t
                term = nn.functional.mse_loss(out[name], self.model.normalize_target(name, t))
                loss = loss + weights[name] * term
                logs[f"loss_{name}"] = term.item()
        return loss, logs

    def train(self, mode: bool = True) -> PTPolicy:
        self._traced = {}  # weights may change: trace again
        return super().train(mode)

    def load_state_dict(self, state_dict, *args, **kwargs):
        self._traced = {}
        return super().load_state_dict(state_dict, *args, **kwargs)

    def _encode_optimized(self, batch: dict[str, Tensor]) -> dict[str, Tensor]:
        """The network through a TorchScript trace frozen for inference, one per input shape set."""
        inputs = tuple(x.float() for x in self._inputs(batch))
        shapes = tuple(tuple(x.shape) for x in inputs)
        if shapes not in self._traced:
            with torch.jit.optimized_execution(True), warnings.catch_warnings():
                warnings.simplefilter("ignore", torch.jit.TracerWarning)
                self._traced[shapes] = torch.jit.optimize_for_inference(torch.jit.trace(self.model, inputs))
        return dict(zip(self.model.head_names, self._traced[shapes](*inputs), strict=True))

    @torch.no_grad()
    def predict_action_chunk(self, batch: dict[str, Tensor], **kwargs) -> Tensor:
        fast = self.config.optimized_inference and not self.training and not torch.is_autocast_enabled("cpu")
        out = self._encode_optimized(batch) if fast else self._encode(batch)
        self.last_reconstruction = {
            name: self.model.denormalize_target(name, out[name]).float() for name in RECON_TARGETS if name in out
        }
        # float32 whatever the autocast: lerobot-eval runs use_amp policies under torch.autocast and
        # calls .numpy() on the action, which has no bfloat16
        return out[ACTION][:, None].float()

    @torch.no_grad()
    def select_action(self, batch: dict[str, Tensor], **kwargs) -> Tensor:
        """One control step: push the frame into the window, act on the window."""
        missing = [k for k in self._queues if k not in batch]
        if missing:
            raise KeyError(f"PT inputs missing from the observation: {missing}; it has {sorted(batch)}")
        self._queues = populate_queues(self._queues, batch)
        window = {k: torch.stack(list(q), dim=1) for k, q in self._queues.items()}
        return self.predict_action_chunk(window)[:, 0]
