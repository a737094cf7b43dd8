# An experiment on the +z specialist, not shipped (orca-lerobot train-teacher --config
# configs/teacher_large_cubes.yaml): the general +z teacher (configs/teacher.yaml's run) fine-tuned on
# the larger cubes. Drawn from 45-65 mm, the 65 mm cube sits at the range's edge and the teacher turns
# it at 2.0 RPM with 8.3 drops per trial. Drawn from 52-66 mm for 50 min on one core, with every
# reward term at full scale from the start (the actor is trained; only the critic starts fresh),
# measured under the protocol (32 x 60 s, seeds 12345+, paired on the seeds against the shipped +z):
#   65 mm: 2.00 -> 5.45 RPM (+3.44 [1.36, 5.63]), drops 8.28 -> 4.34 per trial;
#   45 mm: 14.75 -> 12.86 RPM, drops 0.31 -> 1.59 (p = 0.005); 55 mm: 14.62 -> 15.16, drops 0.47 -> 1.38.
# More drops on the nominal cube is the wrong trade for the targets (DC <= 0.1), so it stays a recipe
# to build on, not the shipped +z. Cells: reports/evals/teacher_large_cubes.
# Two follow-ups, each with the 50-iteration critic warm-up (curve numbers, 8 envs x 20 s): this
# run's actor on 45-66 mm: 65 mm fell 10.7 -> 0.5 RPM by iteration 250; the shipped +z actor on
# 45-66 mm with half of the draws from 60-66 mm (a focus range, commit e31c761, reverted: 45 mm fell 12.0 -> 4.7-7.2
# RPM and 55 mm drops rose 0 -> 0.75-1.6 per 20 s in 26 min while 65 mm stayed at 2.7-3.6
# (4.2 at the start)). One actor that keeps the small cubes and learns the large one was not found.
# 2026-12-22, the actor at a fixed 3e-6 or 1e-5 (--ppo.schedule=fixed --ppo.actor_learning_rate=R,
# 100-iteration critic warm-up), 55-68 or 45-68 mm, 640 iterations: on validation trials the 65 mm drops
# halved (9.7 -> 3.8-4.7 a trial, RPM still under 3) and the 45 mm ones rose 0.4 -> 2.1-8.6
# (reports/teacher_neg_experiments.md, last section). A slower actor does not remove the trade.
# 2026-12-23, this file with the cubes from 58-68 mm (runs/pos_large_58_68, 83 min) as a size specialist
# the teacher pair routes to (ship-policy --large_run): on fresh validation trials, 65 mm 1.77 -> 5.15 RPM
# and 12.0 -> 7.9 drops a trial, but 63 mm drops 6.8 -> 8.1 (p = 0.33) and 60 mm 1.5 -> 7.1, so not shipped
# (reports/teacher_neg_experiments.md, last section; its export is in runs/pos_large_58_68/, runs/pos_large_cont
# continues it).
actor: teacher
run_dir: runs/teacher_pos_big
init_from: policies/teacher/pos  # the general +z teacher (configs/teacher.yaml), as shipped: in every clone
sim:
  num_envs: 256
  cube_size_mm: 55
  cube_size_range_mm: [52, 66]  # 65 mm inside the range, not at its edge
  nthread: 1
  seed: 5000
  task:
    max_step_rad: 0.3  # the hand's rate limit (OrcaHandConfig.max_step_rad), applied in training too
    latency_steps: 1  # readings 0-1 control step late, per episode
    command:
      random_sign: false
      direction: 1
      speed_range: [0.5, 1.5]
      resample_prob: 0.3  # a third of the episodes change speed once: follow the command, not a habit
    push:
      prob: 0.01  # about one push per 5 s (HORA, LEAP hand sim)
    curriculum:
      iterations: 0  # full scales from the start (a fine-tune)
      terms: [pos, mag, smooth, vel, act, rate]
checkpoint_minutes: 3.0
eval_interval: 50
action_scale: null
