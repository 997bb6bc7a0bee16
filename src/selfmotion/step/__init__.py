"""The control step, defined once (issue 9).

Stage functions (numba) that both simulation loops, the real-time API and the
Python controller objects call: subtasks, the resolver of every built-in
method, the reference hold, the torque law (41), the plant's implicit step and
the safety rules. ``status`` holds the one status code set they all report.
"""
