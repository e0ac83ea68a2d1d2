# Values out of range, and the units a ros2_canopen user may bring along.
master:
  sync_period: 1000
  bitrate: 500
  quick_stop_option: 9
  buses: [vcan0]
defaults:
  eds: ../../../sim/drives/osftde_drive.eds
  gear_ratio: 100
  counts_per_turn: 131072
  rated_torque: 0.1
nodes:
  joint1: {node_id: 128, max_torque: 1000}
  joint2: {node_id: 2, max_torque: 40000, sign: 2}
