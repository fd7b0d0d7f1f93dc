"""``python -m hand_grip_node.studies.atlas``: the atlas CLI. It calls the package module's main,
so Dask pickles run_case and Case by reference to their modules, not to ``__main__``."""
import sys

from hand_grip_node.studies.atlas.sweep import main

sys.exit(main())
