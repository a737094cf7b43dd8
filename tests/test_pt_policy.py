"""The Proprioceptive Transformer as a LeRobot policy."""

import dataclasses
import re

import numpy as np
import pytest
import torch
from lerobot.configs import FeatureType, PolicyFeature

from orca_lerobot import schema
from orca_lerobot.data.fast_dataset import FastWindowDataset
from orca_lerobot.policies.pt.configuration_pt import PTConfig, student_inputs
from orca_lerobot.policies.pt.modeling_pt import PTPolicy

ACTION = {"action": PolicyFeature(type=FeatureType.ACTION, shape=(17,))}


def make(**kw) -> PTPolicy:
    cfg = PTConfig(device="cpu", **kw)
    cfg.output_features = dict(ACTION)
    torch.manual_seed(0)
    return PTPolicy(cfg).eval()


def n_params(p: torch.nn.Module) -> int:
    return sum(x.numel() for x in p.parameters())


def random_frame(b=2):
    return {k: torch.randn(b, f.shape[0]) for k, f in student_inputs("joint").items()}


def test_paper_architecture_and_token_count():
    p = make()
    assert p.config.n_obs_steps == 10 and p.model.tokenizer.pos.shape == (12, 256)  # T + 2 tokens
    enc = p.model.encoder
    assert len(enc.layers) == 3 and enc.layers[0].n_heads == 4
    assert enc.layers[0].ff[0].out_features == 1024
    assert set(p.model.heads) == {"action", "object_pos", "joint_pos", "joint_vel"}
    assert p.model.heads["object_pos"].out_features == 3


def test_encoder_layer_is_pytorchs_pre_norm_layer():
    """The hand-written attention computes what nn.TransformerEncoderLayer(norm_first=True) does,
    also when only the query positions are computed."""
    ref = torch.nn.TransformerEncoderLayer(256, 4, 1024, 0.0, "gelu", batch_first=True, norm_first=True).eval()
    layer = make().model.encoder.layers[0]
    with torch.no_grad():
        layer.qkv.weight.copy_(ref.self_attn.in_proj_weight)
        layer.qkv.bias.copy_(ref.self_attn.in_proj_bias)
        layer.out.load_state_dict(ref.self_attn.out_proj.state_dict())
        layer.norm1.load_state_dict(ref.norm1.state_dict())
        layer.norm2.load_state_dict(ref.norm2.state_dict())
        layer.ff[0].load_state_dict(ref.linear1.state_dict())
        layer.ff[2].load_state_dict(ref.linear2.state_dict())
        x = torch.randn(3, 16, 256)
        want = ref(x)
        assert torch.allclose(layer(x), want, atol=1e-5)
        assert torch.allclose(layer(x, n_out=4), want[:, -4:], atol=1e-5)


def test_mlp_has_the_transformers_parameter_count_within_10_percent():
    t, m, lstm = make(), make(encoder="mlp"), make(encoder="lstm")
    assert abs(n_params(m) - n_params(t)) / n_params(t) < 0.10
    assert n_params(lstm) > 0.3 * n_params(t)


def test_privileged_input_is_refused():
    cfg = PTConfig(
        device="cpu",
        input_features={
            **student_inputs("joint"),
            schema.PRIVILEGED_PREFIX + "object_pos": PolicyFeature(FeatureType.STATE, (3,)),
        },
    )
    with pytest.raises(ValueError, match="privileged"):
        cfg.validate_features()
    # lerobot fills empty input features with every dataset key: PT's default never includes them
    assert not any(schema.is_privileged(k) for k in PTConfig(device="cpu").input_features)
    assert set(PTConfig(device="cpu", sensor_source="motor").input_features) >= {"observation.motor_pos"}


def test_reconstruction_off_removes_its_heads_and_terms():
    p = make(reconstruction=False)
    assert set(p.model.heads) == {"action"}
    batch = {k: v[:, None].repeat(1, 10, 1) for k, v in random_frame(4).items()}
    batch["action"] = torch.randn(4, 17)
    loss, logs = p.forward(batch)  # no privileged targets needed
    assert set(logs) == {"loss_bc"} and torch.isfinite(loss)


