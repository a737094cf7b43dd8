"""The Proprioceptive Transformer (PT) and its MLP / LSTM ablations, as a LeRobot policy.

Tokens (the paper's): each of the T history steps [joint position, joint velocity] is one token,
[previous action, previous joint command] one, the goal command one: T + 2 tokens, each a linear
projection to ``dim_model``, plus sinusoidal positional embeddings over the sequence.  The
transformer appends learnable [CLS] queries, one per head (action, object position, clean joint
position, clean joint velocity), and reads each head from its own query.  The MLP flattens the
same tokens; the LSTM runs over them; both feed every head from one latent.

Training loss: L_BC + lambda_p L_obj + lambda_q L_q + lambda_v L_v, each a mean squared error on
normalized quantities (the action by LeRobot's processor, the reconstruction targets by the
dataset statistics the policy keeps as buffers).
"""

from __future__ import annotations

import math
import warnings
from collections import deque

import torch
from lerobot.policies.pretrained import PreTrainedPolicy
from lerobot.policies.utils import populate_queues
from torch import Tensor, nn

from orca_lerobot.policies.pt.configuration_pt import RECON_TARGETS, PTConfig

ACTION = "action"
HEADS = ("action", "object_pos", "joint_pos", "joint_vel")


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


class _Heads(nn.Module):
    """The policy's network as a function of positional tensors, for tracing."""

    def __init__(self, policy: PTPolicy, keys: list[str]):
        super().__init__()
        self.policy, self.keys = policy, keys

    def forward(self, *inputs: Tensor) -> tuple[Tensor, ...]:
        out = self.policy._encode(dict(zip(self.keys, inputs, strict=True)))
        return tuple(out[h] for h in self.policy.head_names)


