"""Node timing benchmark (issue 13): the latencies the tests report instead of asserting.

Tests on 2 shared cores stay deterministic, so how fast things happen is measured here. The node
runs in its own process on a random ROS_DOMAIN_ID with localhost-only discovery (as in
test/integration/conftest.py), so the bench never talks to another ROS graph. One JSON line per
figure (``figure``, ``value``, ``unit``, extra fields; ``target`` where an issue set a bar):

  node_service_latency_ms_p50 / _max   EvaluateGrip round trip, reference grip, --calls calls
  node_concurrent_calls_s              8 EvaluateGrip calls in flight at once, all answered
  node_cancel_latency_ms_median / _max cancel sent -> the canceled goal's result (issue 5: 1 s)
  node_lookup_latency_ms_p50 / _p99    /hand_grip/lookup_max_force round trip over DDS
  bag_play_span_error_ms               `hand-grip bag play --rate 2` of 10 messages 50 ms apart:
                                       |arrival span - 225 ms|
  simcore_random_cpu_ms_max / _p90     CPU time of random (often bad) placements, fast stage 2
                                       (the robustness test's former bound: 2000 ms)
  cli_import_ms                        `python -X importtime` total of hand_grip_node.app.cli
  cli_help_wall_ms_<command>           wall time of `hand-grip [COMMAND] --help` (target 300 ms)
  cli_lookup_wall_ms                   wall time of `hand-grip lookup` (cached atlas; target 300 ms)
  cli_evaluate_overhead_ms             `hand-grip evaluate` wall minus the evaluation's own CPU
                                       time: rclpy start, discovery and the call (target 1500 ms;
                                       value: the median, with min and max)
  cli_evaluate_wall_ms                 wall time of `hand-grip evaluate` (median, min, max)

    python hand_grip_node/bench/bench_node.py [--calls 10] [--cancels 3] [--lookups 200]
    python hand_grip_node/bench/bench_node.py --only cli-evaluate --cli-repeats 12
"""

import argparse
import json
import os
import random
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

# Isolation must be in place before rclpy.init(), here and in the node's process.
# 1..101: the domains whose DDS ports stay below the Linux ephemeral range (ROS 2 docs)
os.environ["ROS_DOMAIN_ID"] = str(random.Random(os.getpid() ^ time.time_ns()).randint(1, 101))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_LOCALHOST_ONLY", None)

from hand_grip_node.app.client import DISCOVERY_SETTLE, RosSession, call, fill_common  # noqa: E402
from hand_grip_node.app.demo import node_command, stop_process  # noqa: E402
from hand_grip_node.core.config import resolve_config_dir  # noqa: E402
from hand_grip_node.ros.names import ACTION as _ACTION  # noqa: E402
from hand_grip_node.ros.names import LOOKUP_SERVICE, SERVICE as _SERVICE, resolve  # noqa: E402

SERVICE, ACTION, LOOKUP = (resolve(n) for n in (_SERVICE, _ACTION, LOOKUP_SERVICE))
# Small searches: the bench is cheap on 2 cores (the same budget as the integration tests).
SMALL = ["-p", "search.max_evaluations:=16", "-p", "search.population_size:=6",
         "-p", "search.workers:=2", "-p", "recording.enabled:=false"]


def emit(figure, value, unit, **extra):
    # the 1-minute load average says how much of the 2 cores other work was using meanwhile
    print(json.dumps({"bench": "node", "figure": figure, "value": round(float(value), 3),
                      "unit": unit, **extra, "load_avg_1min": round(os.getloadavg()[0], 2)}),
          flush=True)


class _Reference:
    """Grip inputs of simcore.reference_request() (the CLI's defaults)."""

    orientation = force_direction = handle_size = None
    gravity, handle = False, ""


def _evaluate_request():
    import simcore
    from hand_grip_msgs.srv import EvaluateGrip
    req = EvaluateGrip.Request()
    fill_common(req, _Reference())
    ref = simcore.reference_request()
    p = req.hand_pose_init.position
    p.x, p.y, p.z = (float(v) for v in ref.palm_position_init)
    req.finger_angles_target = [float(a) for a in ref.finger_angles_target]
    return req


