"""The colcon workspace a ROS 2 user builds (README, "Building in a regular ROS 2 Jazzy
workspace"), built for real and used the way a user uses it.

The committed tree of this checkout is cloned into a scratch workspace's src/ and built with
colcon (from PyPI) against this virtualenv's ROS 2 wheels, which stand in for an apt Jazzy
install. Every later step runs in a bash that sourced install/setup.bash: the imports, the
installed executables and data, a robot node, and a whole default trial whose world, robots
and recorder all import swarm_nav from install/. Where a process imported swarm_nav from is
read from Python's own import trace (PYTHONVERBOSE=1), not inferred from the environment.

The workspace is built once for the module (about 20 s) and everything stays in its tmp dir.
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import signal
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
import waits
from tools_runs import default_sigint

import swarm_nav
from swarm_nav.core.roster import roster_from_dicts
from swarm_nav.experiment.config import load_experiment
from swarm_nav.experiment.domains import acquire_domain, isolated_ros_env
from swarm_nav.experiment.inprocess import run_trial

REPO = Path(__file__).resolve().parents[2]
PREFIX = Path(sys.prefix)  # the virtualenv whose ROS 2 wheels are the workspace's underlay
VENV_SWARM_NAV = Path(swarm_nav.__file__).parent  # this checkout's (editable) install
EXECUTABLES = {"world_node", "robot_node", "recorder_node", "swarm-nav"}
BUILD_TIMEOUT_S = 1000

# The C/C++ typesupport compile is about 40 s of CPU: on a machine shared by many runs the
# module's first test (which builds) can take many times its quiet-machine 20 s.
pytestmark = pytest.mark.timeout(BUILD_TIMEOUT_S + 200)

# What the README tells a user to run, line for line (test_readme_shows_these_commands): the
# shell's settings, the build, and the sourcing every later step runs after those settings.
SHELL = """\
export PREFIX={prefix} PATH={prefix}/bin:$PATH
export CMAKE_PREFIX_PATH=$PREFIX AMENT_PREFIX_PATH=$PREFIX
"""
BUILD = """\
colcon build --base-paths src/swarm_nav/msg_defs src/swarm_nav \\
  --cmake-args -DPython3_EXECUTABLE=$PREFIX/bin/python -DBUILD_TESTING=OFF
