# Small injected bugs for `make mutants` (tests/mutants/run.py): each one must make the listed
# tests fail. `original` must occur exactly once in `file`; keep it short and on stable code,
# so that a change elsewhere in the file does not make the mutant stale.
#
# The first eleven are the bugs issue 18 found the suite blind to.

- id: world-unknown-sender-kept
  why: a /swarm/tx message from an unknown sender is no longer dropped and counted
  file: swarm_nav/world/lockstep.py
  original: "            self.drops.add(UNKNOWN_SENDER)\n"
  mutated: "            pass\n"
  tests: [tests/system/test_world_node.py::test_forged_tx_and_cmd_vel_are_dropped_and_counted]

- id: world-bad-stamp-taken
  why: a cmd_vel stamped between two ticks is taken as the command of the tick
  file: swarm_nav/world/lockstep.py
  original: "        if rest:\n"
  mutated: "        if False:\n"
  tests: [tests/system/test_world_node.py::test_forged_tx_and_cmd_vel_are_dropped_and_counted]

- id: robot-malformed-frame-uncounted
  why: a SensorFrame the codec cannot read is no longer counted
  file: swarm_nav/nodes/robot_node.py
  original: |
    self.drops.add("malformed_frame")
  mutated: |
    pass
  tests: [tests/system/test_robot_node.py::test_forged_frames_and_receptions_are_dropped_and_counted]

- id: robot-misaddressed-frame-taken
  why: a frame addressed to another robot is answered
  file: swarm_nav/nodes/robot_node.py
  original: "if robot_id != self.robot_id:"
  mutated: "if False:"
  tests: [tests/system/test_robot_node.py::test_forged_frames_and_receptions_are_dropped_and_counted]

- id: run-sigterm-unhandled
  why: run_experiment.py leaves SIGTERM to Python's default (no exit 130, no orderly stop)
  file: run_experiment.py
  original: "for signum in (signal.SIGINT, signal.SIGTERM):"
  mutated: "for signum in (signal.SIGINT,):"
  tests: ["tests/system/test_orchestrator.py::test_interrupt_leaves_no_child_and_a_readable_bag[SIGTERM]"]

- id: run-non-empty-out-accepted
  why: a non-empty --out is written into instead of refused with exit 2
  file: run_experiment.py
  original: "if out_dir.exists() and any(out_dir.iterdir()):"
  mutated: "if out_dir.exists() and False:"
  tests: [tests/system/test_orchestrator.py::test_non_empty_out_exits_2_and_touches_nothing]

- id: run-no-record-records
  why: --no-record is ignored and the trial is recorded
  file: run_experiment.py
  original: "    if args.no_record:\n        flags[\"runtime.record=false\"]"
  mutated: "    if False:\n        flags[\"runtime.record=false\"]"
  tests: [tests/system/test_orchestrator.py::test_no_record_runs_without_recorder_and_a_hopeless_d_times_out_on_the_tick]

- id: run-runtime-failure-exits-0
  why: a runtime failure exits 0 instead of 1
  file: run_experiment.py
  original: "runtime failure: {exc!r}\", file=sys.stderr)\n        code = 1\n"
  mutated: "runtime failure: {exc!r}\", file=sys.stderr)\n        code = 0\n"
  tests: [tests/system/test_orchestrator.py::test_runtime_failure_exits_1]

- id: medium-range-2pc-long
  why: the IR range reaches 2 % further than configured
  file: swarm_nav/world/medium.py
  original: "geometry.dist2 <= params.ir_range_m * params.ir_range_m"
  mutated: "geometry.dist2 <= (1.02 * params.ir_range_m) ** 2"
  tests: [tests/unit/test_world_medium.py]

- id: medium-range-boundary-open
  why: a robot exactly at the IR range no longer hears
  file: swarm_nav/world/medium.py
  original: "geometry.dist2 <= params.ir_range_m * params.ir_range_m"
  mutated: "geometry.dist2 < params.ir_range_m * params.ir_range_m"
  tests: [tests/unit/test_world_medium.py]

- id: world-node-other-seed
  why: world_node seeds its World differently from the in-process runner
  file: swarm_nav/nodes/world_node.py
  original: "World(self.params, self.roster, self.settings.seed,"
  mutated: "World(self.params, self.roster, self.settings.seed + 1,"
  tests: [tests/system/test_orchestrator.py::test_same_trial_twice_and_under_load_and_in_process_give_one_trajectory]

# --- more, in core/, world/, controllers/, nodes/ and experiment/ -----------------------------

