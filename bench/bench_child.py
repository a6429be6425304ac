"""A child process whose output a thread collects, for the benches (bench/live, bench/record,
bench/web) and the Python tests (tests/python, tests/browser, client/python/tests), and the one
way they start polar-fake-camera."""
import re
import signal
import subprocess
import threading
import time


class Child:
    """A process whose output is collected by a thread; killed and reaped on close()."""

    def __init__(self, argv):
        self.argv = argv
        self.proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1)
        self.lines = []
        self.cond = threading.Condition()
        self.thread = threading.Thread(target=self._read, daemon=True)
        self.thread.start()

    def _read(self):
        for line in self.proc.stdout:
            with self.cond:
                self.lines.append(line.rstrip("\n"))
                self.cond.notify_all()
        with self.cond:
            self.cond.notify_all()

    def wait_for(self, pattern, timeout):
        """The first match of regex `pattern` in a line, or None after `timeout` s or exit."""
        rx = re.compile(pattern)
        deadline = time.monotonic() + timeout
        with self.cond:
            seen = 0
            while True:
                for line in self.lines[seen:]:
                    m = rx.search(line)
                    if m:
                        return m
                seen = len(self.lines)
                left = deadline - time.monotonic()
                if left <= 0 or self.proc.poll() is not None:
                    return None
                self.cond.wait(min(left, 0.2))

    def output(self):
        with self.cond:
            return "\n".join(self.lines[-40:])

    def close(self, grace_s=10):
        """SIGTERM, then SIGKILL after `grace_s` seconds."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(grace_s)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


def start_fake_camera(argv, attempts=40, timeout_s=20):
    """polar-fake-camera with `argv` (the binary first) as a Child, once it says it is serving.
    Only one camera can serve 127.0.0.1:3956 and another test's may still hold it: exit status 3
    (the port is taken) is retried every 0.25 s, like tests/support/live_daemon.cpp.
    Returns (child, None), or (None, why) with the camera's last output."""
    output = ""
    for _ in range(attempts):
        camera = Child(argv)
        if camera.wait_for(r"polar-fake-camera: serving", timeout_s):
            return camera, None
        output = camera.output()
        camera.close(2)
        if camera.proc.returncode != 3:
            return None, "fake camera did not start:\n" + output
        time.sleep(0.25)
    return None, "fake camera did not start: 127.0.0.1:3956 stayed busy for %d attempts:\n%s" % (attempts, output)
