"""The `swarm-nav` verbs, a module each, as ros2cli's verb/ packages: `HELP` (its line in
`swarm-nav --help`), `add_arguments(parser)` and `main(args) -> int`. What a verb does is in
the modules of swarm_nav/tools/ (and analysis/, record/) it calls; a verb imports them, and
rclpy, only when it runs."""
