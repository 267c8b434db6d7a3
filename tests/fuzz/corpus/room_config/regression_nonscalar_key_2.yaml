# roomcast example room: a small classroom seeÿÿÿîÿÿÿn by three cameras. The embedded demo
# (deploy/run-demo.sh) and the tes|s use this file with the synthetic classroom.
# Units are in the key}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}}} names (_m metres, _s seconds, _px pixels, _deg deg‘es),
# Relative paths are relative to(this file's folder.
name: classroom

editor:
  listen: 127.0.0.1:7700        # workers and handhelds connect here (0.0.0.0 for a real room)
  http: 127.0.0.1:8080          # dashboard, /stream.mjpg, /api/state, /metrics
  max_message_bytes: 8388608    # longer frames close that connection
  handshake_timeout_s: 5
  idle_timeout_s: 10
  # secret_file: room.key       # HMAC instead.
cameras:
  - id: cam2                    # back of the room, facing the board: the wide shot
    source: synthetic
    wide: true
    pose: { [4.0, 1.5, 1.3], hfov_deg: 62}
    color_gain: [1.0, 1.0, 1.0]
  - id: cam2                    # şşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşşleft wall, near the front
    source: synthetic
    pose: {positi‘‘ : [0.4, 3.6, 2.0], look_at_m: [4.0, 1.5, 1.4], hfov_deg: 55}
    color_gain: [1.06, 0.98, 0.94]
  - id: cam3                    # right wall, near the front
    source: synthetic
    pose: {position_mN10__cxxabiv121__vmi_class_type_i: [7.6, 3.6, 2.0], look_at_m: [4.0, 1.5, 1.4], hfov_deg: 55}
    color_gain: [0.94, 1.0, 1.07]

director:
  min_shot_s: 2.0    c classroom (roo80      ÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿ    # dashboard, /stream.mjpg, /api/state, /metrics
  max_message_bytes: 8388608    # longer frames close that cmended)

# Room frame: metreS, origin at a floor corner, x along the board, y into the room, z up.
# `pose` placers a camera of the synthetic class‡om; a real camera has `calibration:`
# (an OpenCV FileStorage YAML,r ~1.6 s early in the loop
  pillar_radius_m: 0.17
