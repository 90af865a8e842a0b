# The quickstart: the whole FACTR loop in simulation, in about 15 minutes on 2 CPU cores.
#
#   factr compose examples/quickstart.yaml          (or: bash scripts/quickstart.sh)
#
# 1. record: bilateral teleop in MuJoCo. A simulated operator (the task's scripted expert) moves the simulated
#    FACTR leader arm; the leader runs the FACTR control law (gravity compensation, null-space regulation, force
#    feedback from the follower's external joint torque, friction compensation, joint-limit potentials); the
#    MuJoCo Panda follows it through the safety supervisor and pivots a block against a wall. Successful
#    episodes are written as a LeRobot v3.0 dataset.
# 2. train: a small FACTR policy (ACT with a ViT over the front camera and a force token from the joint
#    torques), with the paper's latent-space Gaussian-blur curriculum decayed linearly to 0.
# 3. eval: the policy is rolled out through the same safety path on one training object and one unseen object;
#    results.json, a markdown table in the paper's style and attention/torque plots are written, and the
#    report's location is printed at the end.
#
# Small on purpose: 16 demonstrations and 2000 gradient steps of a small ACT. Measured on the 2-core dev
# machine (shared with another job, OMP_NUM_THREADS=1): 9 minutes end to end; 16 of 32 scripted attempts through
# the dynamic leader succeeded and were kept; the policy then pivoted 0 of 2 training-block and 0 of 2 unseen-block
# episodes (with `mode: kinematic` demonstrations the same run gave 1 of 2 and 2 of 2). With so few trials expect
# anything from 0 to 2 of 2 (session 2, with `train.threads: 1` and a busier machine: 11 minutes, the same counts);
# the paper's comparison is examples/experiment_pivot.yaml (results: docs/RESULTS.md).
job: [record, train, eval]
seed: 0
output_dir: runs/quickstart

task:
  type: pivot

arms:
  - name: arm
    # dynamic: the simulated leader has servo dynamics and the operator's spring-damper hand, so the force
    # feedback term really pushes back on the operator (mediated, mu_f = 0.3 by default). About 3 in 4 scripted
    # pivots succeed this way; failed ones are dropped (record.keep_only_success). `mode: kinematic` (the leader
    # reads exactly the operator's targets) records faster and never fails, at the cost of no feedback.
    leader: {type: sim, mode: dynamic}
    follower: {type: mujoco, arm: panda}
    torque_terms:
      - {type: gravity}
      - {type: null_space}
      - {type: force_feedback}
      - {type: friction}
      - {type: joint_limits}

cameras:
  - {type: mujoco, name: front, width: 96, height: 96}

teleop:
  rate_hz: 500
  live: false

record:
  root: runs/quickstart/data
  episodes: 16
  fps: 10
  object_set: train

train:
  policy:
    type: act
    preset: cpu
    use_force: true
    chunk_size: 10
    vision: {type: vit, size: tiny, depth: 2, image_size: 96, tokens: patch}
  curriculum:
    operator: {type: blur, space: latent}
    scheduler: {type: linear, sigma0: 5.0, warmup_steps: 100}
  steps: 2000
  # one torch thread: on 2 cores shared with rendering or other work, torch's default pool (one per core)
  # oversubscribes them and training runs several times slower
  threads: 1
  batch_size: 32
  warmup_steps: 50
  val_fraction: 0.0
  log_every: 50
  checkpoint_every: 1000

eval:
  object_sets: [train, test]
  objects_per_set: 1
  episodes: 2
  label: FACTR (quickstart)
  plot_episodes: [0]
