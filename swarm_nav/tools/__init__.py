"""swarm_nav.tools: the `swarm-nav` command (cli.py registers the verbs of verbs/, each with its
arguments and its main) and what the verbs do (topics.py, bag.py, replay.py, metrics.py,
ros_env.py, msg_yaml.py)."""

PROG = "swarm-nav"  # the command's name (setup.py's console_scripts)
