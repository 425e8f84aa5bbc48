"""``hipstab.feedback.run`` is the driver function, whichever import came first."""

import subprocess
import sys


def test_run_is_the_function_after_the_submodule_was_imported_first():
    code = ("from hipstab.feedback.run import setup\n"
            "from hipstab.feedback import run, resume\n"
            "assert callable(run) and run.__module__ == 'hipstab.feedback.run', run\n"
            "assert callable(resume) and callable(setup)\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
