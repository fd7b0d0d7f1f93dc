"""Fast DDS discovery of the project's processes: the participant profile config/fastdds_profile.xml
(why: its own comment and NODE.md "Discovery"), applied before rclpy starts, only where the user
has chosen nothing of their own. Plain Python: no rclpy (it must run before rclpy.init)."""
from __future__ import annotations

import os
from pathlib import Path

PROFILE_FILE = "fastdds_profile.xml"
# environment variables by which a user names a Fast DDS profile (2.x name first, then 3.x's),
# and the file Fast DDS reads from the working directory when neither is set
PROFILE_VARIABLES = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")
WORKING_DIRECTORY_PROFILE = "DEFAULT_FASTRTPS_PROFILES.xml"
FAST_DDS_RMW = ("", "rmw_fastrtps_cpp", "rmw_fastrtps_dynamic_cpp")   # "" = Jazzy's default


def apply_profile(environ=os.environ, config_dir=None) -> Path | None:
    """Point Fast DDS at config/fastdds_profile.xml (in ``environ``, before rclpy.init) unless the
    user has a profile of their own or another middleware; the profile applied, or None."""
    if environ.get("RMW_IMPLEMENTATION", "") not in FAST_DDS_RMW:
        return None
    if any(environ.get(name) for name in PROFILE_VARIABLES) or Path(WORKING_DIRECTORY_PROFILE).exists():
        return None
    from ..core.config import resolve_config_dir
    try:
        path = resolve_config_dir(config_dir) / PROFILE_FILE
    except FileNotFoundError:
        return None
    if not path.is_file():      # a config folder of the user's own without the profile
        return None
    environ[PROFILE_VARIABLES[0]] = str(path)
    return path