def _client(ros, kind, name):
    client = ros.node.create_client(kind, name)
    if not client.wait_for_service(timeout_sec=30):
        raise TimeoutError(f"{name} not available")
    time.sleep(DISCOVERY_SETTLE)
    return client


def bench_service(ros, calls: int):
    from hand_grip_msgs.srv import EvaluateGrip
    client = _client(ros, EvaluateGrip, SERVICE)
    req = _evaluate_request()
    call(ros, client, req, 60)                       # warm up: config caches, first match
    times = []
    for _ in range(calls):
        t0 = time.perf_counter()
        if not call(ros, client, req, 60).success:
            raise RuntimeError("EvaluateGrip of the reference grip failed")
        times.append(time.perf_counter() - t0)
    emit("node_service_latency_ms_p50", 1e3 * np.median(times), "ms", calls=calls)
    emit("node_service_latency_ms_max", 1e3 * max(times), "ms", calls=calls)

    clients = [_client(ros, EvaluateGrip, SERVICE) for _ in range(8)]
    t0 = time.perf_counter()
    futures = [c.call_async(req) for c in clients]   # eight calls in flight at once
    deadline = time.monotonic() + 120
    while not all(f.done() for f in futures):
        if time.monotonic() > deadline:
            raise TimeoutError("8 concurrent calls not all answered within 120 s")
        ros.rclpy.spin_once(ros.node, timeout_sec=0.01)
    emit("node_concurrent_calls_s", time.perf_counter() - t0, "s", calls=8,
         answered_ok=sum(f.result().success for f in futures))


def bench_cancel(ros, cancels: int):
    from rclpy.action import ActionClient

    from hand_grip_msgs.action import FindMaxForce
    client = ActionClient(ros.node, FindMaxForce, ACTION)
    if not client.wait_for_server(timeout_sec=30):
        raise TimeoutError(f"{ACTION} not available")
    time.sleep(DISCOVERY_SETTLE)
    latencies = []
    for seed in range(1, cancels + 1):
        goal = FindMaxForce.Goal(max_evaluations=2000, population_size=6, seed=seed)
        fill_common(goal, _Reference())
        feedback = []
        handle = ros.wait(client.send_goal_async(goal, feedback_callback=feedback.append), 20)
        result = handle.get_result_async()
        deadline = time.monotonic() + 60
        while not feedback and time.monotonic() < deadline:
            ros.rclpy.spin_once(ros.node, timeout_sec=0.01)
        t0 = time.perf_counter()
        cancel = handle.cancel_goal_async()
        while not result.done() and time.monotonic() < deadline + 30:
            ros.rclpy.spin_once(ros.node, timeout_sec=0.001)
        latencies.append(time.perf_counter() - t0)
        ros.wait(cancel, 5)
        if result.result().status != 5:              # action_msgs GoalStatus.STATUS_CANCELED
            raise RuntimeError(f"goal {seed} not canceled: {result.result().result.message}")
    emit("node_cancel_latency_ms_median", 1e3 * np.median(latencies), "ms", goals=cancels,
         target_ms=1000)
    emit("node_cancel_latency_ms_max", 1e3 * max(latencies), "ms", goals=cancels, target_ms=1000)


def bench_lookup(ros, lookups: int):
    from hand_grip_msgs.srv import LookupMaxForce
    from hand_grip_node.studies.lookup import GripAtlas, default_atlas_path
    atlas = GripAtlas.load(default_atlas_path())
    client = _client(ros, LookupMaxForce, LOOKUP)
    rows = [r for r in atlas.rows if r["success"]]
    times = []
    for i in range(lookups + 10):                    # the first 10 warm up
        row = rows[i % len(rows)]
        req = LookupMaxForce.Request(handle_preset=row["handle"], gravity=bool(row["gravity"]))
        q, e = req.hand_orientation, req.force_direction
        q.x, q.y, q.z, q.w = (float(v) for v in row["hand_orientation"])
        e.x, e.y, e.z = (float(v) for v in row["force_direction"])
        t0 = time.perf_counter()
        if not call(ros, client, req, 20).success:
            raise RuntimeError(f"lookup of atlas case {row['case_id']} failed")
        times.append(time.perf_counter() - t0)
    p50, p99 = 1e3 * np.percentile(times[10:], [50, 99])
    emit("node_lookup_latency_ms_p50", p50, "ms", lookups=lookups, cases=len(atlas))
    emit("node_lookup_latency_ms_p99", p99, "ms", lookups=lookups, cases=len(atlas))


