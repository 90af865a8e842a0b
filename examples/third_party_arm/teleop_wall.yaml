# Bilateral teleoperation of the third-party toy arm: the toy leader's scripted hand sweeps joint 1 into the
# arm's virtual wall; force feedback (from factr-leader) pushes the hand back.
job: teleop
seed: 0
output_dir: runs/toy_wall
arms:
  - name: toy
    leader: {type: toy_leader, sweep_amplitude: 1.2, sweep_period_s: 2.0}
    follower: {type: toy_arm, wall_angle: 0.5, wall_stiffness: 50.0}
    torque_terms:
      - {type: force_feedback}
teleop:
  rate_hz: 500
  duration_s: 2.0
