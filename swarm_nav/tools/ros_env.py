"""Which ROS graph a tool joins: a domain id given on the command line, the domain of a running
trial (its `running.json`), or whatever the environment says.

A trial runs on a ROS domain of its own with LOCALHOST discovery
(swarm_nav/experiment/domains.py); a tool that wants to see it must use the same domain and the
same discovery range, so choosing a domain also sets ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST.
Without --domain/--trial nothing is changed: the tool behaves like `ros2 topic` in the user's
environment. Nothing here imports rclpy until init_rclpy() runs.
"""

from __future__ import annotations

import json
import os
import shlex
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from swarm_nav.experiment.domains import RUNNING_FILE

if TYPE_CHECKING:
    from swarm_nav.nodes.drain import StopSignals

DOMAIN_ID_MAX = 232  # the largest id the DDS port formula allows


class ToolError(Exception):
    """A problem the user can fix, phrased as one line (exit code 2)."""


@dataclass(frozen=True)
class RunningTrial:
    trial_dir: Path
    trial_id: str
    domain_id: int
    pid: int
    nodes: tuple[str, ...] = ()  # the nodes the trial's processes create (its whole graph)


def check_domain_id(value: int) -> int:
    if not 0 <= value <= DOMAIN_ID_MAX:
        raise ToolError(f"--domain {value}: a ROS domain id is in 0..{DOMAIN_ID_MAX}")
    return value


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _read_running(path: Path) -> RunningTrial:
    try:
        data = json.loads(path.read_text())
        trial = RunningTrial(path.parent, str(data.get("trial_id", path.parent.name)),
                             int(data["ros_domain_id"]), int(data.get("pid", 0)),
                             tuple(str(n) for n in data.get("nodes", ())))
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ToolError(f"{path}: unreadable ({exc})") from None
    if trial.pid and not _pid_alive(trial.pid):
        raise ToolError(f"{path}: stale, the orchestrator (pid {trial.pid}) is gone")
    return trial


def find_running_trial(path: str | os.PathLike[str]) -> RunningTrial:
    """The running trial at `path`: a trial directory, or a run directory with one running trial."""
    directory = Path(path)
    if not directory.is_dir():
        raise ToolError(f"--trial {directory}: no such directory")
    own = directory / RUNNING_FILE
    if own.is_file():
        return _read_running(own)
    candidates = sorted(directory.glob(f"trials/*/{RUNNING_FILE}"))
    if len(candidates) == 1:
        return _read_running(candidates[0])
    if len(candidates) > 1:
        names = ", ".join(c.parent.name for c in candidates)
        raise ToolError(f"--trial {directory}: {len(candidates)} trials are running ({names}); "
                        f"name one of trials/<id>")
    if (directory / "trial.json").is_file():
        raise ToolError(f"--trial {directory}: this trial has finished")
    raise ToolError(f"--trial {directory}: no running trial here (no {RUNNING_FILE})")


def select_domain(domain: int | None, trial: str | None) -> int | None:
    """The domain id the tool must use, or None to keep the environment's."""
    if domain is not None:
        return check_domain_id(domain)
    if trial is not None:
        return find_running_trial(trial).domain_id
    return None


def ament_prefix_path(current: str | None = None, prefix: str | None = None) -> str:
    """AMENT_PREFIX_PATH with this interpreter's prefix (the virtualenv) added at the end when
    it holds an ament index (the wheels' packages and swarm_nav_msgs, from `make setup`): the
    tools' package index (`ros2 interface show swarm_nav_msgs/msg/NavMessage`). What the
    environment already gives stays first, so a sourced ROS install keeps its own packages."""
    current = os.environ.get("AMENT_PREFIX_PATH", "") if current is None else current
    prefix = sys.prefix if prefix is None else prefix
    entries = [p for p in current.split(os.pathsep) if p]
    if (Path(prefix) / "share" / "ament_index").is_dir() and prefix not in entries:
        entries.append(prefix)
    return os.pathsep.join(entries)


def graph_exports(domain_id: int) -> str:
    """The shell line that puts the real ros2 CLI on a trial's graph, or a bag replay's
    (`swarm-nav env`): the domain and LOCALHOST discovery, as prepare_environment() sets them,
    and the package index of this environment."""
    line = f"export ROS_DOMAIN_ID={domain_id} ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST"
    index = ament_prefix_path()
    return line + (f" AMENT_PREFIX_PATH={shlex.quote(index)}" if index else "")


def prepare_environment(domain_id: int | None) -> None:
    """Before rclpy.init: discovery settings that match a trial's (LOCALHOST, that domain)."""
    if domain_id is None:
        return
    os.environ["ROS_DOMAIN_ID"] = str(domain_id)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ.pop("ROS_STATIC_PEERS", None)
    os.environ.pop("ROS_LOCALHOST_ONLY", None)  # deprecated in Jazzy, conflicts with the range
    os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")  # what the trials use


def init_rclpy(domain_id: int | None) -> StopSignals:
    """Join the graph as a node does (nodes/drain.py run_node): the discovery settings, then
    StopSignals instead of rclpy's signal handlers. Ctrl-C or SIGTERM sets the stop that the
    tool's loop raises as Interrupted between two spins (or in StopSignals.sleep); a second one
    ends the tool at once."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from swarm_nav.nodes.drain import StopSignals

    prepare_environment(domain_id)
    stop = StopSignals()  # before rclpy.init: no middleware thread takes a signal
    rclpy.init(domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
    return stop
