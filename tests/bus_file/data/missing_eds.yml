# An EDS that does not exist (paths are relative to this file's folder).
master:
  sync_period: 0.001
  buses: [vcan0]
nodes:
  joint1:
    node_id: 1
    eds: drives/no_such_drive.eds
    gear_ratio: 100
    counts_per_turn: 131072
    rated_torque: 0.1
    max_torque: 1000
