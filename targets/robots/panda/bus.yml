# The Franka Panda's CANopen bus (docs/bus-file.md): seven CiA 402 drives,
# joints 1-4 (nodes 1-4) on the first bus and 5-7 (nodes 5-7) on the second,
# as the HIL checks run it with two interfaces (firmware --iface vcan0,vcan1:
# the joints split at (7 + 1) / 2 = 4). Exactly the built-in joint map
# sim::robot_joint_map(Robot::panda, 1, 4) (sim/include/osftde/sim/robot_joint_maps.hpp)
# and the master settings the firmware uses with --realtime
# (targets/firmware/main.cpp; lock-step relaxes the watchdogs to about a second).
# Period 2 ms: four drives on one 1 Mbit/s bus need more than 1 ms (bus load).
# The unit test BusFile.ShippedPandaIsTheBuiltInMap checks both.

master:
  node_id: 127
  sync_period: 0.002             # [s], 0x60C2 = 2 x 10^-3 s
  bitrate: 1000000               # [bit/s], both buses
  heartbeat_producer: 50         # [ms]
  heartbeat_timeout: 250         # [ms]
  drive_heartbeat_producer: 50   # [ms] 0x1017
  drive_heartbeat_consumer: 250  # [ms] 0x1016:1
  rpdo_timeout: 100              # [ms] 0x1400:5
  sdo_timeout: 250               # [ms]
  boot_timeout: 3000             # [ms]
  quick_stop_option: 2           # 0x605A
  abort_connection_option: 3     # 0x6007
  buses: [vcan0, vcan1]

defaults:
  eds: ../../../sim/drives/osftde_drive.eds
  sign: 1
  gear_ratio: 100
  counts_per_turn: 131072        # 2^17, 0x608F:1
  max_torque: 3000               # [per mille] 0x6072: 3x rated (87 N m and 12 N m at the joint)
  rpdo:
    1:
      enabled: true
      cob_id: auto
      transmission: 1
      mapping:
        - {index: 0x6040, sub_index: 0}   # controlword
        - {index: 0x6071, sub_index: 0}   # target torque
  tpdo:
    1:
      enabled: true
      cob_id: auto
      transmission: 1
      mapping:
        - {index: 0x6041, sub_index: 0}   # statusword
        - {index: 0x6064, sub_index: 0}   # position actual
    2:
      enabled: true
      cob_id: auto
      transmission: 1
      mapping:
        - {index: 0x606C, sub_index: 0}   # velocity actual

nodes:
  panda_joint1: {node_id: 1, bus: vcan0, rated_torque: 0.29}   # 0x6076 = 290 mN m, 29 N m rated at the joint
  panda_joint2: {node_id: 2, bus: vcan0, rated_torque: 0.29}
  panda_joint3: {node_id: 3, bus: vcan0, rated_torque: 0.29}
  panda_joint4: {node_id: 4, bus: vcan0, rated_torque: 0.29}
  panda_joint5: {node_id: 5, bus: vcan1, rated_torque: 0.04}   # 0x6076 = 40 mN m, 4 N m rated at the joint
  panda_joint6: {node_id: 6, bus: vcan1, rated_torque: 0.04}
  panda_joint7: {node_id: 7, bus: vcan1, rated_torque: 0.04}