- id: core-negative-range-accepted
  why: a reception with a negative measured range reaches the controller
  file: swarm_nav/core/validation.py
  original: "if not _is_finite_real(range_m) or range_m < 0:"
  mutated: "if not _is_finite_real(range_m):"
  tests: [tests/unit/test_validation.py]

- id: core-robots-share-one-stream
  why: every robot of a trial draws from the same random stream
  file: swarm_nav/core/streams.py
  original: "derive_key(self.trial_seed, _ROBOT_TAG, self.robot_id, purpose_code(purpose))"
  mutated: "derive_key(self.trial_seed, _ROBOT_TAG, purpose_code(purpose))"
  tests: [tests/unit/test_navigation_trials.py::test_default_experiment_reaches_target_at_the_documented_time]

- id: world-timeout-a-tick-late
  why: the referee ends the trial one tick after the time limit
  file: swarm_nav/world/referee.py
  original: "elif tick >= self._limit_tick:"
  mutated: "elif tick > self._limit_tick:"
  tests: [tests/unit/test_world_referee.py]

- id: world-transmission-under-other-id
  why: the world carries a transmission whose sender id is not the robot's own
  file: swarm_nav/world/world.py
  original: "if i is not None and live[i] and payload.sender_id == rid:"
  mutated: "if i is not None and live[i]:"
  tests: [tests/unit/test_world_world.py]

- id: world-wheel-limit-gone
  why: commands beyond the e-puck's wheel speed are no longer scaled down
  file: swarm_nav/world/kinematics.py
  original: "scale = limit_mps / np.maximum(fastest_mps, limit_mps)"
  mutated: "scale = np.ones_like(fastest_mps)"
  tests: [tests/unit/test_world_drive.py]

- id: world-proximity-noise-on-clear-rays
  why: proximity noise is added to rays that see nothing, faking obstacles
  file: swarm_nav/world/proximity.py
  original: "hit = reading < self._range"
  mutated: "hit = reading <= self._range"
  tests: [tests/unit/test_world_proximity.py]

- id: world-occlusion-needs-four
  why: a third robot on the line of sight no longer blocks it
  file: swarm_nav/world/medium.py
  original: "if params.occlusion and n > 2:"
  mutated: "if params.occlusion and n > 3:"
  tests: [tests/unit/test_world_medium.py]

- id: controllers-distance-without-range
  why: the effective distance forgets the measured range of the last hop
  file: swarm_nav/controllers/navinfo.py
  original: "return reception.payload.distance_m + reception.range_m"
  mutated: "return reception.payload.distance_m"
  tests: [tests/unit/test_controllers_navinfo.py]

- id: controllers-cardinality-plus-two
  why: a relay that hears only F-robots takes 2 + the least cardinality
  file: swarm_nav/controllers/navinfo.py
  original: "return min(min(known) + 1, CARDINALITY_MAX)"
  mutated: "return min(min(known) + 2, CARDINALITY_MAX)"
  tests: [tests/unit/test_controllers_navinfo.py, tests/unit/test_controllers_roles.py]

- id: controllers-freshness-window-short
  why: a message exactly freshness_window broadcasts old no longer counts as comparably fresh
  file: swarm_nav/controllers/navinfo.py
  original: "r.payload.freshness >= floor"
  mutated: "r.payload.freshness > floor"
  tests: [tests/unit/test_controllers_navinfo.py]

- id: nodes-world-future-tick-uncounted
  why: a /swarm/tx message for a tick not yet published is no longer counted
  file: swarm_nav/world/lockstep.py
  original: "        elif payload.tick > self.tick:\n            self.drops.add(FUTURE_TICK)\n"
  mutated: "        elif payload.tick > self.tick:\n            pass\n"
  tests: [tests/system/test_world_node.py::test_forged_tx_and_cmd_vel_are_dropped_and_counted]

- id: nodes-robot-stale-frame-answered
  why: the robot steps its controller again on a frame older than its last one
  file: swarm_nav/nodes/robot_node.py
  original: "if tick < self.last_tick:"
  mutated: "if tick < self.last_tick - 1:"
  tests: [tests/system/test_robot_node.py::test_forged_frames_and_receptions_are_dropped_and_counted]

- id: twist-nan-linear-accepted
  why: the world's velocity check passes a cmd_vel with a NaN linear speed
  file: swarm_nav/core/validation.py
  original: "if not (math.isfinite(linear_mps) and math.isfinite(angular_radps)):"
  mutated: "if not math.isfinite(angular_radps):"
  tests: [tests/unit/test_validation.py, tests/system/test_world_node.py::test_forged_tx_and_cmd_vel_are_dropped_and_counted]

