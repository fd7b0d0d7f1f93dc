"""Pure library code every layer shares: config, geometry, handles, results, text, URDF, render.

No rclpy, no Dask, no search; simcore only for its rotations and, lazily, its config."""
