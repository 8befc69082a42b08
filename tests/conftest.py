import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "scripts"))

import artveh_env  # noqa: E402

# Whole-graph tests find the installed executables through the ament index: when pytest was
# started without scripts/test, take the sourced workspace's environment here.
if os.environ.get("ARTVEH_ENV") != str(artveh_env.ROOT):
    os.environ.update(artveh_env.workspace_env())
