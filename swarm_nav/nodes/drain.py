"""A lean wait-and-drain loop for lockstep nodes.

rclpy's executors run one callback per wake and cost about 0.3-0.5 ms of Python per callback on
our machines (../shared/facts/rclpy_performance.md); in a lockstep world that cost is paid
serially for every robot's reply and caps the real-time factor. This loop waits once on all of a
node's subscriptions, then takes every ready message of every subscription until none is left,
calling the subscription's own callback. It uses the same wait-set API that rclpy's public
`rclpy.wait_for_message` uses; this is the only module that touches it, so a change in rclpy
is mended here.

Only subscriptions are served: a lockstep node has no timers, and its parameter services are
not answered while it runs (parameters are set at start-up from params files and --ros-args).
"""

from __future__ import annotations

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.signals import SignalHandlerGuardCondition
from rclpy.subscription import Subscription


class Interrupted(Exception):
    """SIGINT arrived while waiting (rclpy's signal handler woke the wait set)."""


class DrainLoop:
    def __init__(self, node: Node) -> None:
        self._node = node
        self._sigint = SignalHandlerGuardCondition(context=node.context)
        self._wait_set = None
        self._subscriptions: list[Subscription] = []

    def spin_once(self, timeout_s: float) -> int:
        """Wait up to timeout_s for data, then dispatch everything ready. Returns the count."""
        subs = list(self._node.subscriptions)
        if self._wait_set is None or len(subs) != len(self._subscriptions):
            self._wait_set = _rclpy.WaitSet(len(subs), 1, 0, 0, 0, 0, self._node.context.handle)
        self._subscriptions = subs
        wait_set = self._wait_set
        wait_set.clear_entities()
        for sub in self._subscriptions:
            wait_set.add_subscription(sub.handle)
        wait_set.add_guard_condition(self._sigint.handle)
        wait_set.wait(max(0, int(timeout_s * 1e9)))
        if self._sigint.handle.pointer in wait_set.get_ready_entities("guard_condition"):
            raise Interrupted
        ready = set(wait_set.get_ready_entities("subscription"))
        dispatched = 0
        for sub in self._subscriptions:
            if sub.handle.pointer in ready:
                dispatched += self._drain(sub)
        return dispatched

    @staticmethod
    def _drain(sub: Subscription) -> int:
        count = 0
        message_only = sub._callback_type is Subscription.CallbackType.MessageOnly
        while True:
            with sub.handle:
                taken = sub.handle.take_message(sub.msg_type, sub.raw)
            if taken is None:
                return count
            count += 1
            if message_only:
                sub.callback(taken[0])
            else:
                sub.callback(*taken)

    def destroy(self) -> None:
        # The wait set holds raw pointers to the subscriptions: let go of it before the node
        # destroys them, or its destructor may touch freed memory (seen as SIGSEGV at exit).
        if self._wait_set is not None:
            self._wait_set.clear_entities()
            self._wait_set = None
        self._subscriptions = []
        self._sigint.destroy()



def lockstep_node_options() -> dict:
    """Node keyword arguments for a node that is served by DrainLoop, not by an executor.

    Nobody would answer its parameter and type-description services, and each service costs
    two DDS endpoints that every other participant must discover (about 60 ms of start-up per
    service on our machines): a lockstep node creates none.
    """
    from rclpy.parameter import Parameter

    return {
        "start_parameter_services": False,
        "parameter_overrides": [Parameter("start_type_description_service", value=False)],
    }
