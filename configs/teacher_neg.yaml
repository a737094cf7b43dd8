# The teacher of the paper: PPO with the 81-D privileged observation (orca-lerobot train-teacher).
# Departures from the paper's values and why: orca_lerobot/teacher/config.py.
#
# The -z specialist of the general task; configs/teacher.yaml is its +z twin. With a
# random sign, PPO on this budget learned one direction only (-z at 7 RPM, +z 0.1 RPM after 37 min:
# runs/teacher_random_sign), so the shipped teacher is the pair, picked by the command's sign.
#
# Its plateau (4-5 RPM under the protocol after 100-150 min) is not this task's difficulty: from
# scratch on the first task's physics (55 mm only, no rate limit, latency or pushes), also with the
# finger contacts off and a grippier cube (cube friction 1.0, or 0.8-2.0), -z reached 7.4-8.1 RPM on
# the 20-s curve within 11 min in each of 3 runs and then stayed at 5-8 for 15-40 min; +z from
# scratch in that same config reached 0.85 RPM in 11 min. The +z specialist's gait was found under
# the first physics (MuJoCo's max friction combine, no finger contacts) and survived the fine-tune.
# Started from the +z actor instead (--init_from policies/teacher/pos, its first 50 iterations
# training only the critic, seed 6000): the +z gait was gone within 100 iterations of the release
# (+z 12.3 -> 0.04 RPM on the curve) and -z stayed at 0.18-0.19 RPM through 11 min, where this
# config from scratch had reached 5.0 RPM at 12.8 min.
# Two more seeds from scratch (8000, 9000; 27 min each): the same plateau, 5.8 RPM at the end of
# both, after 8.2 RPM with drops at 2 min (seed 8000) while the holding terms were still ramping in.
# Not the holding terms, though: seed 8000 again with one of them cut (26 min each, side by side),
# r_smooth at -0.1 (a tenth) or r_pos at 2.5 (a quarter): 5.4-7.5 and 5.3-8.4 RPM on the curve over
# 2-26 min, 6.3 and 6.0 at 26 min (the run above: 4.8-8.2, 5.8 at 26.5 min). Nor the critic's
# blindness to the randomized physics: --ppo.critic_physics=true at seeds 8000 and 9000, 4.6-7.2 RPM
# over 2-25 min, 5.4 and 5.2 at 25 min (without it: 5.3 and 6.1). Nor the exploration noise, which
# stays at the initial std 0.5 in every -z run: --ppo.init_std=0.25 at both seeds, 5.3-6.7 RPM over
# 7-21 min, 5.9 and 5.5 at 20.7 min (without: 5.5 and 6.3 at 21.2 min). Nor the batch: 512 envs
# (the curriculum over 500 iterations, the same wall time), seed 8000: 4.3-6.5 RPM over 3-23 min,
# 4.3 at 23.1 min (without: 4.8 at 23.0); only its 45 mm column was higher over 7-23 min
# (4.6-6.3 RPM, without 1.8-3.3). The contacts sim/model.py
# lacked until 2026-12-20 (each finger's first link, mp, against its neighbour's links: 15 body
# pairs, now NEIGHBOUR_LINKS there) do not lift it either (seed 8000 with a throwaway patch of them:
# 6.5-7.7 RPM over 11-27 min, then 3.9-6.0 over 29-47 min), but they keep the gait physical. So the
# shipped -z is that run with them in the model: seed 8000, 48.5 min in two chunks (18.6 + 30), 5.1-6.4
# RPM on the curve at the end; 0.0% of its frames have two links over 2 mm inside each other (deepest
# 1.2 mm; scripts/measure_interpenetration.py, 55 mm, -1.5 rad/s) where the -z it replaced (152 min,
# without them) had 6.4% (6.1 mm). Under the protocol (32 x 60 s, seeds 12345+, paired on the seeds
# with the one it replaced, Wilcoxon): 55 mm 4.81 RPM (was 5.03, p = 0.89), 45 mm 3.04 (4.14, p = 0.027),
# 65 mm 2.55 (1.37, p = 0.023); drops per trial 4.8 / 1.0 / 14.4 (were 2.4 / 0.0 / 26.3).
# Not every seed's gait keeps the fingers apart with them: seed 9000, side by side, was at 7.0-7.7 RPM
# on the curve at 9-21 min but pressed neighbouring fingers together (middle pp on ring pp, index pp
# on middle pp: soft contacts under load), 8.3% of frames over 2 mm at 31 min, 4.3% at 61 min
# (runs/teacher_neg_mp_s9000, not shipped; at 31 min, 55 mm: 5.14 RPM with 12.1 drops per trial).
# Why every run lands there: the thumb alone turns the cube about -z (scripts/measure_drive_torque.py,
# 4 trials x 15 s): the -z shipped before, seed 8000 with the mp contacts and seed 8000 with 512 envs all
# drive it with the thumb (+23 to +53 mN m along the command, 99% or more of the driving torque,
# 81-93% of it its ip link), the fingers touch the cube in under 3% of the frames, and the cube's
# friction on the palm's heel (the tower box) takes the torque back. The +z gait turns it with the pinky's, ring's
# and middle finger's pp links (+42, +8, +8 mN m) against the thumb and the palm. Holding the thumb
# at its home pose so that PPO has to find a finger gait (--lock_joints, seed 8000) did not: -z stayed
# at 0.06-0.14 RPM over 16 min, where the same seed without the lock had 8.2 RPM at 2 min. With the
# thumb's abduction alone held (lock_joints: [thumb_abd]; its ROM -20 to 42 deg, the hand's one
# asymmetric abduction): 0.02-0.05 RPM over 11 min. The -z gait cannot do without that joint.
# Nor is that joint's lower limit (-20 deg, where the -z gait commands it in 54.5% of frames) what caps
# the -z gait shipped before (152 min): its actor with the limit moved out (where it saturates thumb_abd low, the target
# goes 15 or 30 deg further, the joint's range and clamp widened to match; 55 mm, -1.5 rad/s, 32 x 60 s,
# seeds 12345+) turned the cube at 4.93 and 3.76 RPM with 9.8 and 11.7 drops per trial, against 5.03 and
# 2.4 as it was (a throwaway patch of the joint table; a gait trained with more range is untested).
# The lever found 2026-12-21 (not in the model yet): the palm's friction. With the palm's and the
# tower's geoms at friction 0.2 (x the hand's randomized 0.8-2.0) and a priority over the cube, so
# that their contacts with the cube take that value instead of the hand-cube average (a throwaway
# patch of sim/model.py; everything else this config, side by side on the 2 cores), -z from scratch
# reached 14.7 and 11.9 RPM on the 20-s curve at 13 min and 14.1 and 16.1 at 32.5 min, drops per
# 20-s evaluation falling to 0.5 and 0.9 (seeds 8000, 9000; these seeds with the hand's friction on
# the palm: 6.0 and 6.9 at 12 min, 5.8 and 6.3 at 30.5 min). Under the protocol (32 x 60 s, seeds
# 12345+, -1.5 rad/s) after 35 and 33 min, the curriculum half ramped in: 55 mm 12.31 [10.29, 14.34]
# and 10.04 [7.34, 12.64] RPM with 13.3 and 8.8 drops per trial, 45 mm 5.69 and 3.53, 65 mm 6.06 and
# 6.03 (the shipped -z: 4.81, 3.04, 2.55). The shipped +z specialist in that world: 11.14 RPM at 55 mm
# with 3.2 drops (14.76 and 0.25 in its own), so +z leans on the palm's drag. Resumed to 49 and 47.5 min
# (curriculum at about 78%): 6.57 [5.02, 8.17] and 9.49 [6.88, 12.11] RPM at 55 mm, 3.7 and 7.6 drops;
# seed 8000 traded turning for holding as the holding terms ramped in (curve 13.4 -> 4.4 RPM over
# 36-47 min, return up), seed 9000 kept 12-15 on the curve. So the palm's drag caps the -z gait, and
# at full weights the holding terms may still outweigh turning. Carried into the model's world by
# a training curriculum it was not (teacher/palm_friction.py, 2026-12-21): seed 9000's run above,
# resumed at 47.6 min with --palm_friction.friction=0.2 --palm_friction.ramp_start=850
# --palm_friction.ramp_end=1350 (the palm's contact ramped linearly to the model's; the curve's
# evaluations run in the model's world): -z 4.8-4.9 RPM on the curve at iteration 800, before the
# ramp (13.1 on the slippery palm), 4.5-5.1 over the ramp, 4.4-5.4 with 0.0 drops over the 244
# iterations after it (to 102.6 min). Under the protocol (55 mm, -1.5 rad/s, 32 x 60 s, seeds
# 12345+): 3.69 [2.89, 4.57] RPM, 3.6 drops per trial, against the shipped -z's 4.81 on the same
# seeds (paired Wilcoxon p = 0.004, d_z = -0.48). A second copy ramping over 1000-1250 read
# 4.6-5.2 through iteration 1000 and was stopped. So the slippery-palm gait does not survive the
# model's palm; the model keeps its friction (every hand geom 1.0 x 0.8-2.0, as orca_sim and
# orcahand_description; the newer ORCA hands carry a skin on the palm as on the fingers, which
# speaks against a slippery one) until the real palm's friction is measured (tilt it until the
# cube slides: mu = tan of the angle).
actor: teacher
run_dir: runs/teacher_neg
sim:
  num_envs: 256
  cube_size_mm: 55
  cube_size_range_mm: [45, 65]  # drawn per env at each reset (the paper's cubes and all between)
  nthread: 1
  seed: 8000  # the shipped -z (above)
  task:
    max_step_rad: 0.3  # the hand's rate limit (OrcaHandConfig.max_step_rad), applied in training too
    latency_steps: 1  # readings 0-1 control step late, per episode
    command:
      random_sign: false
      direction: -1
      speed_range: [0.5, 1.5]
      resample_prob: 0.3  # a third of the episodes change speed once: follow the command, not a habit
    push:
      prob: 0.01  # about one push per 5 s (HORA, LEAP hand sim)
    # Curriculum (2-CPU budget): only the direction term is at the paper's weight from the start;
    # the "holding" rewards (position, speed magnitude) and every regularizer ramp in linearly over
    # the first `iterations`, so that turning the cube, not holding it still, is the first optimum.
    # (Measured here: eval RPM 1.0 after 13 min this way, <= 0.34 with the other curricula tried.)
    curriculum:
      iterations: 1000
      terms: [pos, mag, smooth, vel, act, rate]
checkpoint_minutes: 3.0
eval_interval: 50
action_scale: null
