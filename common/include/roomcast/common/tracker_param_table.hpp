#pragma once
// The one table of tracker parameters. Each row is one key of the room file's `tracker:`
// section, one field of the wire's TrackerParams and (but for the two histogram-layout rows)
// one member of tracking::Tracker::Params; from it come the room file reader, the wire
// conversion (by reflection over the field numbers), validation (Tracker::validate), the
// eval's `--param`, the room file's comments and docs/tracker-parameters.md
// (`roomcast-eval params --markdown`). common/tracker_params.hpp reads the table at run time.
//
//   X(name, type, default, range, unit, proto field, doc)
//
// range is between(lo, hi), zeroOr(lo, hi) (0 = off, else in [lo, hi]), oneOf(a, b) or
// yesNo(). The proto field is the field's number in proto/roomcast.proto's TrackerParams and
// never changes; a new key takes the next free number and a field declared there (double
// for a real number, uint32 for an int, both `optional`, so that an absent field keeps the
// default). tests/unit/tracking/test_tracker_param_table.cpp checks the two against each
// other. Every member of Tracker::Params is here and so reachable from the room file: none is
// internal.
//
// Deliberately pure preprocessor text (no includes, no namespace): tracker.hpp expands it
// into Params's members, room_config.hpp into TrackerSection's.

// The histogram layout: Tracker::Params holds both in its HistogramLayout `layout` (the
// same bin count for the three channels).
#define ROOMCAST_TRACKER_LAYOUT_PARAMS(X)                \
  X(bins_per_channel, int, 8, between(2, 64), "bins", 9, \
    "colour histogram bins per channel (8: 8x8x8)")      \
  X(color_space, std::string, "bgr", oneOf("bgr", "hsv"), "", 14, "colour space of the histograms")

