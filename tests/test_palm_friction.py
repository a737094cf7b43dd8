"""The training-only palm friction curriculum: slippery before its ramp, the model's contact after."""

import mujoco
import numpy as np
import pytest

from orca_lerobot.sim.batch import CubeRotationBatch, SimConfig
from orca_lerobot.teacher.palm_friction import PalmFrictionConfig, PalmFrictionCurriculum


def palm_cube_friction(env: CubeRotationBatch, geoms: set[int], k: int) -> list[float]:
    """Sliding friction of env ``k``'s live contacts between the cube and the palm's geoms."""
    m, d = env.batch.get_model(k), env.batch.get_data(k)
    mujoco.mj_forward(m, d)
    cube = m.geom("cube").id
    pairs = [(i, {int(d.contact.geom1[i]), int(d.contact.geom2[i])}) for i in range(d.ncon)]
    return [float(d.contact.friction[i][0]) for i, g in pairs if cube in g and g & geoms]


def test_the_palm_starts_slippery_and_ends_at_the_models_contact():
    plain, env = (CubeRotationBatch(SimConfig(num_envs=3, nthread=1, seed=3)) for _ in range(2))
    palm = PalmFrictionCurriculum(PalmFrictionConfig(friction=0.2, ramp_start=10, ramp_end=20), env)
    geoms = set(palm.geoms.tolist())
    for e in (plain, env):
        for _ in range(20):  # the cube settles onto the palm
            e.step(np.tile(e.home, (3, 1)))
    scale = env.randomizer.params["hand_friction_scale"]
    for k in range(3):
        mus = palm_cube_friction(env, geoms, k)
        assert mus and np.allclose(mus, 0.2 * scale[k])  # before the ramp: the start value
    palm.set_progress(15)  # half way
    model_mu = [palm_cube_friction(plain, geoms, k) for k in range(3)]
    for k in range(3):
        assert np.allclose(palm_cube_friction(env, geoms, k), 0.5 * 0.2 * scale[k] + 0.5 * model_mu[k][0])
    palm.set_progress(20)  # from the ramp's end on, exactly the model's contact
    for k in range(3):
        assert model_mu[k] and np.allclose(palm_cube_friction(env, geoms, k), model_mu[k])
    env.reset(np.array([1]))  # a new draw: the palm follows it
    cube = env.model.geom("cube").id
    assert np.allclose(palm.contact_friction()[1], env.randomizer.fields["geom_friction"][1, cube, 0])


def test_bad_palm_friction_configs_are_named():
    with pytest.raises(ValueError, match="palm_friction.friction"):
        PalmFrictionConfig(friction=0.0)
    with pytest.raises(ValueError, match="ramp_end"):
        PalmFrictionConfig(friction=0.2, ramp_start=10, ramp_end=5)
