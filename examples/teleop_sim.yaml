# Bilateral teleoperation in simulation: two simulated FACTR leader arms, moved by a simulated operator (the
# box_lift task's scripted expert), drive two MuJoCo Pandas that lift a box together. Each leader runs the
# FACTR control law (gravity compensation, null-space regulation, force feedback from the follower's external
# joint torque, friction compensation, joint-limit potentials); the safety supervisor sits between leader and
# follower (start-up alignment, step clamp, staleness watchdogs, NaN guard, torque saturation) and the placo
# collision filter keeps the two followers apart and off the table. The session runs in lockstep on the
# simulated clock (faster than real time) for one task episode and writes its telemetry and safety trips to
# runs/teleop_sim/teleop_session.json.
#
#   factr compose examples/teleop_sim.yaml        (or: factr teleop examples/teleop_sim.yaml)
#   factr compose examples/teleop_sim.yaml --set teleop.duration_s=5
job: teleop
seed: 0
output_dir: runs/teleop_sim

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

teleop:
  rate_hz: 500
  operator_rate_hz: 100        # the scripted hand updates its target at 100 Hz (held in between)
  live: true                   # rate, jitter, modes and trips in the terminal
  safety:
    max_joint_step: 0.05
    startup_threshold: 0.2
    stale_follower_s: 0.05
    stale_leader_s: 0.05
  collision:
    enabled: true
    min_distance: 0.03
    table_height: 0.0
    table_margin: 0.01
