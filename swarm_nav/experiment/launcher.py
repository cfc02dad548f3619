"""A warm launcher for a trial's robot processes: import once, fork one process per robot.

Every robot is its own process with its own rclpy context and DDS participant, exactly as if
it had been started with `python -m swarm_nav.nodes.robot_node`; only the interpreter start-up
and the imports (rclpy, numpy, the message packages, the controllers: about 0.2 s of CPU per
process on our machines) are done once, here, instead of once per robot. A trial's start-up
is CPU-bound (a dozen interpreters starting at once on a few cores), so this is what makes it
short. The world and the recorder are started as ordinary processes.

Protocol (used by supervisor.spawn_robots): the orchestrator, which has made itself a child
subreaper, sends one JSON object on stdin, {"orchestrator_pid": P, "processes": [{"name",
"argv", "log", "sched_batch"}, ...]}; the launcher forks one child per entry, prints
{"name", "pid"} per line on stdout, and exits. Its children are then re-parented to the
orchestrator, which waits for them like for any child of its own. Each child, before it
runs robot_node.main(argv):
- leads a session of its own (a terminal's Ctrl-C reaches only the orchestrator);
- writes stdout and stderr to its log file and reads nothing;
- waits until it has been adopted by the orchestrator and only then sets PR_SET_PDEATHSIG, so
  that it dies with the orchestrator (set earlier, the launcher's own exit would fire it);
- names its thread after the robot (`ps -o comm`, `top`: robot_03), since its command line
  is the launcher's (`... swarm_nav.experiment.launcher --for TRIAL_DIR`);
- becomes SCHED_BATCH when asked to (supervisor.set_sched_batch says why).
"""

from __future__ import annotations

import ctypes
import json
import os
import signal
import sys
import time
import traceback

_PR_SET_PDEATHSIG = 1
_PR_SET_NAME = 15
ADOPTION_TIMEOUT_S = 10.0
EXIT_NOT_ADOPTED = 3


def _become(process: dict, orchestrator_pid: int, libc: ctypes.CDLL) -> int:
    """In the forked child: detach, redirect, wait for adoption, then run the robot."""
    os.setsid()
    devnull = os.open(os.devnull, os.O_RDONLY)
    log = os.open(process["log"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    os.dup2(devnull, 0)
    os.dup2(log, 1)
    os.dup2(log, 2)
    os.closerange(3, 1 << 16)  # the launcher's pipes and whatever else it held
    deadline = time.monotonic() + ADOPTION_TIMEOUT_S
    while os.getppid() != orchestrator_pid:
        if time.monotonic() > deadline:
            print(f"launcher: {process['name']} was not adopted by pid {orchestrator_pid}",
                  file=sys.stderr, flush=True)
            return EXIT_NOT_ADOPTED
        time.sleep(0.001)
    libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)
    if os.getppid() != orchestrator_pid:  # the orchestrator died before the line above
        return EXIT_NOT_ADOPTED
    libc.prctl(_PR_SET_NAME, process["name"].encode()[:15])
    if process.get("sched_batch"):
        from swarm_nav.experiment.supervisor import set_sched_batch

        set_sched_batch()
    from swarm_nav.nodes import robot_node

    return robot_node.main(process["argv"])


def main() -> int:
    # argv: `--for LABEL` only names the trial on the command line (ps, pgrep -f); the work
    # comes on stdin.
    request = json.loads(sys.stdin.read())
    orchestrator_pid = int(request["orchestrator_pid"])
    libc = ctypes.CDLL(None, use_errno=True)
    # Everything a robot imports, once, before the first fork.
    from swarm_nav.nodes import robot_node  # noqa: F401

    for process in request["processes"]:
        sys.stdout.flush()  # nothing buffered may be written again by a child
        sys.stderr.flush()
        pid = os.fork()
        if pid == 0:
            code = 1
            try:
                code = _become(process, orchestrator_pid, libc)
            except BaseException:  # report it in the robot's log, then exit
                traceback.print_exc()
            finally:
                sys.stdout.flush()
                sys.stderr.flush()
                os._exit(code)  # never return into the launcher's loop
        print(json.dumps({"name": process["name"], "pid": pid}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
