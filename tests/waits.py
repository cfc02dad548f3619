"""What every test that waits uses: wait for a condition (never a fixed sleep), and stop a
child process the one way (a signal, a bounded wait, then SIGKILL).

A deadline here only bounds a hang; it never decides an outcome. `tests/` is on sys.path (its
conftest.py sits there and there is no package), so any tier imports this as `import waits`.
"""

from __future__ import annotations

import signal
import subprocess
import time
from collections.abc import Callable, Iterable
from typing import Any, TypeVar

T = TypeVar("T")


def wait_until(
    condition: Callable[[], T],
    timeout_s: float,
    what: str | Callable[[], str],
    proc: subprocess.Popen | None = None,
    poll_s: float = 0.05,
    step: Callable[[], object] | None = None,
) -> T:
    """Return `condition()`'s first truthy value; fail naming `what` when `timeout_s` passes.

    `what`: the thing waited for, or a function that says it at the moment of failure (a log's
    tail, the counts so far). `proc`: a child the condition depends on; if it exits first, fail
    with its exit code rather than wait out the deadline (the condition is checked once more
    first: a child may write what was waited for and exit). `step`: called between polls
    instead of sleeping (an executor's spin_once, say), so a test that must keep its own node
    spinning can wait the same way.
    """
    deadline = time.monotonic() + timeout_s
    while True:
        value = condition()
        if value:
            return value
        if proc is not None and proc.poll() is not None:
            value = condition()
            if value:
                return value
            raise AssertionError(f"waiting for {_say(what)}: the process exited first "
                                 f"(exit {proc.returncode})")
        if time.monotonic() > deadline:
            raise AssertionError(f"{_say(what)}: not within {timeout_s:g} s")
        if step is not None:
            step()
        else:
            time.sleep(poll_s)


def _say(what: str | Callable[[], str]) -> str:
    return what if isinstance(what, str) else what()


def _group(procs: subprocess.Popen | Iterable[subprocess.Popen]) -> list[subprocess.Popen]:
    return [procs] if isinstance(procs, subprocess.Popen) else list(procs)


def _signal_all(group: list[subprocess.Popen], sig: int | None) -> None:
    if sig is None:
        return
    for proc in group:
        if proc.poll() is None:
            proc.send_signal(sig)


def stop(
    procs: subprocess.Popen | Iterable[subprocess.Popen],
    sig: int | None = signal.SIGINT,
    timeout_s: float = 30.0,
) -> list[int]:
    """Send `sig` to every process still running, wait for all of them (together, within
    `timeout_s`), SIGKILL whichever is still there, and return their exit codes in order.

    `sig` None sends nothing: only the bounded wait for processes that end by themselves.
    A process that had to be killed returns -SIGKILL, so a test that asserts a clean exit
    still notices that its stop signal was not honoured. For a child whose stdout or stderr
    is a pipe the test reads, `stop_output` also returns what it wrote (and reads it: the pipes
    are closed afterwards, so a test that reads them itself calls `stop`).
    """
    return _end(procs, sig, timeout_s, lambda proc, timeout: proc.wait(timeout=timeout))


def stop_output(
    procs: subprocess.Popen | Iterable[subprocess.Popen],
    sig: int | None = signal.SIGINT,
    timeout_s: float = 30.0,
) -> list[tuple[int, Any, Any]]:
    """`stop` for children with piped output: the wait is `communicate()`, which reads the
    pipes while the child ends (so a full pipe cannot deadlock it), and each process gives
    (exit code, stdout, stderr), None for a stream that is not a pipe. A process that had to
    be killed returns -SIGKILL and what it wrote before."""
    def finish(proc: subprocess.Popen, timeout: float | None) -> tuple[int, Any, Any]:
        out, err = proc.communicate(timeout=timeout)
        return proc.returncode, out, err

    return _end(procs, sig, timeout_s, finish)


def _end(procs: subprocess.Popen | Iterable[subprocess.Popen], sig: int | None,
         timeout_s: float, finish: Callable[[subprocess.Popen, float | None], T]) -> list[T]:
    """Signal the group, then `finish` each process within what is left of one deadline for
    all; one still running then is SIGKILLed and finished without a deadline."""
    group = _group(procs)
    _signal_all(group, sig)
    deadline = time.monotonic() + timeout_s
    results = []
    for proc in group:
        try:
            results.append(finish(proc, max(0.0, deadline - time.monotonic())))
        except subprocess.TimeoutExpired:
            proc.kill()
            results.append(finish(proc, None))
    return results


# Fast DDS 2.14 can deadlock while a participant is destroyed. A node arms a deadline after it
# has written its results (nodes/drain.py, arm_teardown_deadline), and the kernel then ends it
# with SIGALRM: exit -14, which trials report as "its middleware teardown hung". That happens
# to about one node in a hundred, after the node did everything a test checks; any other code
# (a crash, a kill, a stop signal not honoured) is still a failure.
TEARDOWN_HUNG = -signal.SIGALRM


def stopped_cleanly(code: int | None) -> bool:
    """A node's exit after a stop signal: 0, or the teardown deadline's -14 (see above)."""
    return code in (0, TEARDOWN_HUNG)


def out_of_order_exits(data: dict, key: str = "processes") -> dict[str, int | None]:
    """The rows of trial.json `data[key]` ("processes", or "robots" with each robot's process)
    whose process did not stop by itself, {name: exit code}; empty when all did. A row is in
    order when its exit code is 0, or TEARDOWN_HUNG when trial.json names that very process
    (name and pid) under "teardown_hangs": the deadline above ended a teardown that hung after
    the node's results were written. Any other code, or a -14 the trial did not report as a
    teardown hang, is out of order."""
    hung = " ".join(data.get("teardown_hangs", []))
    bad = {}
    for row in data[key]:
        name = row.get("process", row.get("name"))
        code = row["exit_code"]
        if code == 0 or (code == TEARDOWN_HUNG and f"{name} (pid {row['pid']}" in hung):
            continue
        bad[name if key == "processes" else f"{name} (robot {row['id']})"] = code
    return bad
