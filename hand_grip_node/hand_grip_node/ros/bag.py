"""``hand-grip bag info`` and ``hand-grip bag play``: what ``ros2 bag info/play`` would do for our
bags, reading finished and unfinished (killed) MCAP files alike (``hand-grip bag recover``, in
:mod:`recover`, makes an unfinished one complete)."""
from __future__ import annotations

import time
from pathlib import Path

from .interval import measured_summary
from .names import TYPE_EVALUATION, TYPE_OUTCOME
from .recorder import message_class, read_bag


def info(path) -> dict:
    """Summary of a bag: file, finished?, topics with types and counts, duration, and two
    different forces: ``largest_evaluation_force``, the largest F_max of any successful recorded
    evaluation, and (with a search outcome) ``search_best_force``, the F_max of the search's
    answer, the evaluation with the best Eq. 2 objective; the two differ whenever a grip with
    fewer fingertips or more palm travel held more (docs/design.md, "Names")."""
    contents = read_bag(path)
    counts = {}
    for msg in contents.messages:
        counts[msg.topic] = counts.get(msg.topic, 0) + 1
    times = [msg.log_time for msg in contents.messages]
    evaluations = contents.decoded_type(TYPE_EVALUATION)
    ok = [e for e in evaluations if e.status == 0]
    summary = {
        "bag": str(Path(path)),
        "file": str(contents.mcap_path),
        "finished": contents.finished,
        "messages": len(contents.messages),
        "duration_s": round((max(times) - min(times)) / 1e9, 6) if times else 0.0,
        "start_ns": min(times) if times else 0,
        "topics": [{"name": topic, "type": kind, "count": counts.get(topic, 0),
                    "durability": "transient_local" if qos.transient_local else "volatile"}
                   for topic, (kind, qos) in contents.topics.items()],
        "evaluations": len(evaluations),
        "failed_evaluations": len(evaluations) - len(ok),
        "largest_evaluation_force": max((e.max_force for e in ok), default=0.0),
    }
    outcomes = contents.decoded_type(TYPE_OUTCOME)
    if outcomes:
        last = outcomes[-1]
        summary["search_best_force"] = last.max_force
        summary["outcome"] = {"success": last.success, "message": last.message,
                              "max_force": last.max_force}
        summary["answer"] = {
            "max_force_N": last.max_force,
            "max_force_interval_N": [getattr(last, "max_force_lower", last.max_force),
                                     getattr(last, "max_force_upper", last.max_force)],
            "measured": measured_summary(getattr(last, "measurement", None)),
            "is": "search_best_force: the search's answer, its grip's measured force (measured: "
                  "its interval and draws); largest_evaluation_force is one raw evaluation, "
                  "never measured"}
    elif ok:
        summary["answer"] = {"max_force_N": summary["largest_evaluation_force"],
                             "is": "largest_evaluation_force: no search outcome in this bag "
                                   "(a service bag); the highest F_max of one evaluation"}
    if not contents.finished:
        summary["note"] = ("unfinished file (no footer: the writer was killed or is still "
                           "running); read up to the last complete chunk"
                           + (f" ({contents.error})" if contents.error else "")
                           + f"; once no writer runs, `hand-grip bag recover {path}` rewrites "
                             "it as a complete bag that every reader opens")
    return summary


def play(path, rate: float = 1.0, loop: bool = False, topics=None, start_delay: float = 1.0,
         node_name: str = "hand_grip_bag_player", log=print) -> int:
    """Republish a bag's messages with their recorded timing (scaled by 1/rate), like
    ``ros2 bag play``: each topic with its recorded type and offered QoS.  Returns the number of
    messages published."""
    import rclpy
    from rclpy.node import Node

    if rate <= 0:
        raise ValueError("--rate must be > 0")
    contents = read_bag(path)
    messages = [m for m in contents.messages if topics is None or m.topic in topics]
    messages.sort(key=lambda m: m.log_time)
    own_context = not rclpy.ok()
    if own_context:  # Ctrl-C stays a KeyboardInterrupt (ends --loop) instead of a shutdown
        from rclpy.signals import SignalHandlerOptions
        rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = Node(node_name)
    published = 0
    try:
        publishers = {topic: node.create_publisher(message_class(kind), topic, qos.rclpy())
                      for topic, (kind, qos) in contents.topics.items()
                      if topics is None or topic in topics}
        # let subscribers discover the publishers first: up to start_delay, less when every
        # topic already has a subscriber
        deadline = time.monotonic() + start_delay
        while time.monotonic() < deadline and not all(
                p.get_subscription_count() > 0 for p in publishers.values()):
            time.sleep(0.02)
        time.sleep(min(0.2, max(0.0, deadline - time.monotonic())))
        while True:
            if messages:
                t0, wall0 = messages[0].log_time, time.monotonic()
                for msg in messages:
                    delay = wall0 + (msg.log_time - t0) / 1e9 / rate - time.monotonic()
                    if delay > 0:
                        time.sleep(delay)
                    publishers[msg.topic].publish(msg.data)
                    published += 1
            log(f"played {len(messages)} messages from {contents.mcap_path}")
            if not loop:
                break
        time.sleep(0.2)  # let the last messages leave before the publishers go
    finally:
        node.destroy_node()
        if own_context and rclpy.ok():
            rclpy.shutdown()
    return published
