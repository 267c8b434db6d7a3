# roomcast example room: a small classroom seen by three cameras. The embedded demo
# (deploy/run-demo.sh) and the tests use this file with the synthetic classroom.
# Units are in the key names (_m metres, _s seconds, _px pixels, _deg degrees).
# Relative paths are relative to this file's folder.
name: classroom

editor:
  listen: 127.0.0.1:7700        # workers and handhelds connect here (0.0.0.0 for a real room)
  http: 127.0.0.1:8080          # dashboard, /stream.mjpg, /api/state, /metrics
  max_message_bytes: 8388608    # longer frames close that connection
  max_image_pixels: 16777216    # a worker's JPEG declaring more (or more than its camera) is refused
  handshake_timeout_s: 5         # accept to hello (TLS and authentication included)
  max_unauthenticated_connections: 64  # waiting to authenticate; more are closed at once,
  max_unauthenticated_per_address: 8   # ... and from one address (counted in /metrics)
  idle_timeout_s: 10
  max_messages_per_s: 1000      # per connection (one second of burst); a flood closes that
  max_bytes_per_s: 67108864     # connection only, counted in /metrics (0 = no limit)
  # secret_file: room.key       # HMAC key every worker must prove (recommended)
  #                             # (16+ bytes, mode 0600 or 0640; required when listen is not loopback)
  # devices_file: /var/lib/roomcast/paired-handhelds  # paired handhelds (default: $STATE_DIRECTORY or ./)
  pairing_code_s: 300           # a pairing window (roomcast-editor --pair-window) stays open this long
  pairing_max_failures: 5       # wrong codes per window (at most 20), then it closes
  pairing_lockout_s: 5          # a source's lockout after a wrong code, doubled with each one
  # http_token_file: http.token # then every client, loopback too, needs it (?token=, Bearer or
  #                             # the dashboard's cookie); required when http is not loopback
  # http_hosts: [lecture-pc.local]  # names browsers use for http besides its address (others: 421)
  metrics_public: false         # true: /metrics without the token (for a scraper)
  # public_url: https://lecture-pc.local:8080  # where phones reach editor.http: the dashboard's
  #                             # pairing QR code opens <public_url>/handheld#code=CODE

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
  # Every key, its meaning and range (roomcast-eval params --yaml writes this section;
  # docs/tracker-parameters.md explains each key).
  bins_per_channel: 8                # colour histogram bins per channel (8: 8x8x8); [2, 64] bins
  color_space: bgr                   # colour space of the histograms; bgr, hsv
  num_particles: 200                 # samples N of the particle filter; [10, 100000] samples
  weight_sigma: 0.1                  # sigma in the weight pi ~ exp(-(1 - rho) / (2 sigma^2)); [0.001, 10]
  noise_position_px: 4               # std of the position noise; [0, 1000] px/frame
  noise_velocity_px: 1.5             # std of the velocity noise; [0, 1000] px/frame
  noise_axes_px: 0.8                 # std of the half-axis noise; [0, 1000] px/frame
  noise_scale_rate: 0.01             # std of the scale-rate noise; [0, 1] 1/frame
  kickoff_fraction: 0.1              # b: found when b*N samples meet the appearance condition; [0.001, 1]
  appearance_k_sigma: 2              # k in rho > mu + k sigma; [0, 20]
  appearance_min_rho: 0.5            # ... and rho above this; [0, 1]
  adapt_alpha: 0                     # model adaptation q <- (1 - a) q + a p(E[S]) (0 = off); [0, 1]
  adapt_min_rho: 0.8                 # adapt only while rho(E[S]) is above this; [0, 1]
  adapt_front: false                 # adapt the front model too (else fixed for views)
  similarity_smoothing: 0.7          # rho~ <- s rho~ + (1 - s) rho, per model; [0, 0.999]
  search_fraction: 0.1               # searching/lost: samples redrawn over the image per frame; [0, 1]
  tracking_search_fraction: 0.2      # ... and while tracking (finds the target next to a look-alike); [0, 1]
  search_proposal_fraction: 0.8      # search samples drawn from the colour proposal (0 = uniform); [0, 1]
  proposal_step_px: 4                # cell of the colour proposal map; [1, 64] px
  surround_weight: 0.5               # weight from rho - w rho(ring)^2: keeps the size (0 = off); [0, 1]
  surround_scale: 1.5                # outer radius of that ring; [1, 4] half axes
  background_weighting: 0            # CBWH background-weighted histograms (0 = off); [0, 1]
  background_scale: 2                # outer radius of the target's background ring; [1.05, 4] half axes
  surround_background_weight: 0.5    # penalty for a ring more like the target than the background; [0, 1]
  template_weight: 0                 # grey NCC template cue (0 = off); [0, 10]
  template_adapt_alpha: 0.02         # template adaptation rate; [0, 1]
  template_adapt_min_ncc: 0.3        # ... only while ncc(E[S]) is above this; [-1, 1]
  template_use_enrolled: true        # start from the models' enrolled templates
  correlation_learning_rate: 0.02    # correlation-filter layout cue (0 = off); [0, 0.5]
  correlation_lock_frames: 3         # frames of colour tracking before the cue locks; [1, 1000] frames
  correlation_sample_fraction: 0.25  # samples drawn at the locked box; [0, 1]
  correlation_min_psr: 5             # the lock lets go below this peak-to-sidelobe ratio; [0, 1000]
  correlation_learn_psr: 8           # the cue learns only at or above this ratio; [0, 1000]
  correlation_rho_margin: 0.05       # rho within this of the first lock's (to lock, take over); [0, 1]
  correlation_takeover_margin: 0.2   # extra weight a cluster elsewhere needs to take the lock (0 = never); [0, 1]
  correlation_reach_rate: 0.05       # relock reach per frame since the lock held (0 = any); [0, 100] box widths/frame
  correlation_scale_every: 3         # three scales on every k-th frame, else one; [1, 1000] frames
  correlation_learn_every: 2         # learn on every k-th frame; [1, 1000] frames
  correlation_resize_frames: 30      # a young lock may take the colour size this long (0 = off); [0, 100000] frames
  correlation_resize_ratio: 1.2      # ... when the two sizes differ by more than this factor; [1, 4]
  velocity_damping: 0.9              # v <- damping v + noise; [0, 1]
  background_frames: 1               # frames that measure mu, sigma at start-up; [1, 1000] frames
  max_pixels_per_ellipse: 400        # larger ellipses are subsampled (0 = every pixel); [0, 1000000] px
  min_axis_px: 3                     # smallest half axis; [0.5, 1000] px
  max_axis_fraction: 0.5             # largest half axis, as a fraction of the image's smaller side; [0.01, 1]
  max_aspect: 2.5                    # hy/hx and hx/hy at most this; [1, 100]
  scale_range: 2                     # half axes within [1/k, k] x the enrolled ones (0 = off); 0 or [1, 100]
  min_visible_fraction: 0.35         # less kernel mass inside the image: rho = 0; [0, 1]
  max_hypotheses: 5                  # hypotheses found per frame; [0, 1000] clusters
  motion_evidence_width_px: 160      # motion evidence: background model's image width (0 = cue off); 0 or [16, 4096] px
  evidence_learn_s: 30               # time constant of the background model's learning; [0.1, 1e+06] s
  evidence_warmup_s: 0.5             # a new background model is not used before this; [0, 3600] s
  evidence_timeout_s: 1              # a lock without evidence this long reports searching (0 = off); [0, 3600] s
  evidence_min_fraction: 0.1         # foreground fraction of the box that is evidence; [0, 1]
  evidence_full_fraction: 0.3        # ... and that counts fully in the weights; [0.001, 1]
  evidence_weight_floor: 0.1         # weight factor of a sample without evidence (1 = weights ignore it); [0, 1]
  evidence_global_fraction: 0.5      # more of the image foreground: the camera moved, cue unavailable; [0, 1]
  evidence_camera_shift_px: 2        # ... or the image shifted more than this (0 = not checked); [0, 10000] px
  evidence_body_heights: 2           # the body box below the head that evidence also counts; [0, 20] head heights
  search_speed_widths: 0             # std of a search sample's velocity (0: noise_velocity_px); [0, 5] box widths/frame
  exit_visible_fraction: 0.5         # a lock with less of its box in the image lets go: the target left (0 = off); [0, 1]
  evidence_timed_out_floor: 0.01     # evidence_weight_floor while E[S] has no evidence past the timeout; [0, 1]
  detector_rate_hz: 2                # person detector (HOG): runs per second in the worker (0 = off); 0 or [0.05, 30] Hz
  detector_hold_s: 1                 # a detection is person evidence this long after its frame; [0, 60] s
  detector_min_score: 0.3            # SVM margin a detection needs; [-10, 10]
  detector_width_px: 320             # the whole frame is also searched at this width (0 = only around the heads); 0 or [64, 4096] px
  seed: 24301                        # random seed (the same seed and frames, the same track); [0, 4294967295]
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
  # The consensus: a 3-D head from the cameras whose trackers agree (calibrations' world frame:
  # z up, floor at z = 0). A tracking camera elsewhere is `unconfirmed` (dashboard, /api/state),
  # hinted at the head and kept off air while a confirmed camera tracks.
  head_height_m: [0.8, 2.2]     # head centre height range, seated to tall standing
  head_radius_m: [0.05, 0.2]    # head size a tracker's box may imply at its depth
  calibration_error_px: 10      # reprojection error the calibration may have (real rooms: 10-40)
  # floor_area_m: [0, 0, 8, 6]  # x_min, y_min, x_max, y_max of the floor (m); unset: the
                                # synthetic scene's room, or anywhere with calibration files

