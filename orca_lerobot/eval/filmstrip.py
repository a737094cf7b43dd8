"""Pictures of the cube turning: a filmstrip (a PNG grid of frames) and a GIF of a policy rendered
offscreen with ``mujoco.Renderer``, in the training world or the reality proxy.

The policy drives one trial of the protocol's cell (the same path as ``evaluate``); every
``every``-th control step is rendered from the model's ``overview`` camera (a free camera aimed at
the cube where the model has none). Rendering needs an OpenGL backend (MUJOCO_GL=egl, the
package's default, or osmesa); where none works ``render`` raises ``NoGLError`` and the report
says so instead of showing a picture.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np

from orca_lerobot.protocol import EvalProtocol


class NoGLError(RuntimeError):
    """No OpenGL backend for offscreen rendering on this machine."""


_PROBE = """
import mujoco
m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='.1'/></worldbody></mujoco>")
r = mujoco.Renderer(m, 8, 8)
r.update_scene(mujoco.MjData(m))
r.render()
r.close()
"""


@cache
def gl_available() -> tuple[bool, str]:
    """Whether ``mujoco.Renderer`` works here, and the backend or the error. Probed in a child
    process: a broken GL stack can abort the process that tries it (seen with GLFW and no display),
    and MuJoCo fixes its backend when it is first imported, so the caller's import order must not
    decide the answer."""
    import os
    import subprocess
    import sys

    import orca_lerobot  # noqa: F401  (sets MUJOCO_GL's default before the child inherits it)

    backend = os.environ.get("MUJOCO_GL", "")
    try:
        run = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return False, f"MUJOCO_GL={backend!r}: {type(exc).__name__}: {exc}"
    if run.returncode != 0:
        last = (run.stderr.strip().splitlines() or [f"exit status {run.returncode}"])[-1]
        return False, f"MUJOCO_GL={backend!r}: {last}"
    return True, backend or "default"


def _camera(model, data):
    import mujoco

    if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, "overview") >= 0:
        return "overview"
    cam = mujoco.MjvCamera()
    cube = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "cube")
    cam.lookat[:] = data.xpos[cube] if cube >= 0 else model.stat.center
    cam.distance, cam.azimuth, cam.elevation = 0.35, 135.0, -35.0
    return cam


def render(
    policy_dir: str | Path,
    protocol: EvalProtocol,
    seconds: float = 6.0,
    every: int = 10,
    size: tuple[int, int] = (240, 320),
) -> list[np.ndarray]:
    """Frames (H, W, 3) of the first trial of ``protocol`` driven by the policy, every ``every`` steps."""
    import dataclasses

    import mujoco
    import torch

    from orca_lerobot.eval.conditions import sim_config
    from orca_lerobot.rollout.load import load_policy
    from orca_lerobot.rollout.trials import check_actions
    from orca_lerobot.rollout.vecenv import OrcaVecEnv

    ok, why = gl_available()
    if not ok:
        raise NoGLError(why)
    torch.set_num_threads(1)
    policy = load_policy(policy_dir)
    cfg = sim_config(dataclasses.replace(protocol, trials=1, seconds=seconds), nthread=1)
    env = OrcaVecEnv(cfg)
    policy.reset()
    groups = env.get_observations()
    model = env.sim.batch.get_model(0)
    renderer = mujoco.Renderer(model, *size)
    frames = []
    try:
        for step in range(env.sim.max_steps):
            action = check_actions(policy.act(groups, env.raw), step, str(policy_dir))
            groups, _, _, _ = env.step(torch.as_tensor(action))
            if step % every == 0:
                data = env.sim.batch.get_data(0)
                mujoco.mj_forward(model, data)
                renderer.update_scene(data, camera=_camera(model, data))
                frames.append(renderer.render().copy())
    finally:
        renderer.close()
    return frames


def save_filmstrip(frames: list[np.ndarray], path: Path, columns: int = 6, every_s: float | None = None) -> Path:
    """The frames as one PNG grid (``columns`` a row), each stamped with its time when ``every_s`` is given."""
    from PIL import Image, ImageDraw

    h, w = frames[0].shape[:2]
    rows = -(-len(frames) // columns)
    sheet = Image.new("RGB", (columns * w, rows * h), "white")
    for i, f in enumerate(frames):
        im = Image.fromarray(f)
        if every_s is not None:
            ImageDraw.Draw(im).text((6, 4), f"t = {i * every_s:.1f} s", fill=(255, 255, 255))
        sheet.paste(im, ((i % columns) * w, (i // columns) * h))
    path.parent.mkdir(parents=True, exist_ok=True)
    sheet.save(path)
    return path


def save_gif(frames: list[np.ndarray], path: Path, frame_s: float) -> Path:
    """An animated GIF (Pillow; no FFmpeg needed)."""
    from PIL import Image

    ims = [Image.fromarray(f) for f in frames]
    path.parent.mkdir(parents=True, exist_ok=True)
    ims[0].save(path, save_all=True, append_images=ims[1:], duration=int(1000 * frame_s), loop=0)
    return path


def pictures(
    policy_dir: str, out_dir: str, worlds: tuple[str, ...] = ("sim", "proxy"), seconds: float = 12.0, frames: int = 12
) -> dict:
    """A filmstrip PNG and a GIF per world; {world: {"png", "gif"}} or {"error": why} without GL."""
    from orca_lerobot.sim.model import CONTROL_DT

    out: dict = {}
    every = max(1, round(seconds / CONTROL_DT / frames))
    for world in worlds:
        try:
            shots = render(policy_dir, EvalProtocol(world=world), seconds=seconds, every=every)
        except NoGLError as exc:
            return {"error": str(exc)}
        step_s = every * CONTROL_DT
        out[world] = {
            "png": str(save_filmstrip(shots, Path(out_dir) / f"filmstrip_{world}.png", every_s=step_s)),
            "gif": str(save_gif(shots, Path(out_dir) / f"filmstrip_{world}.gif", step_s)),
            "frames": len(shots),
            "seconds": seconds,
        }
    return out


def markdown_lines(pics: dict, label: str = "PT-Joint, ") -> list[str]:
    """The pictures of ``pictures()`` as Markdown beside a report (its folder), or the reason there
    are none; ``label`` prefixes each world's heading."""
    if "error" in pics:
        return [f"No picture: no OpenGL backend for offscreen rendering ({pics['error']}).", ""]
    lines = []
    for world, what in (("sim", "training world"), ("proxy", "reality proxy")):
        if world in pics:
            f = pics[world]
            lines += [
                f"**{label}{what}** ({f['frames']} frames over {f['seconds']:g} s; [GIF]({Path(f['gif']).name})):",
                "",
                f"![PT-Joint, {what}]({Path(f['png']).name})",
                "",
            ]
    return lines
