# Unknown keys at four levels.
options:
  dcf_path: generated
master:
  sync_period: 0.001
  baud_rate: 1000
  buses: [vcan0]
nodes:
  joint1:
    node_id: 1
    eds: ../../../sim/drives/osftde_drive.eds
    gear: 100
    gear_ratio: 100
    counts_per_turn: 131072
    rated_torque: 0.1
    max_torque: 1000
    limits:
      max_curent: 1000
