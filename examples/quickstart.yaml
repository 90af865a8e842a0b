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
# This is a smoke-sized run: a handful of demonstrations and a few hundred gradient steps give a policy that
# moves sensibly but rarely succeeds. For the paper's comparison see examples/experiment_pivot.yaml.
job: [record, train, eval]
seed: 0
output_dir: runs/quickstart

task:
  type: pivot

arms:
  - name: arm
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
  episodes: 6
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
    scheduler: {type: linear, sigma0: 5.0, warmup_steps: 50}
  steps: 400
  batch_size: 16
  warmup_steps: 50
  val_fraction: 0.0
  log_every: 50
  checkpoint_every: 400

eval:
  object_sets: [train, test]
  objects_per_set: 1
  episodes: 1
  label: FACTR (quickstart)
  plot_episodes: [0]