def bench_bag_play(ros, folder: Path):
    from hand_grip_msgs.msg import GripEvaluation
    from hand_grip_node.ros.recorder import BagWriter, Qos
    bag = folder / "play"
    gap_ns, n, rate = 50_000_000, 10, 2.0
    with BagWriter(bag) as writer:
        writer.add_topic("/bench/evaluations", GripEvaluation, Qos(depth=100))
        t0 = time.time_ns()
        for i in range(n):
            writer.write("/bench/evaluations", GripEvaluation(id=i + 1), t0 + i * gap_ns)
    arrivals = []
    ros.node.create_subscription(GripEvaluation, "/bench/evaluations",
                                 lambda _: arrivals.append(time.perf_counter()), 100)
    proc = subprocess.Popen([sys.executable, "-m", "hand_grip_node.app.cli", "bag", "play",
                             str(bag), "--rate", str(rate), "--delay", "20"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while (proc.poll() is None or len(arrivals) < n) and time.monotonic() < deadline:
        ros.rclpy.spin_once(ros.node, timeout_sec=0.005)
    if proc.wait(10) != 0 or len(arrivals) != n:
        raise RuntimeError(f"bag play: exit {proc.returncode}, {len(arrivals)}/{n} arrived: "
                           f"{proc.stderr.read()[-500:]}")
    expected = (n - 1) * gap_ns / 1e9 / rate
    span = arrivals[-1] - arrivals[0]
    emit("bag_play_span_error_ms", 1e3 * abs(span - expected), "ms", span_ms=round(1e3 * span, 1),
         expected_ms=round(1e3 * expected, 1), messages=n, rate=rate)


def bench_simcore_random(evaluations: int):
    """CPU time of random placements around the reference grip (test_simcore_robustness.py's
    kind of input: perturbed orientation and palm, random targets, presets, gravity)."""
    import simcore
    cfg = simcore.load_config(resolve_config_dir())
    rng = np.random.default_rng(7)
    base = simcore.reference_request(cfg)
    presets = sorted(cfg.handles["presets"])
    cpu = []
    for _ in range(evaluations):
        q = np.asarray(base.hand_orientation) + rng.normal(0.0, 0.3, 4)
        req = simcore.reference_request(
            cfg, hand_orientation=tuple(q / np.linalg.norm(q)),
            palm_position_init=tuple(np.asarray(base.palm_position_init) + rng.normal(0.0, 0.03, 3)),
            finger_angles_target=list(rng.uniform(-0.3, 1.6, 16)),
            handle=presets[int(rng.integers(len(presets)))], gravity=bool(rng.random() < 0.3),
            stage2="fast")
        cpu.append(simcore.evaluate(req, cfg).cpu_time)
    emit("simcore_random_cpu_ms_max", 1e3 * max(cpu), "ms", evaluations=evaluations,
         former_test_bound_ms=2000)
    emit("simcore_random_cpu_ms_p90", 1e3 * np.percentile(cpu, 90), "ms", evaluations=evaluations)


def _wall(*words) -> tuple:
    """(wall seconds, stdout) of one `hand-grip` run in a fresh interpreter."""
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-m", "hand_grip_node.app.cli", *words],
                         capture_output=True, text=True, timeout=120)
    if out.returncode not in (0, 1):
        raise RuntimeError(f"hand-grip {' '.join(words)}: exit {out.returncode}: {out.stderr[-500:]}")
    return time.perf_counter() - t0, out.stdout


def bench_cli_start(repeats: int):
    """What a user waits for before the CLI answers: imports and --help, the atlas lookup."""
    out = subprocess.run([sys.executable, "-X", "importtime", "-c", "import hand_grip_node.app.cli"],
                         capture_output=True, text=True, timeout=60)
    total_us = max(int(line.split("|")[1]) for line in out.stderr.splitlines()
                   if line.startswith("import time:") and line.split("|")[1].strip().isdigit())
    emit("cli_import_ms", total_us / 1e3, "ms")
    for command in ([], ["evaluate"], ["optimise"], ["lookup"], ["bag", "info"]):
        walls = [_wall(*command, "--help")[0] for _ in range(repeats)]
        emit(f"cli_help_wall_ms_{'_'.join(command) or 'hand_grip'}", 1e3 * min(walls), "ms",
             repeats=repeats, median_ms=round(1e3 * float(np.median(walls)), 1), target_ms=300)
    _wall("lookup")                                   # fills the atlas cache
    walls = [_wall("lookup")[0] for _ in range(repeats)]
    emit("cli_lookup_wall_ms", 1e3 * min(walls), "ms", repeats=repeats,
         median_ms=round(1e3 * float(np.median(walls)), 1), target_ms=300)


def _spread(values) -> dict:
    ms = 1e3 * np.asarray(values, dtype=float)
    return {"min_ms": round(float(ms.min()), 1), "max_ms": round(float(ms.max()), 1),
            "runs_ms": [round(float(v)) for v in ms]}


def bench_cli_evaluate(repeats: int):
    """`hand-grip evaluate` against the running node: its wall time, and the part of it beyond
    the simulation's (rclpy start, discovery, the call), as medians over ``repeats`` runs (Fast
    DDS discovery makes single runs bimodal)."""
    walls, overheads = [], []
    for _ in range(repeats):
        wall, stdout = _wall("evaluate", "--json")
        walls.append(wall)
        overheads.append(wall - json.loads(stdout)["evaluation"]["cpu_time_s"])
    emit("cli_evaluate_overhead_ms", 1e3 * float(np.median(overheads)), "ms", repeats=repeats,
         target_ms=1500, **_spread(overheads))
    emit("cli_evaluate_wall_ms", 1e3 * float(np.median(walls)), "ms", repeats=repeats,
         **_spread(walls))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--calls", type=int, default=10)
    p.add_argument("--cancels", type=int, default=3)
    p.add_argument("--lookups", type=int, default=200)
    p.add_argument("--random-evaluations", type=int, default=120)
    p.add_argument("--cli-repeats", type=int, default=10)
    p.add_argument("--only", choices=("all", "cli-evaluate"), default="all",
                   help="cli-evaluate: start the node and time only `hand-grip evaluate`")
    args = p.parse_args(argv)
    everything = args.only == "all"
    if everything:
        bench_cli_start(args.cli_repeats)
        bench_simcore_random(args.random_evaluations)
    with tempfile.TemporaryDirectory() as tmp:
        log_path = Path(tmp) / "node.log"
        with open(log_path, "w") as log:
            node = subprocess.Popen(node_command(resolve_config_dir() / "hand_grip_node.yaml",
                                                 SMALL), stdout=log, stderr=subprocess.STDOUT)
        ros = None
        try:
            deadline = time.monotonic() + 60
            while "ready:" not in log_path.read_text():
                if node.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError(f"node did not start:\n{log_path.read_text()[-2000:]}")
                time.sleep(0.1)
            if everything:
                ros = RosSession("hand_grip_bench")
                bench_service(ros, args.calls)
                bench_lookup(ros, args.lookups)
                bench_cancel(ros, args.cancels)
                bench_bag_play(ros, Path(tmp))
            bench_cli_evaluate(args.cli_repeats)
        finally:
            if ros is not None:
                ros.close()
            stop_process(node)
    return 0


if __name__ == "__main__":
    sys.exit(main())
