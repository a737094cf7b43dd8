"""train-pt and lerobot-train --policy.type=pt under ``accelerate launch`` with 2 CPU processes (gloo).

Both must give the loss curve of one process at the same global batch (``--batch_size`` is per
process, as in lerobot-train): every process draws the same permutation, takes its own slice of
each global batch, and DDP averages the gradients, so the two runs differ only in the order in
which fp32 sums are taken.

Tolerance (train-pt, 20 steps, lr 1e-3): |loss_2proc - loss_1proc| <= 1e-4 x loss + 2e-5 at every
step.  Measured here the curves agree to the 5 decimals the curve is written with (a difference of
summation order is ~1e-7 relative per step, and Adam carries it along for 20 steps); 1e-4 leaves
room for other CPUs' kernels, while a wrong split (the per-process batch taken as the global one,
both processes on the same rows, gradients not averaged) moves the loss by more than 1e-2 from the
second step on, which ``test_the_tolerance_tells_a_wrong_global_batch`` checks with the one-process
run at the per-process batch.  lerobot-train logs its loss with 3 decimals, so there the tolerance
is one unit of its last digit (1e-3).
"""

import csv
import os
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

STEPS = 20
TINY = [  # a tiny network: the test is about the data split and the gradient average, not learning
    "--policy.n_obs_steps=3",
    "--policy.dim_model=32",
    "--policy.dim_feedforward=64",
    "--policy.n_encoder_layers=1",
]
REL_TOL, ABS_TOL = 1e-4, 2e-5  # train-pt's curve (5 decimals written)
LEROBOT_TOL = 1e-3 + 1e-9  # lerobot-train's log (3 decimals)
BIN = Path(sys.executable).parent


def _args(root: str, out: Path, batch: int) -> list[str]:
    return [
        "--policy.type=pt",
        "--dataset.repo_id=local/tiny",
        f"--dataset.root={root}",
        f"--steps={STEPS}",
        f"--batch_size={batch}",
        f"--output_dir={out}",
        "--policy.device=cpu",
        "--policy.optimizer_lr=1e-3",
        "--wandb.enable=false",
        "--log_freq=1",
        f"--save_freq={STEPS}",
        "--seed=0",
        *TINY,
    ]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Launch:
    """``accelerate launch`` with ``nproc`` > 1 CPU processes (``script`` alone for 1; torchrun underneath,
    the Accelerator made with ``cpu=True`` from ``--policy.device=cpu``, hence gloo), started at once so
    that its start-up overlaps other work; ``wait`` kills the whole process group if it runs past
    ``timeout``, so a hung rendezvous fails the test instead of hanging it."""

    def __init__(self, script: list[str], nproc: int, log: Path, timeout: float = 240):
        launcher = [
            str(BIN / "accelerate"),
            "launch",
            "--multi_gpu",  # accelerate's torchrun path; with --cpu it would start one process only
            f"--num_processes={nproc}",
            "--num_machines=1",
            "--mixed_precision=no",
            "--dynamo_backend=no",
            f"--main_process_port={_free_port()}",
        ]
        self.cmd = script if nproc == 1 else [*launcher, *script]
        self.log, self.timeout = log, timeout
        env = {**os.environ, "OMP_NUM_THREADS": "1", "HF_HUB_OFFLINE": "1", "CUDA_VISIBLE_DEVICES": ""}
        with log.open("w") as f:  # a file, not a pipe: nothing blocks while the test does other work
            self.proc = subprocess.Popen(self.cmd, stdout=f, stderr=subprocess.STDOUT, env=env, start_new_session=True)

    def wait(self, finished: str | None = None, grace_s: float = 60.0) -> str:
        """The log once the launch exits. ``finished``: the line the script prints after its last
        checkpoint (lerobot-train's "End of training"); a launch still up ``grace_s`` after it is
        killed and counted as done: once, after a passing run, torchrun's gloo teardown hung there
        (training over, checkpoint written) until the timeout, which is lerobot's and torch's exit
        path, not the curve this test checks."""
        start, seen = time.monotonic(), None
        while self.proc.poll() is None:
            now = time.monotonic()
            if seen is None and finished is not None and finished in self.log.read_text():
                seen = now
            if now - start > self.timeout or (seen is not None and now - seen > grace_s):
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()
                if seen is not None:
                    return self.log.read_text()
                pytest.fail(f"{' '.join(self.cmd)} ran past {self.timeout} s (killed):\n{self.log.read_text()[-3000:]}")
            time.sleep(1.0)
        out = self.log.read_text()
        assert self.proc.returncode == 0, f"{' '.join(self.cmd)} failed ({self.proc.returncode}):\n{out[-3000:]}"
        return out