def test_select_action_window_and_reset():
    p = make(n_obs_steps=3)
    frames = [random_frame(1) for _ in range(4)]
    out = [p.select_action(f) for f in frames]
    # the first call pads with copies of the first frame, as the dataset pads an episode start
    padded = {k: frames[0][k][:, None].repeat(1, 3, 1) for k in frames[0]}
    assert torch.allclose(out[0], p.predict_action_chunk(padded)[:, 0])
    window = {k: torch.stack([frames[i][k] for i in (1, 2, 3)], 1) for k in frames[0]}
    assert torch.allclose(out[3], p.predict_action_chunk(window)[:, 0])
    p.reset()
    assert torch.allclose(p.select_action(frames[0]), out[0])
    assert set(p.last_reconstruction) == {"object_pos", "joint_pos", "joint_vel"}


def test_episode_start_is_padded_the_same_in_training_and_at_inference(tiny_dataset):
    ds = FastWindowDataset(
        "local/tiny",
        tiny_dataset["root"],
        {k: list(range(-9, 1)) for k in schema.REAL_FEATURES if k.startswith("observation.")},
    )
    p = make()
    keys = list(p.config.input_features)
    start = int(np.flatnonzero(ds.data["episode_index"] == 1)[0])
    for t in range(4):  # frames 0..3 of episode 1: windows reach back before its start
        item = ds[start + t]
        assert item["observation.joint_pos_is_pad"].sum() == 9 - t
        a_train = p.predict_action_chunk({k: item[k][None] for k in keys})[:, 0]
        a_infer = p.select_action({k: ds[start + t][k][-1][None] for k in keys})
        assert torch.allclose(a_train, a_infer, atol=1e-6), t


def test_save_load_round_trip_gives_identical_actions(tmp_path):
    p = make()
    p.model.object_pos_mean.fill_(0.05)  # target statistics ship with the weights
    p.save_pretrained(tmp_path)
    q = PTPolicy.from_pretrained(tmp_path).eval()
    assert q.model.object_pos_mean[0] == pytest.approx(0.05)
    f = random_frame(3)
    assert torch.equal(p.select_action(f), q.select_action(f))


def test_weights_saved_before_the_network_was_its_own_module_load_unchanged(tmp_path):
    """The shipped folders' model.safetensors name parameters without ``model.`` (PTPolicy held the
    layers itself); they load into PTPolicy.model and act the same."""
    from safetensors.torch import load_file, save_file

    p = make()
    p.model.object_pos_mean.fill_(0.05)
    p.save_pretrained(tmp_path)
    new = load_file(tmp_path / "model.safetensors")
    assert new and all(k.startswith("model.") for k in new)
    save_file({k.removeprefix("model."): v for k, v in new.items()}, tmp_path / "model.safetensors")
    q = PTPolicy.from_pretrained(tmp_path).eval()
    assert all(torch.equal(v, q.state_dict()[k]) for k, v in p.state_dict().items())
    f = random_frame(3)
    assert torch.equal(p.select_action(f), q.select_action(f))


def test_the_network_is_a_plain_module_that_traces():
    """PT is called on positional tensors, ACT-style: a trace of it is the policy's network."""
    p = make(n_obs_steps=3)
    window = {k: torch.randn(2, 3, f.shape[0]) for k, f in student_inputs("joint").items()}
    inputs = p._inputs(window)
    traced = torch.jit.trace(p.model, inputs)
    for got, want in zip(traced(*inputs), p.model(*inputs), strict=True):
        assert torch.allclose(got, want, atol=1e-6)
    assert [h.out_features for h in p.model.heads.values()] == [17, 3, 17, 17]  # the joint table's sizes


def _losses(text: str) -> list[float]:
    return [float(x) for x in re.findall(r"step:\d+ .*? loss:([0-9.]+)", text)]


