# A value of the wrong type in each place.
master:
  sync_period: fast
  buses: vcan0
defaults:
  eds: ../../../sim/drives/osftde_drive.eds
  gear_ratio: 100
  rated_torque: 0.1
  max_torque: 1000
nodes:
  joint1:
    node_id: "1"
    counts_per_turn: 1.5
    limits: [1000]
