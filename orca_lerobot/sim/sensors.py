"""What the real ORCA hand can measure: joint encoders and the motor-side estimate.

Both models keep per-environment state (biases, backlash) and are vectorized over N
environments; each environment draws from its own generator so that a batch equals N single
environments with the same seeds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from orca_lerobot import hand


@dataclass(frozen=True)
class JointSensorConfig:
    """Magnetic angle sensors at the 16 finger joints (the paper's AS5600)."""

    bits: int = 12  # AS5600: 4096 counts per turn
    bias_std: float = 0.01  # rad, per episode b ~ N(0, sigma_b^2) (paper's model; value ours)
    noise_std: float = 0.004  # rad, per step n ~ N(0, sigma_n^2)
    vel_noise_std: float = 0.05  # rad/s, per step, on top of differencing


@dataclass(frozen=True)
class MotorEncoderConfig:
    """Joint angle inferred from the motor through the tendon (what PT-Motor sees).

    estimate = offset + (1 + gain) q + tau / k_cable (cable stretch under load)
               - friction hysteresis * sign(joint velocity), seen through a backlash dead band,
               + per-step noise.
    offset and gain are what calibration against hard stops leaves of the tendon routing's
    non-linearity.  Parameters are drawn per episode and per joint.
    """

    offset_std: float = 0.02  # rad
    gain_error: float = 0.02  # |gain| <= this, uniform
    stiffness_range: tuple[float, float] = (4.0, 16.0)  # N m / rad, log-uniform
    backlash_range: tuple[float, float] = (0.0, 0.035)  # rad, full dead-band width (0-2 deg)
    hysteresis_range: tuple[float, float] = (0.0, 0.017)  # rad (0-1 deg)
    noise_std: float = 0.002  # rad, motor encoder resolution through the pulley


class NoiseBank:
    """Per-step standard normal noise, drawn from each env's own generator a block of steps at a
    time: one generator call per env every ``block`` steps instead of one per step, and still
    the same stream for env i of a batch as for a single env with env i's seed."""

    def __init__(self, num_envs: int, channels: int, block: int = 64):
        self.block, self.channels = block, channels
        self.buf = np.zeros((num_envs, block, channels, hand.NUM_JOINTS))
        self.pos = block  # empty: the first draw fills it

    def draw(self, rngs: list[np.random.Generator]) -> np.ndarray:
        """(N, channels, 17) standard normals for this step, every env at once."""
        if self.pos == self.block:
            for i, r in enumerate(rngs):
                self.buf[i] = r.standard_normal((self.block, self.channels, hand.NUM_JOINTS))
            self.pos = 0
        out = self.buf[:, self.pos]
        self.pos += 1
        return out


def quantize(q: np.ndarray, bits: int) -> np.ndarray:
    step = 2 * np.pi / (1 << bits)
    return np.round(q / step) * step


class JointSensors:
    """Per-env bias, per-step noise, quantization; velocity by differencing at the control rate."""

    def __init__(self, cfg: JointSensorConfig, num_envs: int, dt: float):
        self.cfg, self.dt = cfg, dt
        self.bias = np.zeros((num_envs, hand.NUM_JOINTS))
        self.prev = np.zeros((num_envs, hand.NUM_JOINTS))
        self.noise = NoiseBank(num_envs, channels=2)  # position, velocity

    def reset(self, ids: np.ndarray, rngs: list[np.random.Generator], q: np.ndarray) -> None:
        for i in ids:
            self.bias[i] = rngs[i].normal(0.0, self.cfg.bias_std, hand.NUM_JOINTS) * hand.SENSED_MASK
        self.prev[ids] = quantize(q[ids] + self.bias[ids], self.cfg.bits)

    def read(self, q: np.ndarray, rngs: list[np.random.Generator]) -> tuple[np.ndarray, np.ndarray]:
        """(position, velocity) for every env; unsensed joints (the wrist) read NaN."""
        z = self.noise.draw(rngs)
        pos = quantize(q + self.bias + self.cfg.noise_std * z[:, 0], self.cfg.bits)
        vel = (pos - self.prev) / self.dt + self.cfg.vel_noise_std * z[:, 1]
        self.prev = pos
        return np.where(hand.SENSED_MASK, pos, np.nan), np.where(hand.SENSED_MASK, vel, np.nan)


class MotorEncoders:
    """Tendon transmission seen from the motor: stretch, backlash and friction hysteresis."""

    def __init__(self, cfg: MotorEncoderConfig, num_envs: int, dt: float):
        self.cfg, self.dt = cfg, dt
        shape = (num_envs, hand.NUM_JOINTS)
        self.stiffness = np.full(shape, np.sqrt(np.prod(cfg.stiffness_range)))
        self.offset = np.zeros(shape)
        self.gain = np.zeros(shape)
        self.backlash = np.zeros(shape)
        self.hysteresis = np.zeros(shape)
        self.slack = np.zeros(shape)  # position of the dead band's centre relative to the motor
        self.prev = np.zeros(shape)
        self.noise = NoiseBank(num_envs, channels=1)

    def reset(self, ids: np.ndarray, rngs: list[np.random.Generator], q: np.ndarray) -> None:
        c = self.cfg
        lo, hi = np.log(c.stiffness_range)
        for i in ids:
            r = rngs[i]
            self.stiffness[i] = np.exp(r.uniform(lo, hi, hand.NUM_JOINTS))
            self.offset[i] = r.normal(0.0, c.offset_std, hand.NUM_JOINTS)
            self.gain[i] = r.uniform(-c.gain_error, c.gain_error, hand.NUM_JOINTS)
            self.backlash[i] = r.uniform(*c.backlash_range, hand.NUM_JOINTS)
            self.hysteresis[i] = r.uniform(*c.hysteresis_range, hand.NUM_JOINTS)
        self.slack[ids] = self.offset[ids] + (1 + self.gain[ids]) * q[ids]
        self.prev[ids] = self.slack[ids]

    def read(
        self, q: np.ndarray, qd: np.ndarray, torque: np.ndarray, rngs: list[np.random.Generator]
    ) -> tuple[np.ndarray, np.ndarray]:
        stretched = self.offset + (1 + self.gain) * q + torque / self.stiffness - self.hysteresis * np.sign(qd)
        # backlash: the estimate only moves once the motor has taken up the slack
        half = 0.5 * self.backlash
        self.slack = np.clip(self.slack, stretched - half, stretched + half)
        pos = self.slack + self.cfg.noise_std * self.noise.draw(rngs)[:, 0]
        vel = (pos - self.prev) / self.dt
        self.prev = pos
        return pos, vel

    def params(self, i: int) -> dict[str, list[float]]:
        return {
            "offset": self.offset[i].round(5).tolist(),
            "gain": self.gain[i].round(5).tolist(),
            "cable_stiffness": self.stiffness[i].round(4).tolist(),
            "backlash": self.backlash[i].round(5).tolist(),
            "hysteresis": self.hysteresis[i].round(5).tolist(),
        }