"""
SOURCE = "source install/setup.bash"
# How `ros2 run swarm_nav robot_node` finds the executable (ros2run: the ament index).
ROS2_RUN = ('"$(python -c "from ament_index_python.packages import get_package_prefix as p; '
            'print(p(\'swarm_nav\'))")/lib/swarm_nav/{exe}"')


@dataclass
class Workspace:
    root: Path
    env: dict[str, str]  # a user's fresh shell: no PYTHONPATH, nothing sourced yet
    build_output: str

    @property
    def src(self) -> Path:
        return self.root / "src" / "swarm_nav"

    @property
    def install(self) -> Path:
        return self.root / "install"

    def sourced(self, command: str, env: dict[str, str] | None = None, cwd: Path | None = None,
                **kw) -> subprocess.Popen:
        """`command` in a bash that sourced the workspace, in `cwd` (default: the workspace)."""
        script = f"{SHELL.format(prefix=PREFIX)}{SOURCE} && cd {cwd or self.root} && {command}"
        return subprocess.Popen(["bash", "-c", script], cwd=self.root, env=env or self.env,
                                preexec_fn=default_sigint, **kw)

    def run_sourced(self, command: str, timeout: float = 120, **kw) -> subprocess.CompletedProcess:
        with self.sourced(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          **kw) as proc:
            try:
                out, err = proc.communicate(timeout=timeout)
            except subprocess.TimeoutExpired:
                proc.kill()
                out, err = proc.communicate()
                pytest.fail(f"`{command}` did not end within {timeout} s: {err[-3000:]}")
        return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


def user_shell_env(root: Path) -> dict[str, str]:
    env = dict(os.environ)
    # A fresh login, not this test's interpreter: the wheels' bootstrapper state and any
    # PYTHONPATH (which could point at a checkout) are not a user's.
    for key in ("PYTHONPATH", "LD_LIBRARY_PATH", "_ROS_WHEELS_BOOTSTRAP_COMPLETE",
                "AMENT_PREFIX_PATH", "CMAKE_PREFIX_PATH", "COLCON_PREFIX_PATH",
                "PYTHONSAFEPATH", "PYTHONVERBOSE"):
        env.pop(key, None)
    env["COLCON_HOME"] = str(root / ".colcon")  # no user's colcon defaults, nothing in ~
    env["ROS_LOG_DIR"] = str(root / "ros_log")  # never ~/.ros
    env["PYTHONUNBUFFERED"] = "1"
    return env


@pytest.fixture(scope="module")
def workspace(tmp_path_factory) -> Workspace:
    root = tmp_path_factory.mktemp("colcon_ws")
    src = root / "src" / "swarm_nav"
    # The committed tree, as `git clone` gives it to a user (uncommitted edits are not in it).
    head = subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"], check=True,
                          capture_output=True, text=True).stdout.strip()
    subprocess.run(["git", "clone", "--quiet", "--no-checkout", str(REPO), str(src)],
                   check=True, capture_output=True)
    subprocess.run(["git", "-C", str(src), "checkout", "--quiet", "--detach", head],
                   check=True, capture_output=True)
    env = user_shell_env(root)
    script = f"set -e\n{SHELL.format(prefix=PREFIX)}{BUILD}"
    build = subprocess.run(["bash", "-c", script], cwd=root, env=env, capture_output=True,
                           text=True, timeout=BUILD_TIMEOUT_S)
    output = build.stdout + build.stderr
    assert build.returncode == 0, f"colcon build failed:\n{output[-5000:]}"
    return Workspace(root, env, output)


def test_readme_shows_these_commands() -> None:
    readme = (REPO / "README.md").read_text()
    for line in [*SHELL.format(prefix="$VENV").splitlines(), *BUILD.splitlines(), SOURCE]:
        assert line in readme, f"README lacks the line: {line}"


def test_both_packages_build_and_install(workspace: Workspace) -> None:
    assert re.search(r"Summary: 2 packages finished", workspace.build_output), \
        workspace.build_output[-3000:]
    assert "failed" not in workspace.build_output.split("Summary:")[1]
    for package in ("swarm_nav_msgs", "swarm_nav"):
        xml = workspace.install / package / "share" / package / "package.xml"
        assert xml.is_file(), f"{package} not installed"
        index = workspace.install / package / "share/ament_index/resource_index/packages" / package
        assert index.is_file(), f"{package} not in the ament index"


def test_sourced_imports_come_from_install(workspace: Workspace) -> None:
    show = 'python -c "import swarm_nav, swarm_nav_msgs.msg as m; print(swarm_nav.__file__); ' \
           'print(m.__file__)"'
    result = workspace.run_sourced(show)
    assert result.returncode == 0, result.stderr
    nav, msgs = map(Path, result.stdout.split())
    assert nav.is_relative_to(workspace.install / "swarm_nav"), nav
    assert msgs.is_relative_to(workspace.install / "swarm_nav_msgs"), msgs
    # The same command without the workspace gets the virtualenv's: the check can tell them apart.
    plain = subprocess.run([str(PREFIX / "bin" / "python"), "-c", show.split('"')[1]],
                           cwd=workspace.root, env=workspace.env, capture_output=True, text=True)
    assert plain.returncode == 0, plain.stderr
    assert Path(plain.stdout.split()[0]).parent == VENV_SWARM_NAV


def test_executables_and_data_are_installed(workspace: Workspace) -> None:
    prefix = workspace.install / "swarm_nav"
    lib = prefix / "lib" / "swarm_nav"
    names = {p.name for p in lib.iterdir()}
    assert names >= EXECUTABLES, names
    for name in EXECUTABLES:
        assert os.access(lib / name, os.X_OK), name
        # Their interpreter is the one the workspace was built with (rclpy's wheels).
        assert (lib / name).read_text().splitlines()[0] == f"#!{PREFIX / 'bin' / 'python'}"
    share = prefix / "share" / "swarm_nav"
    assert (share / "package.xml").read_bytes() == (workspace.src / "package.xml").read_bytes()
    source = workspace.src / "config"
    config = sorted(p.relative_to(source) for p in source.rglob("*") if p.is_file())
    installed = share / "config"
    assert sorted(p.relative_to(installed) for p in installed.rglob("*") if p.is_file()) == config
    for name in config:
        assert (installed / name).read_bytes() == (source / name).read_bytes()
    # The installed package finds them there (its source-tree path does not exist in install/).
    found = workspace.run_sourced(
        'python -c "from swarm_nav.experiment.config import DEFAULT_CONFIG as c; '
        'from swarm_nav.experiment.domains import FASTDDS_PROFILE as f; print(c); print(f)"',
        cwd=workspace.root)
    assert found.returncode == 0, found.stderr
    assert found.stdout.split() == [str(installed / "default.yaml"),
                                    str(installed / "fastdds_localhost.xml")]


def install_package(workspace: Workspace) -> Path:
    (site,) = (workspace.install / "swarm_nav" / "lib").glob("python3*/site-packages")
    return site / "swarm_nav"


def swarm_nav_roots(trace: str, workspace: Workspace) -> set[Path]:
    """Which of the swarm_nav packages around a Python import trace loaded modules from."""
    candidates = {
        install_package(workspace),
        VENV_SWARM_NAV,  # the virtualenv's editable install (this checkout)
        workspace.src / "swarm_nav",  # the clone the workspace was built from
    }
    return {root for root in candidates if f"{root}{os.sep}" in trace}


def imported(trace: str, package: Path, module: str) -> bool:
    """Did the trace load `module` (like nodes/world_node) from `package`, as source or .pyc?"""
    folder, name = (package / module).parent, (package / module).name
    return re.search(re.escape(f"{folder}{os.sep}") + r"(__pycache__/)?" + re.escape(name)
                     + r"(\.cpython-\d+)?\.pyc?\b", trace) is not None


def test_robot_node_from_install_comes_up_and_exits_0_on_sigint(workspace: Workspace) -> None:
    log = workspace.root / "robot_node.log"
    with acquire_domain() as lease, open(log, "wb") as out:
        env = isolated_ros_env(lease.domain_id, workspace.env)
        env["PYTHONVERBOSE"] = "1"
        proc = workspace.sourced(
            "exec " + ROS2_RUN.format(exe="robot_node")
            + " --ros-args -p robot_id:=3 -p role:=F", env=env, stdout=out,
            stderr=subprocess.STDOUT)
        try:
            waits.wait_until(lambda: "robot 3 role F" in log.read_text(errors="replace"), 60,
                             lambda: "robot_node coming up: "
                             + log.read_text(errors="replace")[-3000:], proc, poll_s=0.1)
        finally:
            (code,) = waits.stop(proc, signal.SIGINT, 30)
    trace = log.read_text(errors="replace")
    assert waits.stopped_cleanly(code), trace[-3000:]
    package = install_package(workspace)
    assert swarm_nav_roots(trace, workspace) == {package}
    assert imported(trace, package, "nodes/robot_node")


def test_default_trial_runs_from_install_and_equals_the_venv(workspace: Workspace) -> None:
    """run_experiment.py started from the clone's folder (the current directory holds a
    swarm_nav package): its node processes still import swarm_nav from install/."""
    out = workspace.root / "run"
    env = dict(workspace.env, PYTHONVERBOSE="1")
    result = workspace.run_sourced(
        f"exec python run_experiment.py --out {out} --quiet --no-plots", env=env,
        cwd=workspace.src, timeout=600)
    assert result.returncode == 0, result.stderr[-5000:]
    (trial,) = (p for p in (out / "trials").iterdir() if p.is_dir())
    data = json.loads((trial / "trial.json").read_text())
    assert data["problems"] == [], data["problems"]
    package = install_package(workspace)
    for log, module in [("world.log", "nodes/world_node"), ("recorder.log", "nodes/recorder_node"),
                        ("launcher.log", "nodes/robot_node")]:  # robots: forked by the launcher
        trace = (trial / "logs" / log).read_text(errors="replace")
        assert swarm_nav_roots(trace, workspace) == {package}, log
        assert imported(trace, package, module), log
    # The same trial in the virtualenv (its swarm_nav, in this process): the same arrival.
    assert run_trial.__module__ == "swarm_nav.experiment.inprocess"
    experiment = load_experiment(workspace.src / "config" / "default.yaml")
    venv = run_trial(experiment.world_params(), experiment.controller_params(data["algorithm"]),
                     roster_from_dicts(data["roster"]), data["seed"])
    assert venv.outcome == data["outcome"] == "reached"
    assert venv.ticks == data["ticks"]
    assert venv.time_to_target_s == data["time_to_target_s"]


# docs/plugins.md, "In a colcon workspace": the example plugin as an overlay of the workspace.
PLUGIN_BUILD = ("colcon build --base-paths src/swarm_nav/examples/swarm_nav_example_plugin "
                "--build-base build_plugins --install-base install_plugins")
PLUGIN_SOURCE = "source install_plugins/setup.bash"


def not_verbose(stderr: str) -> str:
    """What a process wrote to stderr but for PYTHONVERBOSE's import trace."""
    return "\n".join(line for line in stderr.splitlines()
                     if not line.startswith(("#", "import ", "    ")))[-5000:]


