# Parameters of swarm_nav's recorder_node (swarm_nav/nodes/recorder_node.py; defaults and
# checks in swarm_nav/record/params.py). The orchestrator sets output_dir per trial:
#   recorder_node --ros-args --params-file config/recorder.yaml -p output_dir:=runs/<trial>/bag
/**:
  ros__parameters:
    # Wall-clock periods (the recorder's timers run on the steady clock, whatever /clock does).
    discovery_period_s: 0.5   # poll the graph for new topics and publishers
    drain_period_s: 0.05      # empty every subscription into the bag (one batch per period)
    flush_period_s: 1.0       # close the MCAP chunk: a SIGKILLed recorder loses at most this
    qos_depth: 1000           # keep_last depth per topic: the burst absorbed between two drains
    compression: zstd         # MCAP chunk compression: zstd, lz4 or none
    # Record every topic. To leave some out, list fnmatch patterns (an empty list is not valid
    # in a ROS params file, so the key stays commented out), e.g.:
    # topics_exclude: ["/world/markers", "/robot_*/sensors"]
    use_sim_time: false       # log_time is wall receive time anyway; true only adds a /clock sub
