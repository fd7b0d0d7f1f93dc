"""hand_grip_node: the grip search around simcore, its ROS 2 node and its tools.

Subpackages, each importing only from the ones listed before it (docs/design.md, "Layers"):

* ``core``    pure library code: config discovery and reading, geometry, handles, results, text,
              the URDF and the Fig. 3 render. No ROS, no search.
* ``search``  Algorithm 2: posture synergies, the Eq. 2 objective, CMA-ES. No ROS, no Dask.
* ``studies`` the grip atlas (spec / run / store / sweep), its lookup, the Table 2 sampler and
              the reproduction. Only ``studies.atlas.sweep`` uses Dask.
* ``ros``     the node, the lookup service, message conversion and validation, markers, TF,
              the MCAP recorder and the bag tools. The only place that imports rclpy.
* ``app``     the ``hand-grip`` command line, the demo and the bag report.
"""


def __getattr__(name):
    """``hand_grip_node.Client`` (app.api), imported only when used: the package stays free of
    rclpy for everything else."""
    if name == "Client":
        from .app.api import Client
        return Client
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
