# Collect scripted demonstrations of bimanual box lifting in simulation, through bilateral teleoperation:
# the scripted expert moves two simulated FACTR leaders, the MuJoCo followers track them through the safety
# supervisor and the placo collision filter, and every successful episode is committed atomically to a LeRobot
# v3.0 dataset (front camera as PNG in the parquet, follower joints, external joint torque, grippers, the
# leaders' commanded targets and the targets actually sent). Re-running resumes the dataset.
#
#   factr compose examples/record_sim.yaml
#   factr compose examples/record_sim.yaml --set record.episodes=2 --set record.root=/tmp/ds
#   factr replay /tmp/ds examples/record_sim.yaml --episode 0
job: record
seed: 0
output_dir: runs/record_sim

task: {type: box_lift}

arms:
  - name: left
    leader: {type: sim, mode: dynamic}
    follower: {type: mujoco, arm: panda}
    torque_terms: &law
      - {type: gravity}
      - {type: null_space}
      - {type: force_feedback}
      - {type: friction}
      - {type: joint_limits}
  - name: right
    leader: {type: sim, mode: dynamic}
    follower: {type: mujoco, arm: panda}
    torque_terms: *law

cameras:
  - {type: mujoco, name: front, width: 128, height: 128}

teleop:
  rate_hz: 500
  operator_rate_hz: 100
  live: true
  collision: {enabled: true, min_distance: 0.03, table_height: 0.0, table_margin: 0.01}

record:
  root: data/box_lift
  episodes: 10
  fps: 30
  object_set: train          # boxes drawn (seeded) from the task's training set
  keep_only_success: true    # failed scripted episodes are dropped, not written
  task_description: "lift the box with both arms"
