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
# machine (shared with other jobs, OMP_NUM_THREADS=1): 8.5 minutes end to end; the policy pivoted the training
# block in 1 of 2 episodes and the unseen one in 2 of 2. With so few trials expect anything from 0 to 2 of 2;
# the paper's comparison is examples/experiment_pivot.yaml (results: docs/RESULTS.md).
# On a 2-core machine that is busy with other work, run it with OMP_NUM_THREADS=1 (torch's thread pool
# oversubscribes loaded cores and training slows several-fold).
job: [record, train, eval]
seed: 0
output_dir: runs/quickstart

task:
  type: pivot

arms:
  - name: arm
    # kinematic: the leader reads exactly the simulated operator's targets while the FACTR control law runs on
    # it. In this snapshot the `dynamic` leader (servo dynamics + the operator's spring-damper hand) does not
    # complete the scripted pivots, so the record stage would find no successful demonstration.
    leader: {type: sim, mode: kinematic}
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