- id: experiment-robots-other-seed
  why: the orchestrator gives the robot nodes another seed than the trial's
  file: swarm_nav/experiment/processes.py
  original: "\"/**/robot\": {\"ros__parameters\": {\n            \"seed\": spec.seed,"
  mutated: "\"/**/robot\": {\"ros__parameters\": {\n            \"seed\": spec.seed + 1,"
  tests: [tests/system/test_orchestrator.py::test_default_config_end_to_end]

- id: experiment-interrupt-exits-0
  why: an interrupted run exits 0 instead of 130
  file: run_experiment.py
  original: "        if on_signal.signum is not None:\n            code = 130\n"
  mutated: "        if on_signal.signum is not None:\n            code = 0\n"
  tests: ["tests/system/test_orchestrator.py::test_interrupt_leaves_no_child_and_a_readable_bag[SIGINT]"]

# --- issue 27: --verify on bags of another length, and the seeds of a sweep's cells ----------

- id: verify-prefix-agrees
  why: --verify says a process bag cut short (or run on) agrees when its states are a prefix
  file: swarm_nav/experiment/verify.py
  original: "        if first_tick is None and len(states) != len(collector.states):\n"
  mutated: "        if False:\n"
  tests: [tests/unit/test_verify_compare.py]

- id: verify-length-tick-at-the-longer-end
  why: a length difference is reported at the end of the longer run, not the first missing tick
  file: swarm_nav/experiment/verify.py
  original: "first_tick = min(len(states), len(collector.states))"
  mutated: "first_tick = max(len(states), len(collector.states))"
  tests: [tests/unit/test_verify_compare.py]

- id: verify-last-state-unchecked
  why: --verify compares every world state but the last one
  file: swarm_nav/experiment/verify.py
  original: "enumerate(zip(collector.states, states, strict=False))"
  mutated: "enumerate(zip(collector.states[:-1], states[:-1], strict=False))"
  tests: [tests/unit/test_verify_compare.py]

- id: verify-length-hides-the-first-difference
  why: when the lengths differ, the tick where a state first differed is replaced by the length
  file: swarm_nav/experiment/verify.py
  original: "if first_tick is None and len(states) != len(collector.states):"
  mutated: "if len(states) != len(collector.states):"
  tests: [tests/unit/test_verify_compare.py]

- id: sweep-seed-ignores-repeat
  why: the repeats of an arrangement share one trial seed (the same trial run again)
  file: swarm_nav/experiment/sweep.py
  original: 'key = f"{base_seed}/{population}/{arrangement}/{repeat}".encode()'
  mutated: 'key = f"{base_seed}/{population}/{arrangement}".encode()'
  tests: [tests/unit/test_sweep_seeds.py]

- id: sweep-seed-per-algorithm
  why: the algorithms of one cell get different seeds (no common random numbers in a pair)
  file: swarm_nav/experiment/sweep.py
  original: "repeat=repeat, seed=seed, roster=roster"
  mutated: "repeat=repeat, seed=seed + len(algorithm), roster=roster"
  tests: [tests/unit/test_sweep_seeds.py]

- id: sweep-seed-depends-on-the-algorithm-list
  why: a cell's seed changes with the run's algorithms (a beyond run no longer pairs)
  file: swarm_nav/experiment/sweep.py
  original: "seed = trial_seed(cfg.seed, population, arrangement, repeat)"
  mutated: "seed = trial_seed(cfg.seed + len(cfg.algorithms), population, arrangement, repeat)"
  tests: [tests/unit/test_sweep_seeds.py]

- id: sweep-seed-depends-on-the-arena
  why: a cell's seed changes with the arena side (no common seeds along a sensitivity axis)
  file: swarm_nav/experiment/sweep.py
  original: "seed = trial_seed(cfg.seed, population, arrangement, repeat)"
  mutated: "seed = trial_seed(cfg.seed + round(cfg.arena.side_m * 100), population, arrangement, repeat)"
  tests: [tests/unit/test_sweep_seeds.py]

- id: realtime-starts-before-every-robot-answered
  why: a real-time world steps while a robot's link is still matching (the others drive off)
  file: swarm_nav/nodes/world_node.py
  original: "            self._wait_for_first_answers(frames)"
  mutated: "            pass"
  tests: ["tests/system/test_world_node.py::test_realtime_trial_starts_only_once_every_robot_has_answered"]

- id: foxglove-map-not-latched
  why: a Foxglove client that subscribes after /map went out is never sent it (live and replay)
  file: swarm_nav/nodes/foxglove_ws.py
  original: "        if last is not None:\n"
  mutated: "        if False:\n"
  tests: [tests/system/test_map_viewers.py]

