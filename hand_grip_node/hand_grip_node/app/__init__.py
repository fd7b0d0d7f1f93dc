"""The application: the ``hand-grip`` command line, its ROS client session, the demo, the report."""
