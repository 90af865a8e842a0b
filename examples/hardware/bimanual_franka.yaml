# Bimanual FACTR on real hardware (the paper's box-lift setup): two Dynamixel FACTR leaders, two Franka Pandas
# with OpenManipulator-X grippers, force feedback on both arms, a ZED 2 front camera. The bimanual collision
# filter needs the bases of both arms in one world frame (measure them). Read docs/hardware.md first.
#
#   factr validate examples/hardware/bimanual_franka.yaml
#   factr compose examples/hardware/bimanual_franka.yaml
job: record
seed: 0
output_dir: runs/franka_box_lift

arms:
  - name: left
    leader: {type: dynamixel, port: /dev/ttyUSB0, leader_id: factr_leader_left, gripper: true}
    follower:
      type: franka
      robot_ip: 172.16.0.2
      model: panda
      collision: &box_lift_collision   # lifting a box presses hard: raise the reflex thresholds
        lower_torque: [30, 30, 25, 25, 20, 18, 15]
        upper_torque: [60, 60, 50, 50, 40, 35, 30]
        lower_force: [30, 30, 30, 30, 30, 30]
        upper_force: [60, 60, 60, 60, 60, 60]
      gripper: {type: dynamixel, port: /dev/ttyUSB2, servo_id: 1}
    torque_terms: &law
      - {type: gravity}
      - {type: null_space}
      - {type: force_feedback, mu_f: 0.5}
      - {type: friction}
      - {type: joint_limits}
      - {type: gripper_feedback}
    torque_sources: [{type: tau_ext}, {type: gripper_current}]
  - name: right
    leader: {type: dynamixel, port: /dev/ttyUSB1, leader_id: factr_leader_right, gripper: true}
    follower:
      type: franka
      robot_ip: 172.16.1.2           # the second control box, on its own network interface
      model: panda
      collision: *box_lift_collision
      gripper: {type: dynamixel, port: /dev/ttyUSB3, servo_id: 1}
    torque_terms: *law
    torque_sources: [{type: tau_ext}, {type: gripper_current}]

cameras:
  - {type: opencv, name: front, device: /dev/video0, capture_width: 2560, capture_height: 720,
     stereo_eye: left, width: 224, height: 224, fps: 30}

teleop:
  rate_hz: 500
  clock: wall
  collision:
    enabled: true
    min_distance: 0.05
    table_height: 0.0
    bases: [[0.0, 0.45, 0.0, 0.0], [0.0, -0.45, 0.0, 0.0]]   # x, y, z (m), yaw (rad) of each arm's base

record:
  root: data/franka_box_lift
  episodes: 50
  fps: 30
  episode_time_s: 40
  reset_time_s: 15
  task_description: "lift the box with both arms and hold it for two seconds"