- id: resume-recheck-blind
  why: --resume no longer notices code whose trajectories differ from those of the run's trials
  file: swarm_nav/experiment/sweep.py
  original: "    if not differ:\n"
  mutated: "    if True:\n"
  tests: [tests/unit/test_sequential_cli.py::test_a_resume_by_code_with_other_trajectories_exits_2_and_changes_nothing]

- id: epuck-robot-skips-a-frame
  why: the robot node leaves a frame unanswered now and then (every 25th tick)
  file: swarm_nav/nodes/robot_node.py
  original: "        self.cmd_pub.publish(cmd)\n"
  mutated: "        if self.ticks % 25 != 7:\n            self.cmd_pub.publish(cmd)\n"
  tests: [tests/system/test_epuck_bridge.py::test_bad_driver_data_is_dropped_and_counted_and_the_robot_keeps_running]

- id: resume-tops-up-a-half-batch
  why: a batch a session's end stopped half-way is topped up with a batch of its own on resume (the repeats already started counted as done)
  file: swarm_nav/analysis/sequential.py
  original: "            repeats = math.ceil(p.target / per)\n"
  mutated: "            repeats = k + math.ceil(p.to_add / per)\n"
  tests: [tests/unit/test_sequential.py::test_a_batch_stopped_half_way_is_finished_as_planned_not_topped_up]

- id: libm-trusts-numpy
  why: the world takes numpy's exp, log1p and arctan2 whatever they give, so a trajectory follows the CPU numpy dispatches to (AVX-512 against AVX2); caught on a CPU with AVX-512, where numpy's code differs
  file: swarm_nav/core/libm.py
  original: "    return ours.tobytes() == theirs.tobytes()\n"
  mutated: "    return True\n"
  tests: [tests/unit/test_libm.py]

- id: resume-of-a-finished-study-verifies-nothing-it-knows
  why: a sequential study resumed after it finished looks its verify sample up among this session's trials only (none) and fails
  file: run_experiment.py
  original: "    return [by_id[trial_id] for trial_id in results], list(results.values())\n"
  mutated: "    return [], list(results.values())\n"
  tests: [tests/system/test_sweeps.py::test_a_finished_sequential_study_resumed_verifies_what_earlier_sessions_ran]

- id: anchors-skipped-when-changed
  why: the batch drive skips a pivot anchor whose value changed (it compares only x), so a turning robot keeps last tick's anchor
  file: swarm_nav/world/physics.py
  original: "            changed = np.flatnonzero((bits[0] != last_bits[0]) | (bits[1] != last_bits[1]))\n"
  mutated: "            changed = np.flatnonzero(bits[0] != last_bits[0])\n"
  tests: [tests/unit/test_world_drive.py]

- id: make-controller-trusts-any-params
  why: make_controller skips validation after the first params object it saw, so a bad one built later runs
  file: swarm_nav/controllers/__init__.py
  original: "    if params is not _validated[0]:\n"
  mutated: "    if _validated[0] is None:\n"
  tests: [tests/unit/test_controllers_roles.py::test_make_controller_validates_every_params_object_it_is_given]

- id: complex-product-sign
  why: libm.mul adds ai bi where the product subtracts it, so every rotation of the world (sensor directions) is wrong
  file: swarm_nav/core/libm.py
  original: "    np.subtract(re, ai * bi, out=re)\n"
  mutated: "    np.add(re, ai * bi, out=re)\n"
  tests: [tests/unit/test_libm.py::test_complex_products_are_their_real_arithmetic_rounded_step_by_step]

- id: session-code-dirty-ignored
  why: a session run from a changed tree records its commit as if it were that commit's code
  file: swarm_nav/core/provenance.py
  original: "    return {\"commit\": commit, \"dirty\": None if status is None else bool(status)}\n"
  mutated: "    return {\"commit\": commit, \"dirty\": False}\n"
  tests: [tests/unit/test_provenance.py]

- id: regenerate-a-study-as-a-sweep
  why: the report's How to regenerate gives a sequential study's run as a plain sweep of one repeat
  file: swarm_nav/analysis/sections/runs.py
  original: "    if isinstance(design, dict) and design.get(\"max_pairs\") and design.get(\"looks\"):\n"
  mutated: "    if False:\n"
  tests: [tests/unit/test_report_v2.py::test_a_sequential_study_shows_its_verdicts_looks_and_boundaries]

- id: beyond-headings-name-side-range-seed-only
  why: two settings of one arena side, IR range and seed (ideal and e-puck media) get the same heading in the report
  file: swarm_nav/analysis/sections/beyond.py
  original: "    if differs:\n"
  mutated: "    if False:\n"
  tests: [tests/unit/test_report_beyond.py::test_pools_of_one_side_range_and_seed_are_told_apart_by_what_differs]