def test_plugins_doc_shows_these_commands() -> None:
    doc = (REPO / "docs" / "plugins.md").read_text()
    for line in (PLUGIN_BUILD, PLUGIN_SOURCE):
        assert line in doc, f"docs/plugins.md lacks the line: {line}"


def test_example_plugin_builds_as_an_overlay_and_its_robots_run_it_from_there(
        workspace: Workspace) -> None:
    """The example plugin built by colcon over the workspace; a trial of it beside can, as
    real ROS processes started from the sourced overlay: D's robot process imports the plugin
    from install_plugins/ (not the virtualenv's editable install of this checkout) and
    swarm_nav from install/, and the trial equals the in-process run of this process, tick for
    tick."""
    build = workspace.run_sourced(PLUGIN_BUILD, timeout=BUILD_TIMEOUT_S)
    output = build.stdout + build.stderr
    assert build.returncode == 0 and "Summary: 1 package finished" in output, output[-3000:]
    (site,) = (workspace.root / "install_plugins" / "swarm_nav_example_plugin" / "lib").glob(
        "python3*/site-packages")
    plugin = site / "swarm_nav_example_plugin"
    out = workspace.root / "plugin_run"
    result = workspace.run_sourced(
        f"cd {workspace.root} && {PLUGIN_SOURCE} && cd {workspace.src} && "
        f"exec python run_experiment.py --out {out} --quiet --no-plots "
        "--backend processes --set algorithms=[can,gradient_follower] --set populations=[3] "
        "--set placement.arrangements=[0] --set timing.time_limit_s=60",
        env=dict(workspace.env, PYTHONVERBOSE="1"), cwd=workspace.src, timeout=600)
    assert result.returncode == 0, not_verbose(result.stderr)
    (trial,) = (out / "trials").glob("gradient_follower-*")
    data = json.loads((trial / "trial.json").read_text())
    assert data["problems"] == [], data["problems"]
    trace = (trial / "logs" / "robot_01.log").read_text(errors="replace")  # D, the plugin's
    assert imported(trace, plugin, "gradient"), "D did not import the overlay's plugin"
    venv_plugin = Path(importlib.util.find_spec("swarm_nav_example_plugin").origin).parent
    assert f"{venv_plugin}{os.sep}" not in trace  # make setup's editable install of it
    assert swarm_nav_roots(trace, workspace) == {install_package(workspace)}
    experiment = load_experiment(out / "config.yaml")
    here = run_trial(experiment.world_params(), experiment.controller_params(data["algorithm"]),
                     roster_from_dicts(data["roster"]), data["seed"])
    assert (here.outcome, here.ticks, here.time_to_target_s) == (
        data["outcome"], data["ticks"], data["time_to_target_s"])
