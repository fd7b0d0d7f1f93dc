"""Algorithm 2: posture synergies, the Eq. 2 objective and the CMA-ES search (ask -> evaluate ->
tell). Imports neither rclpy nor Dask."""