def test_lerobot_train_runs_pt_unchanged_and_lowers_the_loss(tiny_dataset, lerobot_cli, tmp_path):
    out = tmp_path / "run"
    r = lerobot_cli(
        "lerobot-train",
        "--policy.type=pt",
        "--dataset.repo_id=local/tiny",
        f"--dataset.root={tiny_dataset['root']}",
        "--steps=20",
        "--batch_size=16",
        f"--output_dir={out}",
        "--policy.device=cpu",
        "--wandb.enable=false",
        "--log_freq=1",
        "--save_freq=20",
        "--num_workers=0",
        "--policy.optimizer_lr=1e-3",
        "--policy.n_obs_steps=3",
        timeout=600,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    losses = _losses(r.stdout + r.stderr)
    assert len(losses) == 20
    assert np.mean(losses[-5:]) < 0.8 * np.mean(losses[:5]), losses
    model = out / "checkpoints" / "last" / "pretrained_model"
    assert (model / "model.safetensors").exists() and (model / "policy_preprocessor.json").exists()
    assert "loss_object_pos" in r.stdout + r.stderr  # every term is logged


def test_train_pt_fast_loader_same_outputs_layout(tiny_dataset, tmp_path):
    from orca_lerobot.student.train import main

    out = tmp_path / "fast"
    main(
        [
            "--policy.type=pt",
            "--dataset.repo_id=local/tiny",
            f"--dataset.root={tiny_dataset['root']}",
            "--steps=30",
            "--batch_size=32",
            f"--output_dir={out}",
            "--policy.device=cpu",
            "--wandb.enable=false",
            "--log_freq=1",
            "--save_freq=30",
            "--policy.optimizer_lr=1e-3",
            "--policy.n_obs_steps=3",
        ]
    )
    rows = (out / "loss_curve.csv").read_text().splitlines()
    header, data = rows[0].split(","), [list(map(float, r.split(","))) for r in rows[1:]]
    loss = [d[header.index("loss")] for d in data]
    assert len(loss) == 30 and np.mean(loss[-5:]) < 0.8 * np.mean(loss[:5])
    assert {"loss_bc", "loss_object_pos", "loss_joint_pos", "loss_joint_vel"} <= set(header)
    model = out / "checkpoints" / "last" / "pretrained_model"
    q = PTPolicy.from_pretrained(model)
    assert q.config.n_obs_steps == 3 and dataclasses.is_dataclass(q.config)


def test_use_amp_autocasts_in_bf16_only_where_the_cpu_has_native_bf16(monkeypatch, capsys):
    """configs/pt/budgets/cpu.yaml turns use_amp on for AMX; on a CPU that emulates bf16 (about 8x
    slower, orca_lerobot/bf16.py) train-pt trains in fp32 and says so."""
    from orca_lerobot import bf16
    from orca_lerobot.student.train import autocast_dtype

    cfg = PTConfig(use_amp=True, device="cpu")
    monkeypatch.setattr(bf16, "native_bf16", lambda device: True)
    assert autocast_dtype(cfg) == torch.bfloat16
    monkeypatch.setattr(bf16, "native_bf16", lambda device: False)
    assert autocast_dtype(cfg) is None and "bf16 autocast off" in capsys.readouterr().out
    assert autocast_dtype(PTConfig(use_amp=False, device="cpu")) is None


def test_a_missing_input_is_named():
    p = make()
    frame = random_frame(1)
    del frame["observation.joint_vel"]
    with pytest.raises(KeyError, match="observation.joint_vel"):
        p.select_action(frame)


def test_the_preprocessor_splits_a_robots_observation_state():
    from orca_lerobot.policies.pt.processor_pt import make_pt_pre_post_processors
    from orca_lerobot.robots.features import STATE_DIM, state_layout

    p = make()
    pre, _ = make_pt_pre_post_processors(p.config, dataset_stats=None)
    state = torch.arange(STATE_DIM, dtype=torch.float32)[None]
    out = pre({"observation.state": state})
    sl = state_layout()
    assert torch.equal(out["observation.goal"], state[:, sl["observation.goal"]])
    assert "observation.state" not in out and set(p.config.input_features) <= set(out)


@pytest.mark.parametrize("encoder", ["transformer", "lstm"])
def test_optimized_inference_gives_the_eager_networks_actions(encoder):
    p = make(encoder=encoder)
    window = {k: torch.randn(3, 10, f.shape[0]) for k, f in student_inputs("joint").items()}
    fast = p.predict_action_chunk(window)
    recon = dict(p.last_reconstruction)
    with torch.no_grad():
        eager = p._encode(window)
    assert torch.allclose(fast[:, 0], eager["action"], atol=1e-5)
    assert torch.allclose(recon["object_pos"], p.model.denormalize_target("object_pos", eager["object_pos"]), atol=1e-5)
    with torch.no_grad():  # new weights are seen: loading clears the traces
        p.load_state_dict({k: v + 0.01 for k, v in p.state_dict().items()})
    assert not torch.allclose(p.predict_action_chunk(window), fast)
