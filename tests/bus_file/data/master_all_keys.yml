# Every master key at a value other than its default
# (BusFile.EveryMasterKeyReachesTheMasterConfig).
master:
  node_id: 100
  sync_period: 0.0025
  bitrate: 500000
  heartbeat_producer: 20
  heartbeat_timeout: 300
  drive_heartbeat_producer: 100
  drive_heartbeat_consumer: 150
  rpdo_timeout: 40
  sdo_timeout: 500
  boot_timeout: 10000
  quick_stop_option: 6
  abort_connection_option: 1
  buses: [can0]
nodes:
  joint1:
    node_id: 1
    eds: ../../../sim/drives/osftde_drive.eds
    gear_ratio: 160
    counts_per_turn: 1048576
    rated_torque: 1.27
    max_torque: 2500
    sign: -1
    tpdo:
      1:
        mapping:
          - {index: 0x6041, sub_index: 0}
          - {index: 0x6064, sub_index: 0}
          - {index: 0x6077, sub_index: 0}
    limits:
      max_current: 2000
      max_motor_speed: 6000
      quick_stop_deceleration: 50000
      torque_slope: 20000
      position_min: -2000000
      position_max: 2000000
    option_codes:
      shutdown: 1
      disable_operation: 0
      halt: 3
      fault_reaction: 4
