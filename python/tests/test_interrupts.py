"""Ctrl-C and threads: a long run stops with KeyboardInterrupt (in every thread running one, and
at once under a slow Python controller), and other threads go on while a run is summarised. Run by
ctest (python_module) beside test_hyservo.py, with the same environment."""
import os
import signal
import subprocess
import sys
import textwrap
import time

import hyservo

CASE1 = os.path.join(os.environ["HYSERVO_SOURCE_DIR"], "scenarios", "consistent-case1.toml")


def interrupted_after(code):
    """Runs `code` (which prints "ready", runs, then prints "finished") in a child Python, sends it
    SIGINT half a second after "ready" and returns how long it took to stop; it must have stopped
    by KeyboardInterrupt, before "finished"."""
    p = subprocess.Popen([sys.executable, "-c", code, CASE1], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=os.environ.copy())
    assert p.stdout.readline().strip() == "ready"
    time.sleep(0.5)
    start = time.monotonic()
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    took = time.monotonic() - start
    assert p.returncode != 0 and "KeyboardInterrupt" in err and "finished" not in out
    interrupted_after.out = out
    return took


def test_ctrl_c_interrupts_a_long_run():
    code = textwrap.dedent("""
        import sys, hyservo
        s = hyservo.load_scenario(sys.argv[1], {"simulation.horizon_s": 5000})
        print("ready", flush=True)
        hyservo.simulate(s, "srise", record_every=1000)
        print("finished", flush=True)
    """)
    assert interrupted_after(code) < 10  # the whole run takes minutes


def test_ctrl_c_stops_every_thread_s_run_with_keyboard_interrupt():
    # The stop request is the process's: a run in another thread stops too, and says so (it
    # returned a run cut short as if it were whole).
    code = textwrap.dedent("""
        import sys, threading, hyservo
        s = hyservo.load_scenario(sys.argv[1], {"simulation.horizon_s": 5000})
        long = s.with_overrides({"simulation.horizon_s": 100000})  # running when Ctrl-C comes
        other = []
        def run():
            try:
                r = hyservo.simulate(long, "rise", record_every=10000)
                other.append("returned, completed=%s" % r.completed)
            except KeyboardInterrupt:
                other.append("raised KeyboardInterrupt")
        t = threading.Thread(target=run)
        t.start()
        print("ready", flush=True)
        try:
            hyservo.simulate(s, "srise", record_every=1000)
        finally:
            t.join()
            print("other thread:", other[0], flush=True)
        print("finished", flush=True)
    """)
    assert interrupted_after(code) < 10
    assert "other thread: raised KeyboardInterrupt" in interrupted_after.out


def test_ctrl_c_acts_at_once_under_a_slow_python_controller():
    """A 10 ms Python controller: Ctrl-C stops the run within a period or two (it took the loop's
    1024-period check, about 10 s)."""
    code = textwrap.dedent("""
        import sys, time, hyservo
        class Slow(hyservo.Controller):
            name = "slow"
            def step(self, y, ref):
                time.sleep(0.01)
                return 0.0
        s = hyservo.load_scenario(sys.argv[1], {"simulation.horizon_s": 100})
        print("ready", flush=True)
        hyservo.simulate(s, Slow())
        print("finished", flush=True)
    """)
    assert interrupted_after(code) < 1.0


def test_other_threads_run_while_a_long_run_is_summarised():
    """The summary of a long run (its bound (13) scans the reference) is built without the GIL:
    another Python thread is never held up long (it froze for seconds)."""
    import threading
    s = hyservo.default_scenario({"simulation.horizon_s": 10000})
    done = threading.Event()
    gaps = []

    def ticker():
        last = time.monotonic()
        while not done.is_set():
            time.sleep(0.005)
            now = time.monotonic()
            gaps.append(now - last)
            last = now

    t = threading.Thread(target=ticker)
    t.start()
    try:
        r = hyservo.simulate(s, "srise", record_every=100000)
    finally:
        done.set()
        t.join()
    assert r.completed
    assert max(gaps) < 0.5, max(gaps)


def test_ctrl_c_ends_the_wait_on_a_fifo_with_no_writer(tmp_path):
    # A FIFO input is waited on until a writer comes (without the GIL); Ctrl-C ends the wait.
    fifo = tmp_path / "scenario.toml"
    os.mkfifo(fifo)
    for call in ("hyservo.load_scenario(sys.argv[2])", "hyservo.merge([sys.argv[2]])"):
        code = textwrap.dedent("""
            import sys, hyservo
            print("ready", flush=True)
            %s
            print("finished", flush=True)
        """ % call)
        p = subprocess.Popen([sys.executable, "-c", code, CASE1, str(fifo)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             env=os.environ.copy())
        assert p.stdout.readline().strip() == "ready"
        time.sleep(0.5)
        start = time.monotonic()
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=60)
        assert time.monotonic() - start < 5, call
        assert p.returncode != 0 and "KeyboardInterrupt" in err and "finished" not in out, err
    # With a writer it is read as a file is.
    writer = subprocess.Popen(["sh", "-c", 'sleep 0.3; cat "$0" > "$1"', CASE1, str(fifo)])
    assert hyservo.load_scenario(str(fifo)).name == "consistent-case1"
    writer.wait()