class PTPolicy(PreTrainedPolicy):
    config_class = PTConfig
    name = "pt"

    def __init__(self, config: PTConfig, dataset_stats: dict | None = None, **kwargs):
        super().__init__(config)
        config.validate_features()
        self.config = config
        pos_key, vel_key = config.history_keys
        feats = config.input_features
        self.keys = {"pos": pos_key, "vel": vel_key}
        dims = {
            "history": feats[pos_key].shape[0] + feats[vel_key].shape[0],
            "context": feats["observation.prev_action"].shape[0] + feats["observation.prev_command"].shape[0],
            "command": feats["observation.goal"].shape[0],
        }
        action_dim = config.output_features[ACTION].shape[0]
        self.heads_out = {"action": action_dim, "object_pos": 3, "joint_pos": action_dim, "joint_vel": action_dim}
        self.head_names = HEADS if config.reconstruction else ("action",)
        self.tokenizer = Tokenizer(config, dims)
        n_tokens = config.n_obs_steps + 2
        if config.encoder == "transformer":
            self.encoder: nn.Module = TransformerEncoder(config, len(self.head_names))
        elif config.encoder == "mlp":
            self.encoder = MLPEncoder(config, n_tokens, transformer_parameter_count(config, len(self.head_names)))
        else:
            self.encoder = LSTMEncoder(config)
        self.heads = nn.ModuleDict({h: nn.Linear(config.dim_model, self.heads_out[h]) for h in self.head_names})
        self._init_target_stats(dataset_stats)
        self.last_reconstruction: dict[str, Tensor] = {}
        self._traced = {}
        self.reset()

    # ------------------------------------------------------------------ normalization of targets
    def _init_target_stats(self, stats: dict | None) -> None:
        """Mean/std of the reconstruction targets, kept as buffers so that they ship with the weights."""
        for name, key in RECON_TARGETS.items():
            dim = self.heads_out[name]
            mean, std = torch.zeros(dim), torch.ones(dim)
            if stats is not None and key in stats:
                mean = torch.as_tensor(stats[key]["mean"], dtype=torch.float32).reshape(dim)
                std = torch.as_tensor(stats[key]["std"], dtype=torch.float32).reshape(dim).clamp_min(1e-6)
            self.register_buffer(f"{name}_mean", mean)
            self.register_buffer(f"{name}_std", std)

    def _normalize_target(self, name: str, x: Tensor) -> Tensor:
        return (x - getattr(self, f"{name}_mean")) / getattr(self, f"{name}_std")

    def _denormalize_target(self, name: str, x: Tensor) -> Tensor:
        return x * getattr(self, f"{name}_std") + getattr(self, f"{name}_mean")

    # ------------------------------------------------------------------ LeRobot policy API
    def get_optim_params(self) -> dict:
        return self.parameters()

    def reset(self) -> None:
        """Clear the observation window: the next frame fills it, as the dataset pads an episode's start."""
        self._queues = {k: deque(maxlen=self.config.n_obs_steps) for k in self.config.input_features}

    def _encode(self, batch: dict[str, Tensor]) -> dict[str, Tensor]:
        """Windows (B, T, d) of the history keys and (B, T, d) or (B, d) of the rest -> head outputs."""
        history = torch.cat([batch[self.keys["pos"]], batch[self.keys["vel"]]], -1)
        last = {k: (v[:, -1] if v.dim() == 3 else v) for k, v in batch.items() if k in self.config.input_features}
        context = torch.cat([last["observation.prev_action"], last["observation.prev_command"]], -1)
        tokens = self.tokenizer(history, context, last["observation.goal"])
        latent = self.encoder(tokens)  # (B, n_queries or 1, D)
        return {h: self.heads[h](latent[:, min(i, latent.shape[1] - 1)]) for i, h in enumerate(self.head_names)}

    def forward(self, batch: dict[str, Tensor]) -> tuple[Tensor, dict]:
        out = self._encode(batch)
        target = batch[ACTION]
        target = target[:, 0] if target.dim() == 3 else target
        bc = nn.functional.mse_loss(out["action"], target)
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
                term = nn.functional.mse_loss(out[name], self._normalize_target(name, t))
                loss = loss + weights[name] * term
                logs[f"loss_{name}"] = term.item()
        return loss, logs

    def train(self, mode: bool = True) -> PTPolicy:
        self._traced: dict[tuple, torch.jit.ScriptModule] = {}  # weights may change: trace again
        return super().train(mode)

    def load_state_dict(self, *args, **kwargs):
        self._traced = {}
        return super().load_state_dict(*args, **kwargs)

    def _encode_optimized(self, batch: dict[str, Tensor]) -> dict[str, Tensor]:
        """``_encode`` through a TorchScript trace frozen for inference, one per input shape set."""
        keys = [k for k in self.config.input_features if k in batch]
        inputs = tuple(batch[k].float() for k in keys)
        shapes = tuple(tuple(x.shape) for x in inputs)
        if shapes not in self._traced:
            module = _Heads(self, keys).eval()
            with torch.jit.optimized_execution(True), warnings.catch_warnings():
                warnings.simplefilter("ignore", torch.jit.TracerWarning)
                self._traced[shapes] = torch.jit.optimize_for_inference(torch.jit.trace(module, inputs))
        return dict(zip(self.head_names, self._traced[shapes](*inputs), strict=True))

    @torch.no_grad()
    def predict_action_chunk(self, batch: dict[str, Tensor], **kwargs) -> Tensor:
        fast = self.config.optimized_inference and not self.training and not torch.is_autocast_enabled("cpu")
        out = self._encode_optimized(batch) if fast else self._encode(batch)
        self.last_reconstruction = {
            name: self._denormalize_target(name, out[name]).float() for name in RECON_TARGETS if name in out
        }
        # float32 whatever the autocast: lerobot-eval runs use_amp policies under torch.autocast and
        # calls .numpy() on the action, which has no bfloat16
        return out["action"][:, None].float()

    @torch.no_grad()
    def select_action(self, batch: dict[str, Tensor], **kwargs) -> Tensor:
        """One control step: push the frame into the window, act on the window."""
        missing = [k for k in self._queues if k not in batch]
        if missing:
            raise KeyError(f"PT inputs missing from the observation: {missing}; it has {sorted(batch)}")
        self._queues = populate_queues(self._queues, batch)
        window = {k: torch.stack(list(q), dim=1) for k, q in self._queues.items()}
        return self.predict_action_chunk(window)[:, 0]
