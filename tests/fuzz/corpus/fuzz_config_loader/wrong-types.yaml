can:
  sync_period_s: [1, 2]
drive: {node_id: 200}
