name: r
cameras:
  - id: a
    pose: {position_m: [0, 0, 2], look_at_m: [1, 1, 1], hfov_deg: 60}
