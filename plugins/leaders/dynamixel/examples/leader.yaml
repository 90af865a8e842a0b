# A bare leader config for `factr calibrate plugins/leaders/dynamixel/examples/leader.yaml`
# (in a job it is the `leader:` block of an arm). Find the port with `factr find-port --detect`.
type: dynamixel
port: /dev/ttyUSB0
baudrate: 4000000
leader_id: factr_leader
servo_ids: [1, 2, 3, 4, 5, 6, 7, 8]
servo_models: [XC330-T288-T, XM430-W210-T, XC330-T288-T, XM430-W210-T,
               XC330-T288-T, XC330-T288-T, XC330-T288-T, XC330-T288-T]
gripper: true
joint_signs: [1, 1, 1, 1, 1, 1, 1]
calibration_pose: [0.0, 0.0, 0.0, -1.5708, 0.0, 1.5708, 0.0]
watchdog_ms: 100
