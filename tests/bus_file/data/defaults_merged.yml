# A valid bus whose nodes take most of their keys from `defaults:`
# (BusFile.DefaultsAreMergedIntoEveryNode).
master:
  sync_period: 0.001
  buses: [can0, can1]
defaults:
  eds: ../../../sim/drives/osftde_drive.eds
  gear_ratio: 50
  counts_per_turn: 4096
  rated_torque: 0.5
  max_torque: 2000
  limits:
    max_current: 1500
    torque_slope: 10000
  option_codes:
    halt: 2
  sdo:
    - {index: 0x2001, sub_index: 0, value: 7, type: u8}
nodes:
  shoulder:
    node_id: 1
    bus: can0
  elbow:
    node_id: 1          # the same id on another bus: allowed
    bus: can1
    sign: -1
    gear_ratio: 120
    limits:
      max_current: 1200
      position_min: -100000
      position_max: 100000
    sdo:
      - {index: 0x2002, sub_index: 1, value: -3, type: INTEGER8}
