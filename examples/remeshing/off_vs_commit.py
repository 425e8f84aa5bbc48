"""Run one coarse side-plate case (stand-in interface increments) with the code of another
source tree, to check that remeshing switched off changes nothing (issue 17).

    git archive <commit> | tar -x -C /tmp/base
    python examples/remeshing/off_vs_commit.py /tmp/base /tmp/run_base
    python examples/remeshing/off_vs_commit.py HEAD /tmp/run_head
    # then compare every array of the two history.zarr and the two summary.json

``HEAD`` runs the installed package. Measured 2026-12-15 against dd78aff (the commit before
remeshing): every common history array and summary.json (timings aside) bit-identical; the
new code only adds scalars/remeshed, n_nodes, n_elements.
"""
import sys, types, importlib.util, shutil
root = sys.argv[1]
if root != "HEAD":
    # load the package from the tree given, not from the editable install
    for name in list(sys.modules):
        if name == "hipstab" or name.startswith("hipstab."):
            del sys.modules[name]
    import importlib.machinery
    class Finder:
        def find_spec(self, fullname, path, target=None):
            parts = fullname.split(".")
            if parts[0] != "hipstab":
                return None
            base = {"core": root + "/core", "plugins": root + "/plugins"}
            if len(parts) == 1:
                d = root + "/hipstab"
            elif parts[1] in base:
                d = "/".join([base[parts[1]]] + parts[2:])
            else:
                d = "/".join([root + "/hipstab"] + parts[1:])
            import os
            if os.path.isdir(d):
                return importlib.util.spec_from_file_location(fullname, d + "/__init__.py", submodule_search_locations=[d])
            if os.path.exists(d + ".py"):
                return importlib.util.spec_from_file_location(fullname, d + ".py")
            return None
    sys.meta_path.insert(0, Finder())
import numpy as np
import hipstab
print(hipstab.__file__)
from hipstab.config.case import loads
from hipstab.feedback import run
CASE = """
[global]
model = "global_sideplate"
mesh = "coarse"
implant_material = "titanium"
[interface]
interference_mm = 0.01
[[interface.segments]]
model = "screw"
initial_ingrowth_mm = 0.25
[remodeling]
max_step_free_mm = 0.5
[run]
max_iterations = 5
capacity_every = 2
"""
def inc(g, h, sx, sy, m, dt, dt_max=None):
    return np.clip(h + np.where(sy < 0, 2e-4, -2e-4) * dt, 0.02, 0.48), 0
shutil.rmtree(sys.argv[2], ignore_errors=True)
s = run(loads(CASE), sys.argv[2], increment=inc, quiet=True)
print(s["status"], s["iterations"])
