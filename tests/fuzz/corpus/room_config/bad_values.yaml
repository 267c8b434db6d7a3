name: r
editor:
  listen: nowhere
  max_message_bytes: -1
director: {min_shot_s: two}
cameras: [{id: "a b"}]
