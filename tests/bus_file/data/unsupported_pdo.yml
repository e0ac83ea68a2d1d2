# PDO mappings this master does not implement.
master:
  sync_period: 0.001
  buses: [vcan0]
defaults:
  eds: ../../../sim/drives/osftde_drive.eds
  gear_ratio: 100
  counts_per_turn: 131072
  rated_torque: 0.1
  max_torque: 1000
nodes:
  joint1:
    node_id: 1
    tpdo:
      1:
        mapping:
          - {index: 0x6041, sub_index: 0}
          - {index: 0x606C, sub_index: 0}
      3:
        enabled: true
    rpdo:
      1:
        transmission: 255
        cob_id: 0x300
