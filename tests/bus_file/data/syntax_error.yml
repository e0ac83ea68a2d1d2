# Not YAML: a flow sequence that is never closed.
master:
  sync_period: 0.001
  buses: [vcan0, vcan1
nodes:
  joint1: {node_id: 1}
