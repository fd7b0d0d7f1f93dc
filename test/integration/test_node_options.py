"""Node parameters: descriptors with ranges, out-of-range values refused, recording off."""
import pytest
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import DescribeParameters, SetParameters

from hand_grip_msgs.srv import EvaluateGrip

pytestmark = pytest.mark.integration


@pytest.fixture(scope="module")
def quiet_node(h, tmp_path_factory):
    bag_dir = tmp_path_factory.mktemp("no_bags")
    proc = h.NodeProcess(bag_dir, extra=["-p", "recording.enabled:=false"])
    yield proc
    assert proc.stop() == 0, proc.log()[-2000:]


def test_parameters_have_descriptions_and_ranges(h, ros, quiet_node):
    node = ros.node("param_client")
    describe = node.create_client(DescribeParameters, "/hand_grip/describe_parameters")
    assert describe.wait_for_service(timeout_sec=20)
    names = ["search.max_evaluations_cap", "recording.flush_period", "default_handle",
             "markers.force_scale", "simulation.serialize"]
    answer = h.call(describe, DescribeParameters.Request(names=names), 20)
    found = {d.name: d for d in answer.descriptors}
    assert set(found) == set(names)
    assert all(d.description for d in found.values())
    assert found["search.max_evaluations_cap"].integer_range[0].from_value == 1
    assert found["recording.flush_period"].floating_point_range[0].to_value == 1.0

    setter = node.create_client(SetParameters, "/hand_grip/set_parameters")
    assert setter.wait_for_service(timeout_sec=20)
    too_slow = Parameter(name="recording.flush_period", value=ParameterValue(
        type=ParameterType.PARAMETER_DOUBLE, double_value=5.0))   # a SIGKILL would lose 5 s
    result = h.call(setter, SetParameters.Request(parameters=[too_slow]), 20).results[0]
    assert not result.successful


def test_recording_off_writes_no_bag(h, ros, quiet_node):
    client = ros.node("quiet_client").create_client(EvaluateGrip, "/hand_grip/evaluate_grip")
    assert client.wait_for_service(timeout_sec=20)
    assert h.call(client, h.reference_service_request(), 60).success
    assert not any(quiet_node.bag_dir.iterdir())
