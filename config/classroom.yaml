# roomcast example room: a small classroom seen by three cameras. The embedded demo
# (deploy/run-demo.sh) and the tests use this file with the synthetic classroom.
# Units are in the key names (_m metres, _s seconds, _px pixels, _deg degrees).
# Relative paths are relative to this file's folder.
name: classroom

editor:
  listen: 127.0.0.1:7700        # workers and handhelds connect here (0.0.0.0 for a real room)
  http: 127.0.0.1:8080          # dashboard, /stream.mjpg, /api/state, /metrics
  max_message_bytes: 8388608    # longer frames close that connection
  handshake_timeout_s: 5
  idle_timeout_s: 10
  max_messages_per_s: 1000      # per connection (one second of burst); a flood closes that
  max_bytes_per_s: 67108864     # connection only, counted in /metrics (0 = no limit)
  # secret_file: room.key       # HMAC key every worker must prove (recommended)
  #                             # (16+ bytes, mode 0600 or 0640; required when listen is not loopback)
  # devices_file: /var/lib/roomcast/paired-handhelds  # paired handhelds (default: $STATE_DIRECTORY or ./)
  pairing_code_s: 300           # a handheld pairing code is valid this long
  pairing_max_failures: 5       # wrong codes before pairing pauses ...
  pairing_lockout_s: 60         # ... for this long
  # http_token_file: http.token # required when http is not loopback (?token= or Bearer)
  metrics_public: false         # true: /metrics without the token (for a scraper)

# Room frame: metres, origin at a floor corner, x along the board, y into the room, z up.
# `pose` places a camera of the synthetic classroom; a real camera has `calibration:`
# (an OpenCV FileStorage YAML, e.g. written by roomcast-calibrate) instead.
cameras:
  - id: cam1                    # back of the room, facing the board: the wide shot
    source: synthetic
    wide: true
    pose: {position_m: [4.0, 5.8, 2.2], look_at_m: [4.0, 1.5, 1.3], hfov_deg: 62}
    color_gain: [1.0, 1.0, 1.0]
  - id: cam2                    # left wall, near the front
    source: synthetic
    pose: {position_m: [0.4, 3.6, 2.0], look_at_m: [4.0, 1.5, 1.4], hfov_deg: 55}
    color_gain: [1.06, 0.98, 0.94]
  - id: cam3                    # right wall, near the front
    source: synthetic
    pose: {position_m: [7.6, 3.6, 2.0], look_at_m: [4.0, 1.5, 1.4], hfov_deg: 55}
    color_gain: [0.94, 1.0, 1.07]

director:
  min_shot_s: 2.0               # no shot shorter than this
  switch_margin: 0.03           # a challenger must beat the on-air rho by this on average ...
  switch_hold_s: 0.4            # ... over this long, ahead of it throughout
  wide_camera: cam1             # on air when nobody tracks
  lost_grace_s: 0.5
  degraded_hold_s: 10           # a camera degraded (late, lossy, slow) this recently gives way
                                # to one that is not, while that one tracks
  face_angle_weight: 0.0        # with a head pose (headpose.enabled): score rho + w cos(face-camera
                                # angle); 0 = rho only (measured: no gain on the synthetic classroom)

headpose:                       # 3-D head pose from head crops of the two best tracking cameras
  enabled: false # headpose: the workers send crops, the editor's own thread fits the face
  crop_fps: 15                  # head crops per second per camera (0 = every tracked frame)
  crop_scale: 2.0               # crop side = this x the head ellipse's full axis
  max_age_s: 0.5                # an older pose is not current (nor used by the director)
  max_speed_m_s: 3.0            # a pose that jumped faster is rejected (counted)
  reacquire_after_s: 0          # lost this long: the facial model is acquired anew (0 = at once)
  colour_centre_in_head_m: [0.0, 0.011, -0.013]  # the colour trackers' centre from the head's
                                # (right, forward, up, m): in front of and below it

tracker:
  num_particles: 200
  weight_sigma: 0.1             # pi ~ exp(-(1 - rho) / (2 sigma^2))
  noise_position_px: 4.0
  noise_velocity_px: 1.5
  noise_axes_px: 0.8
  noise_scale_rate: 0.01
  kickoff_fraction: 0.1         # b: found when b*N samples meet rho > mu + k sigma
  appearance_k_sigma: 2.0
  bins_per_channel: 8           # 8x8x8 colour histogram
  adapt_alpha: 0.0              # model adaptation (0 = off)
  adapt_min_rho: 0.8
  adapt_front: false            # the front model stays fixed for view selection
  similarity_smoothing: 0.7
  color_space: bgr
  appearance_min_rho: 0.5       # ... and rho > this (a searching filter finds the best background)
  search_fraction: 0.1          # searching/lost: samples redrawn over the image each frame
  surround_weight: 0.5          # weight from rho - w * rho(ring around the ellipse): keeps the size
  tracking_search_fraction: 0.2   # ... and while tracking: finds the target again next to a look-alike
  scale_range: 2.0              # half axes stay within [1/k, k] x the enrolled ones (0 = off)
  # models: person.yml          # target models (roomcast-enroll); the demo enrols from ground truth

epipolar:
  enabled: true
  hint_rate_hz: 10
  line_sigma_px: 6
  hint_fraction: 0.3
  pair_window_ms: 34
  disagreement_sigmas: 5        # a camera tracking this many line sigmas (and 2 head radii) off where
                                # the other, agreeing cameras put the head (a look-alike) is hinted too
  disagreement_fraction: 0.7    # ... moving this fraction of its samples there (0 sigmas = off)

output:
  programme_fps: 30
  jpeg_quality: 80
  thumbnail_width_px: 320
  thumbnail_fps: 4
  reframe: false                # digital pan/zoom around the head
  reframe_zoom: 2.0
  reframe_smoothing_s: 0.5
  max_viewers: 64

recording:
  enabled: false
  dir: ../recordings
  segment_s: 60

mouse:
  gain: 4.0
  accel_exponent: 1.3
  max_speed_px_s: 4000
  max_accel_px_s2: 40000
  watchdog_ms: 500              # a silent handheld stops the pointer and releases buttons
  injector: auto                # auto: uinput, else XTest
  invert_x: true
  invert_y: true
  accel_ref_speed_px_s: 100     # handheld speed (camera px/s) at which the speed gain is `gain`
  reject_vector_px: 500         # longer vectors (camera px) are rejected as absurd
  reject_wheel_steps: 50
  min_confidence: 0.0           # vectors below this confidence move nothing

scene:                          # the synthetic classroom (roomcast-scene, the demo, the tests)
  width_px: 640
  height_px: 480
  fps: 30
  duration_s: 20                # one loop of the lecturer's path; later frames repeat it
  noise_sigma: 3                # Gaussian sensor noise, 8-bit levels
  distractor: true              # a second, similar-looking person by the board
  occluder: true                # a pillar, floor to ceiling
  room_size_m: [8, 6, 3]
  pillar_xy_m: [1.85, 2.3]      # hides the head from cam2 for ~1.6 s early in the loop
  pillar_radius_m: 0.17
