# The paper 3-DOF arm's CANopen bus (docs/bus-file.md): three CiA 402 drives,
# nodes 1-3, on one bus. Exactly the built-in joint map
# sim::robot_joint_map(Robot::paper_3dof) (sim/include/osftde/sim/robot_joint_maps.hpp,
# where the torque sizing is explained) and the master settings the firmware
# uses with --realtime (targets/firmware/main.cpp; in lock-step it gives the
# drives' and its own watchdogs about a second instead, for the TCG guest).
# The unit test BusFile.ShippedPaperArmIsTheBuiltInMap checks both.

master:
  node_id: 127                   # the firmware's own node id (heartbeat 0x77F)
  sync_period: 0.001             # [s] control period = SYNC period, 0x60C2 = 1 x 10^-3 s
  bitrate: 1000000               # [bit/s]
  heartbeat_producer: 50         # [ms] the firmware's heartbeat
  heartbeat_timeout: 250         # [ms] the firmware's consumer time for each drive's heartbeat
  drive_heartbeat_producer: 50   # [ms] 0x1017 on every drive
  drive_heartbeat_consumer: 250  # [ms] 0x1016:1 on every drive
  rpdo_timeout: 100              # [ms] 0x1400:5 on every drive (RPDO deadline)
  sdo_timeout: 250               # [ms]
  boot_timeout: 3000             # [ms] NMT reset communication -> every boot-up message
  quick_stop_option: 2           # 0x605A: quick-stop ramp, then switch on disabled
  abort_connection_option: 3     # 0x6007: quick stop on a lost connection
  buses: [vcan0]

defaults:
  eds: ../../../sim/drives/osftde_drive.eds
  sign: 1
  gear_ratio: 100                # motor turns per joint turn
  counts_per_turn: 131072        # 2^17 increments per motor turn, 0x608F:1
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
        - {index: 0x6064, sub_index: 0}   # position actual (the lean TPDO1: no torque actual)
    2:
      enabled: true
      cob_id: auto
      transmission: 1
      mapping:
        - {index: 0x606C, sub_index: 0}   # velocity actual

nodes:
  joint1:
    node_id: 1
    rated_torque: 0.1            # [N m] motor, 0x6076 = 100 mN m; 10 N m at the joint per 1000 per mille
    max_torque: 3000             # [per mille] 0x6072: 30 N m at the joint
  joint2:
    node_id: 2
    rated_torque: 0.05           # 0x6076 = 50 mN m
    max_torque: 2500             # 12.5 N m at the joint
  joint3:
    node_id: 3
    rated_torque: 0.02           # 0x6076 = 20 mN m
    max_torque: 2000             # 4 N m at the joint
