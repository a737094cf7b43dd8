"""The joint table against orca-core's v1 config and orca_sim's MJCF (the two sources it copies)."""

import importlib.util
from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml

from orca_lerobot import hand

PAPER_ORDER = [
    "wrist",
    "index_abd",
    "middle_abd",
    "pinky_abd",
    "ring_abd",
    "thumb_abd",
    "index_mcp",
    "middle_mcp",
    "pinky_mcp",
    "ring_mcp",
    "thumb_mcp",
    "index_pip",
    "middle_pip",
    "pinky_pip",
    "ring_pip",
    "thumb_pip",
    "thumb_dip",
]


def orca_core_v1() -> dict:
    root = Path(importlib.util.find_spec("orca_core").origin).parent
    return yaml.safe_load((root / "models/v1/orcahand-right/config.yaml").read_text())


def test_order_is_the_papers():
    assert list(hand.JOINT_NAMES) == PAPER_ORDER
    assert [j.group for j in hand.JOINTS] == ["wrist"] + ["abd"] * 5 + ["mcp"] * 5 + ["pip"] * 5 + ["dip"]


def test_roms_equal_orca_core_v1():
    cfg = orca_core_v1()
    assert set(cfg["joint_ids"]) == set(hand.JOINT_NAMES)
    for j in hand.JOINTS:
        assert list(j.rom_deg) == cfg["joint_roms"][j.name], j.name


def test_sensed_joints_are_the_16_finger_joints():
    assert hand.SENSED_MASK.sum() == 16
    assert not hand.SENSED_MASK[hand.WRIST_INDEX]


def test_mjcf_names_and_refs_match_orca_sim():
    pytest.importorskip("orca_sim")
    scene = Path(importlib.util.find_spec("orca_sim").origin).parent / "scene_right.xml"
    m = mujoco.MjModel.from_xml_path(str(scene))
    for j in hand.JOINTS:
        jid = m.joint(j.mjcf_name).id
        assert m.qpos0[m.jnt_qposadr[jid]] == pytest.approx(j.mjcf_ref, abs=1e-6), j.name


def test_orca_degrees_round_trip_and_missing_joint_is_named():
    q = np.linspace(-0.3, 0.3, hand.NUM_JOINTS)
    assert np.allclose(hand.from_orca_degrees(hand.to_orca_degrees(q)), q)
    d = hand.to_orca_degrees(q)
    del d["thumb_dip"]
    with pytest.raises(KeyError, match="thumb_dip"):
        hand.from_orca_degrees(d)


def test_action_mapping_spans_the_rom():
    assert np.allclose(hand.action_to_joint(-np.ones(17)), hand.ROM_LOW)
    assert np.allclose(hand.action_to_joint(np.ones(17)), hand.ROM_HIGH)
    assert np.allclose(hand.joint_to_action(hand.action_to_joint(np.full(17, 0.3))), 0.3)
    assert np.allclose(hand.action_to_joint(np.full(17, 5.0)), hand.ROM_HIGH)  # clipped
