"""swimlib.background: a forked task returns its value or raises its error (with the child's traceback), a lost
child is an error, Ctrl-C ends the child, and nothing forks beside another thread. The fork cases run in a fresh
interpreter (one thread), as `python -m swimlib run` does; this test process may have other tests' threads."""
import os
import signal
import subprocess
import sys
import threading
import time

import pytest

from swimlib import background

OUTCOMES = r"""
import os, pickle
from swimlib import background

class NeedsTwo(Exception):
    def __init__(self, a, b):
        super().__init__(a)

def unpicklable():
    raise NeedsTwo("x", "y")

def crash():
    os._exit(3)

def unsendable():
    return lambda: None                         # pickle refuses a lambda in the child

def divide():
    return 1 / 0

with background.tasks() as pool:
    calls = {"value": pool.submit(sum, [1, 2]), "error": pool.submit(divide), "unpicklable": pool.submit(unpicklable),
             "lost": pool.submit(crash), "unsendable": pool.submit(unsendable)}
print("forked", all(task.forked for task in calls.values()))
for name, task in calls.items():
    for attempt in (1, 2):                      # the same outcome on every call
        try:
            print(name, attempt, "value", task.result())
        except Exception as error:
            print(name, attempt, type(error).__name__, str(error).replace("\n", " "),
                  "| cause:", "divide" in str(error.__cause__))
print("children left", len(__import__("multiprocessing").active_children()))
"""

INTERRUPTED = r"""
import os, time
from swimlib import background
try:
    with background.tasks() as pool:
        task = pool.submit(time.sleep, 30)
        pid = task._process.pid
        print("child", pid, flush=True)
        task.result()
except KeyboardInterrupt:
    try:
        os.kill(pid, 0)
        print("after the block: child alive")
    except ProcessLookupError:
        print("after the block: child gone")      # ended and reaped before the block let go
    raise
"""


def _python(code, **kw):
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, **kw)


def test_a_forked_task_gives_its_value_or_its_error_every_time():
    out = _python(OUTCOMES)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0] == "forked True"
    assert lines[1:3] == ["value 1 value 3", "value 2 value 3"]
    assert lines[3:5] == [f"error {k} ZeroDivisionError division by zero | cause: True" for k in (1, 2)]
    for attempt in (1, 2):
        assert lines[4 + attempt].startswith(f"unpicklable {attempt} RuntimeError the result of a background "
                                             f"process could not be read back (TypeError(")
        assert lines[6 + attempt].startswith(f"lost {attempt} RuntimeError a background process ended without a "
                                             f"result (exit code 3)")
        assert lines[8 + attempt].startswith(f"unsendable {attempt} RuntimeError background unsendable: "
                                             f"<function unsendable.<locals>.<lambda>")
    assert lines[-1] == "children left 0"


def test_ctrl_c_while_waiting_ends_the_child_at_once():
    proc = subprocess.Popen([sys.executable, "-c", INTERRUPTED], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    child = int(proc.stdout.readline().split()[1])
    time.sleep(0.3)
    start = time.perf_counter()
    os.killpg(proc.pid, signal.SIGINT)          # as a terminal's Ctrl-C: the whole process group
    out, err = proc.communicate(timeout=20)
    assert time.perf_counter() - start < 5.0    # not the child's 30 s
    assert out.strip() == "after the block: child gone"
    assert "KeyboardInterrupt" in err and proc.returncode != 0
    with pytest.raises(ProcessLookupError):
        os.kill(child, 0)                       # the child is gone (and reaped)


def test_nothing_forks_beside_another_thread():
    blocker = threading.Event()
    other = threading.Thread(target=blocker.wait)
    other.start()
    try:
        assert not background.fork_is_safe()
        with background.tasks() as pool:
            task = pool.submit(sum, [1, 2])
            assert not task.forked and task.result() == 3          # done in line
            with pytest.raises(ValueError, match="not a number"):
                pool.submit(int, "not a number")                     # in line, its error is raised at once
    finally:
        blocker.set()
        other.join()
