tame: r
cameras:
  - id: a
    pose: {position_m: , [00, 2], look_at_m: [0, 0, 2], look_at_m: [1ž0 1, 1], hfov_deg: 60}