// The members of Tracker::Params, in its order. Beyond the seed paper's parameters
// (how they work: server/tracking/README.md; what they were measured to do:
// docs/notes/tracking.md):
// - appearance_min_rho: the appearance condition rho > mu + k sigma also needs rho above it
//   (a searching filter otherwise finds the best-matching background).
// - tracking_search_fraction: while tracking, a look elsewhere, so that a filter that settled
//   on a look-alike while the target was hidden moves over when the better match comes back.
// - search_proposal_fraction: where the search samples go: this fraction is drawn from a
//   colour proposal (a coarse back-projection of the models' ratio histogram over the frame,
//   smoothed to the head's size, so the samples land on target-coloured blobs), the rest
//   uniformly over the image. A uniform sample lands on a 12x18 px head in a 640x480 frame
//   about once in 300 draws. 0 = uniform only (the paper).
// - surround_weight, surround_scale: a sample's weight uses rho - surround_weight *
//   rho(ring 1 <= r < surround_scale)^2, so an ellipse that has shrunk inside the head, whose
//   ring still looks like the target, loses to the one that fits (squared: the ring of a
//   well-fitted head, rho ~0.3, costs little, so a look-alike against a plain wall does not
//   outscore it). The appearance condition and reported rho are plain. After initAround()
//   the ring's rho at the given ellipse is the baseline: only rho^2 above its square costs (a
//   real target's ring holds target colours of its own: long hair below a face, the corners
//   of a walking body, and penalising them grew the ellipse onto the background).
// - background_weighting, background_scale: background-weighted histograms for the sample
//   weights (CBWH, Ning et al. 2012): v_u = min(1, o*/o_u) from the histogram o of the
//   target's surround, applied to the model and to every candidate, so colours common around
//   the target (a white shirt below a face, a wall) count less. The surround is the ring
//   1 <= r < background_scale of the initAround() ellipse(s), else the whole first frame.
//   0 = off, 1 = the paper's weights (blended in between). Reported rho, the appearance
//   condition and view selection use the plain histograms.
// - surround_background_weight: a sample's weight also loses w * max(0, rho(ring, model) -
//   rho(ring, background)), with background_weighting's background histogram: a ring that
//   looks more like the target than like the background means the ellipse sits inside the
//   target (shrunk onto the torso or the face); unlike surround_weight this still works where
//   the background resembles the target (a dark pedestrian on shaded ground).
// - template_*: a grey-level template of the target's box, 12x12 cells over 2 hx x 2 hy,
//   compared by zero-mean normalized correlation; a view's score gains template_weight *
//   (ncc - 1) on top of its colour score. One template per model (view), taken the first time
//   that model is best (from the initAround() ellipse, else from E[S] while tracking), adapted
//   as t <- (1 - alpha) t + alpha p(E[S]) while it is best, tracking and ncc(E[S]) >
//   template_adapt_min_ncc; used only while tracking. Off by default (0).
//   template_use_enrolled: a model that carries
//   an enrolled grey template (TargetModel::grey_template, written by makeTargetModel(), so by
//   roomcast-enroll and the eval) starts with it; false ignores them.
// - correlation_*: the layout cue (correlation_filter.hpp), a correlation filter on gradient
//   orientations, grey and Lab a/b over a window 2.5 times the target's box, learned online at
//   correlation_learning_rate (0 = off). It is off while the template cue is on.
//   It locks at once on a single initAround() ellipse that meets the appearance condition,
//   else where the colour filter has tracked the target for correlation_lock_frames frames in
//   a row with rho within correlation_rho_margin of the rho at the first lock, within reach of
//   where the lock last held it (its box's diagonal plus correlation_reach_rate box widths per
//   frame since), in the shape the lock last had. While locked, E[S] is its box,
//   correlation_sample_fraction of the samples are drawn there and the status is tracking; it
//   tries three scales on every correlation_scale_every-th frame, learns on every
//   correlation_learn_every-th frame while its peak-to-sidelobe ratio is >=
//   correlation_learn_psr, and lets go below correlation_min_psr or when its box looks less
//   like every model than the mean background ellipse. A cluster elsewhere with rho that near
//   the first lock's and correlation_takeover_margin more of the weight, for
//   correlation_lock_frames frames, takes the lock; one that looks more like the target than
//   the first lock did (by correlation_rho_margin) releases it at once, and so does an
//   editor's hint that misses the locked box by more than 3 sigma. In its first
//   correlation_resize_frames frames, a lock that did not start on an initAround() ellipse
//   starts again where the colour filter is, at its size, when that size has differed from the
//   box's by more than correlation_resize_ratio for correlation_lock_frames frames in a row
//   (and that mean lies within half the box's larger side of its centre): a relock on a head
//   coming out from behind an occluder starts on its visible part.
// - scale_range: half axes stay within [1/k, k] times the models' enrolled axes, so the
//   ellipse can neither shrink onto a small patch of the right colour nor swallow the body.
#define ROOMCAST_TRACKER_MEMBER_PARAMS(X)                                                          \
  X(num_particles, int, 200, between(10, 100000), "samples", 1,                                    \
    "samples N of the particle filter")                                                            \
  X(weight_sigma, double, 0.1, between(1e-3, 10), "", 2,                                           \
    "sigma in the weight pi ~ exp(-(1 - rho) / (2 sigma^2))")                                      \
  X(noise_position_px, double, 4.0, between(0, 1000), "px/frame", 3, "std of the position noise")  \
  X(noise_velocity_px, double, 1.5, between(0, 1000), "px/frame", 4, "std of the velocity noise")  \
  X(noise_axes_px, double, 0.8, between(0, 1000), "px/frame", 5, "std of the half-axis noise")     \
  X(noise_scale_rate, double, 0.01, between(0, 1), "1/frame", 6, "std of the scale-rate noise")    \
  X(kickoff_fraction, double, 0.1, between(1e-3, 1), "", 7,                                        \
    "b: found when b*N samples meet the appearance condition")                                     \
  X(appearance_k_sigma, double, 2.0, between(0, 20), "", 8, "k in rho > mu + k sigma")             \
  X(appearance_min_rho, double, 0.5, between(0, 1), "", 15, "... and rho above this")              \
  X(adapt_alpha, double, 0.0, between(0, 1), "", 10,                                               \
    "model adaptation q <- (1 - a) q + a p(E[S]) (0 = off)")                                       \
  X(adapt_min_rho, double, 0.8, between(0, 1), "", 11, "adapt only while rho(E[S]) is above this") \
  X(adapt_front, bool, false, yesNo(), "", 12, "adapt the front model too (else fixed for views)") \
  X(similarity_smoothing, double, 0.7, between(0, 0.999), "", 13,                                  \
    "rho~ <- s rho~ + (1 - s) rho, per model")                                                     \
  X(search_fraction, double, 0.1, between(0, 1), "", 16,                                           \
    "searching/lost: samples redrawn over the image per frame")                                    \
  X(tracking_search_fraction, double, 0.2, between(0, 1), "", 19,                                  \
    "... and while tracking (finds the target next to a look-alike)")                              \
  X(search_proposal_fraction, double, 0.8, between(0, 1), "", 24,                                  \
    "search samples drawn from the colour proposal (0 = uniform)")                                 \
  X(proposal_step_px, int, 4, between(1, 64), "px", 25, "cell of the colour proposal map")         \
  X(surround_weight, double, 0.5, between(0, 1), "", 17,                                           \
    "weight from rho - w rho(ring)^2: keeps the size (0 = off)")                                   \
  X(surround_scale, double, 1.5, between(1, 4), "half axes", 20, "outer radius of that ring")      \
  X(background_weighting, double, 0.0, between(0, 1), "", 22,                                      \
    "CBWH background-weighted histograms (0 = off)")                                               \
  X(background_scale, double, 2.0, between(1.05, 4), "half axes", 23,                              \
    "outer radius of the target's background ring")                                                \
  X(surround_background_weight, double, 0.5, between(0, 1), "", 21,                                \
    "penalty for a ring more like the target than the background")                                 \
  X(template_weight, double, 0.0, between(0, 10), "", 26, "grey NCC template cue (0 = off)")       \
  X(template_adapt_alpha, double, 0.02, between(0, 1), "", 27, "template adaptation rate")         \
  X(template_adapt_min_ncc, double, 0.3, between(-1, 1), "", 28,                                   \
    "... only while ncc(E[S]) is above this")                                                      \
  X(template_use_enrolled, bool, true, yesNo(), "", 39,                                            \
    "start from the models' enrolled templates")                                                   \
  X(correlation_learning_rate, double, 0.02, between(0, 0.5), "", 29,                              \
    "correlation-filter layout cue (0 = off)")                                                     \
  X(correlation_lock_frames, int, 3, between(1, 1000), "frames", 40,                               \
    "frames of colour tracking before the cue locks")                                              \
  X(correlation_sample_fraction, double, 0.25, between(0, 1), "", 41,                              \
    "samples drawn at the locked box")                                                             \
  X(correlation_min_psr, double, 5.0, between(0, 1000), "", 42,                                    \
    "the lock lets go below this peak-to-sidelobe ratio")                                          \
  X(correlation_learn_psr, double, 8.0, between(0, 1000), "", 43,                                  \
    "the cue learns only at or above this ratio")                                                  \
  X(correlation_rho_margin, double, 0.05, between(0, 1), "", 44,                                   \
    "rho within this of the first lock's (to lock, take over)")                                    \
  X(correlation_takeover_margin, double, 0.2, between(0, 1), "", 45,                               \
    "extra weight a cluster elsewhere needs to take the lock (0 = never)")                         \
  X(correlation_reach_rate, double, 0.05, between(0, 100), "box widths/frame", 46,                 \
    "relock reach per frame since the lock held (0 = any)")                                        \
  X(correlation_scale_every, int, 3, between(1, 1000), "frames", 47,                               \
    "three scales on every k-th frame, else one")                                                  \
  X(correlation_learn_every, int, 2, between(1, 1000), "frames", 48, "learn on every k-th frame")  \
  X(correlation_resize_frames, int, 30, between(0, 100000), "frames", 49,                          \
    "a young lock may take the colour size this long (0 = off)")                                   \
  X(correlation_resize_ratio, double, 1.2, between(1, 4), "", 50,                                  \
    "... when the two sizes differ by more than this factor")                                      \
  X(velocity_damping, double, 0.9, between(0, 1), "", 30, "v <- damping v + noise")                \
  X(background_frames, int, 1, between(1, 1000), "frames", 31,                                     \
    "frames that measure mu, sigma at start-up")                                                   \
  X(max_pixels_per_ellipse, int, 400, between(0, 1000000), "px", 32,                               \
    "larger ellipses are subsampled (0 = every pixel)")                                            \
  X(min_axis_px, double, 3.0, between(0.5, 1000), "px", 33, "smallest half axis")                  \
  X(max_axis_fraction, double, 0.5, between(0.01, 1), "", 34,                                      \
    "largest half axis, as a fraction of the image's smaller side")                                \
  X(max_aspect, double, 2.5, between(1, 100), "", 35, "hy/hx and hx/hy at most this")              \
  X(scale_range, double, 2.0, zeroOr(1, 100), "", 18,                                              \
    "half axes within [1/k, k] x the enrolled ones (0 = off)")                                     \
  X(min_visible_fraction, double, 0.35, between(0, 1), "", 36,                                     \
    "less kernel mass inside the image: rho = 0")                                                  \
  X(max_hypotheses, int, 5, between(0, 1000), "clusters", 37, "hypotheses found per frame")        \
  X(motion_evidence_width_px, int, 160, zeroOr(16, 4096), "px", 60,                                \
    "motion evidence: background model's image width (0 = cue off)")                               \
  X(evidence_learn_s, double, 30.0, between(0.1, 1e6), "s", 61,                                    \
    "time constant of the background model's learning")                                            \
  X(evidence_warmup_s, double, 0.5, between(0, 3600), "s", 62,                                     \
    "a new background model is not used before this")                                              \
  X(evidence_timeout_s, double, 1.0, between(0, 3600), "s", 63,                                    \
    "a lock without evidence this long reports searching (0 = off)")                               \
  X(evidence_min_fraction, double, 0.1, between(0, 1), "", 64,                                     \
    "foreground fraction of the box that is evidence")                                             \
  X(evidence_full_fraction, double, 0.3, between(1e-3, 1), "", 65,                                 \
    "... and that counts fully in the weights")                                                    \
  X(evidence_weight_floor, double, 0.1, between(0, 1), "", 66,                                     \
    "weight factor of a sample without evidence (1 = weights ignore it)")                          \
  X(evidence_global_fraction, double, 0.5, between(0, 1), "", 67,                                  \
    "more of the image foreground: the camera moved, cue unavailable")                             \
  X(evidence_camera_shift_px, double, 2.0, between(0, 10000), "px", 68,                            \
    "... or the image shifted more than this (0 = not checked)")                                   \
  X(evidence_body_heights, double, 2.0, between(0, 20), "head heights", 69,                        \
    "the body box below the head that evidence also counts")                                       \
  X(search_speed_widths, double, 0.0, between(0, 5), "box widths/frame", 80,                       \
    "std of a search sample's velocity (0: noise_velocity_px)")                                    \
  X(exit_visible_fraction, double, 0.5, between(0, 1), "", 81,                                     \
    "a lock with less of its box in the image lets go: the target left (0 = off)")                 \
  X(evidence_timed_out_floor, double, 0.01, between(0, 1), "", 82,                                 \
    "evidence_weight_floor while E[S] has no evidence past the timeout")                           \
  X(detector_rate_hz, double, 2.0, zeroOr(0.05, 30), "Hz", 90,                                     \
    "person detector (HOG): runs per second in the worker (0 = off)")                              \
  X(detector_hold_s, double, 1.0, between(0, 60), "s", 91,                                         \
    "a detection is person evidence this long after its frame")                                    \
  X(detector_min_score, double, 0.3, between(-10, 10), "", 92, "SVM margin a detection needs")     \
  X(detector_width_px, int, 320, zeroOr(64, 4096), "px", 93,                                       \
    "the whole frame is also searched at this width (0 = only around the heads)")                  \
  X(seed, std::uint64_t, 0x5eed, between(0, 4294967295), "", 38,                                   \
    "random seed (the same seed and frames, the same track)")

// Every row: the layout first, then the members.
#define ROOMCAST_TRACKER_PARAMS(X) \
  ROOMCAST_TRACKER_LAYOUT_PARAMS(X) ROOMCAST_TRACKER_MEMBER_PARAMS(X)
