"""Remeshing off the main thread (a dask worker runs its tasks in threads) and the SIGINT
handler: gmsh's interruptible initialisation raised in a thread and, in the main thread,
replaced SIGINT's handler for good."""

import signal
import threading

from hipstab.config.case import loads
from hipstab.config.resolve import resolve
from hipstab.feedback.case_analysis import build_geometry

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
[run]
remesh = true
remesh_size_mm = 3.0
"""


def test_the_initial_remesh_works_in_a_thread_and_keeps_the_sigint_handler():
    resolved = resolve(loads(CASE))
    out = {}

    def work():
        try:
            out["nodes"] = build_geometry(resolved).mesh.n_nodes
        except Exception as exc:  # reported below
            out["error"] = exc

    for _ in range(2):  # a failed first one left gmsh initialised: the second failed too
        t = threading.Thread(target=work)
        t.start()
        t.join()
        assert "error" not in out, out.get("error")

    def mine(signum, frame):
        pass

    previous = signal.signal(signal.SIGINT, mine)
    try:
        main = build_geometry(resolved).mesh.n_nodes
        assert signal.getsignal(signal.SIGINT) is mine
    finally:
        signal.signal(signal.SIGINT, previous)
    assert main == out["nodes"] > 0