def curve(run: Path) -> list[dict[str, float]]:
    with (run / "loss_curve.csv").open() as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def worst(a: list[dict[str, float]], b: list[dict[str, float]], key: str = "loss") -> float:
    """The largest |a - b| / (REL_TOL * |a| + ABS_TOL) over the steps: <= 1 is within tolerance."""
    assert [r["step"] for r in a] == [r["step"] for r in b] == list(range(1, STEPS + 1))
    return max(abs(x[key] - y[key]) / (REL_TOL * abs(x[key]) + ABS_TOL) for x, y in zip(a, b, strict=True))


@pytest.fixture(scope="module")
def runs(tiny_dataset, tmp_path_factory):
    """The same training three ways: 2 processes x batch 8, 1 process x 16 (the same global batch), 1 x 8."""
    from orca_lerobot.student.train import main as train_pt

    tmp, root = tmp_path_factory.mktemp("ddp"), tiny_dataset["root"]
    two = Launch(["-m", "orca_lerobot.cli", "train-pt", *_args(root, tmp / "two", 8)], 2, tmp / "two.log")
    train_pt(_args(root, tmp / "one", 16))
    train_pt(_args(root, tmp / "one_small", 8))
    log = two.wait()
    return {"log": log, **{k: curve(tmp / k) for k in ("two", "one", "one_small")}}


def test_train_pt_two_processes_follow_the_one_process_curve(runs):
    assert "train-pt: 2 processes (MULTI_CPU, backend gloo), batch 8 per process = global batch 16" in runs["log"]
    assert worst(runs["one"], runs["two"]) <= 1.0
    for term in ("loss_bc", "loss_object_pos", "loss_joint_pos", "loss_joint_vel"):
        assert worst(runs["one"], runs["two"], term) <= 1.0, term
    assert runs["one"][-1]["loss"] != runs["one"][0]["loss"]  # it trained: the curve is not flat


def test_the_tolerance_tells_a_wrong_global_batch(runs):
    # the per-process batch taken as the global one: the first step already sees other rows
    assert worst(runs["one_small"], runs["two"]) > 100.0


def test_lerobot_train_two_processes_follow_the_one_process_curve(tiny_dataset, tmp_path):
    """LeRobot's own trainer with --policy.type=pt: its EpisodeAwareSampler and accelerate's shards."""

    def losses(log: str) -> list[float]:
        return [float(m) for m in re.findall(r"step:\d+ .*?loss:([0-9.]+)", log)]

    extra = ["--policy.push_to_hub=false", "--num_workers=0"]
    root = tiny_dataset["root"]
    script = [str(BIN / "lerobot-train"), *extra]
    two = Launch([*script, *_args(root, tmp_path / "two", 4)], 2, tmp_path / "two.log")
    one = Launch([*script, *_args(root, tmp_path / "one", 8)], 1, tmp_path / "one.log")
    two, one = losses(two.wait("End of training")), losses(one.wait())  # only torchrun's teardown hung
    assert len(one) == len(two) == STEPS, (one, two)
    assert max(abs(a - b) for a, b in zip(one, two, strict=True)) <= LEROBOT_TOL, (one, two)
    assert len(set(one)) > 1