learning:                       # each camera learns its own models where the consensus places the head
  enabled: true                 # (server/editor README, "Learnt models"); saved beside tracker.models
  min_frames: 30                # samples of a view (front/side/back) before its model is used; [1, 100000]
  min_span_s: 3                 # ... taken over at least this long; [0, 3600] s
  sample_hz: 5                  # samples asked per camera and second, at most; [0.01, 100]
  min_evidence: 0.2             # motion evidence a sample's head and body boxes need; [0, 1]
  occluder_head_widths: 3       # another head this close in the image (centres): no sample; [0, 100]
  walking_speed_m_s: 0.3        # faster: the person faces where he walks (else as a camera sees him)

output:
  programme_fps: 30
  jpeg_quality: 80
  thumbnail_width_px: 320
  thumbnail_fps: 4
  reframe: false                # digital pan/zoom around the head
  reframe_zoom: 2.0
  reframe_smoothing_s: 0.5
  max_viewers: 64
  # The programme in H.264 (libx264: zero latency, no B-frames), encoded once and only when
  # something takes it: `publish` below. server/editor/output/README.md.
  h264:
    bitrate_kbps: 1000          # 640x480x30: ~1/11 of the MJPEG programme's bytes
    keyint_s: 1.0               # a key frame every second (0.2-10)
    preset: superfast           # ultrafast, superfast, veryfast, faster, fast, medium
    profile: main               # main, or baseline (constrained baseline, for old decoders)
    width_px: 0                 # 0 and 0: the programme's own size; else both, even
    height_px: 0
  # Streaming servers that fan the programme out (MediaMTX, nginx-rtmp, SRS; deploy/README.md):
  # rtmp://HOST/APP/KEY, rtsp://[USER:PASS@]HOST:8554/PATH, srt://HOST:8890?streamid=...
  # Stream keys and passwords are redacted in the log, /api/state and /metrics.
  publish: []
  publish_retry_max_s: 30       # reconnect after 1 s, doubling up to this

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
  max_clicks_per_s: 10          # button presses beyond this rate are refused (counted)
  max_wheel_steps_per_s: 30     # wheel steps beyond this rate are dropped (counted)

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
