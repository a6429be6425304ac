#!/usr/bin/python3
"""polar_curve and polar_subscriber with CURVE, against pyzmq servers in this process (libzmq's
own CURVE, pyzmq's ZAP authenticator): keys load as polarctl's do, every refused handshake
raises PolarWireError with polarctl's message long before the 20 s timeout, the right keys
receive, a PERMISSION_DENIED reply names the role. No polard needed: runs in a second.

Run by CTest (client/CMakeLists.txt, client.python_curve) as /usr/bin/python3; by hand:
POLAR_BUILD_DIR=build /usr/bin/python3 client/python/tests/test_polar_curve.py
Exit status 0 passed, 1 failed, 77 (CTest's skip code) when a module is missing."""
import importlib.util
import os
import shutil
import sys
import tempfile
import threading
import time
import unittest
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
SKIP = 77
LONG = 20.0  # seconds: a refusal must come long before


def missing_prerequisites():
    for m in ("zmq", "zmq.auth.thread", "google.protobuf", "numpy"):
        try:
            if importlib.util.find_spec(m) is None:
                return "Python module %r not importable by %s" % (m, sys.executable)
        except ModuleNotFoundError:
            return "Python module %r not importable by %s" % (m, sys.executable)
    import zmq
    if not zmq.has("curve"):
        return "libzmq has no CURVE"
    return None


class Keys:
    """server, client (authorised) and stranger key pairs in a folder; `authorised` holds the client's .key."""

    def __init__(self):
        import zmq.auth
        self.tmp = tempfile.TemporaryDirectory(prefix="polar-curve-test-")
        self.dir = Path(self.tmp.name)
        for name in ("server", "client", "stranger"):
            zmq.auth.create_certificates(str(self.dir), name)
            os.chmod(self.dir / (name + ".key_secret"), 0o600)
        self.authorised = self.dir / "authorised"
        self.authorised.mkdir()
        shutil.copy(self.dir / "client.key", self.authorised / "client.key")

    def public(self, name):
        return str(self.dir / (name + ".key"))

    def secret(self, name):
        return str(self.dir / (name + ".key_secret"))


class Servers:
    """A PUB publishing [S1/polar][FrameHeader] every 20 ms and a ROUTER answering status, CURVE or NULL."""

    def __init__(self, keys, curve, reply=None):
        import zmq
        import zmq.auth
        from zmq.auth.thread import ThreadAuthenticator
        import polar_subscriber
        self.frame_pb2, self.control_pb2 = polar_subscriber.load_protos()
        self.ctx = zmq.Context()
        self.auth = None
        if curve:
            self.auth = ThreadAuthenticator(self.ctx)
            self.auth.start()
            self.auth.configure_curve(domain="polar-test", location=str(keys.authorised))
        server_public, server_secret = zmq.auth.load_certificate(keys.secret("server"))
        self.pub = self.ctx.socket(zmq.PUB)
        self.router = self.ctx.socket(zmq.ROUTER)
        for s in (self.pub, self.router):
            s.setsockopt(zmq.LINGER, 0)
            if curve:
                s.curve_server = True
                s.curve_secretkey = server_secret
                s.zap_domain = b"polar-test"
        self.publish = "tcp://127.0.0.1:%d" % self.pub.bind_to_random_port("tcp://127.0.0.1")
        self.control = "tcp://127.0.0.1:%d" % self.router.bind_to_random_port("tcp://127.0.0.1")
        self.reply = reply
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.serve)
        self.thread.start()

    def serve(self):
        import zmq
        sequence = 0
        while not self.stop.is_set():
            sequence += 1
            header = self.frame_pb2.FrameHeader(sequence=sequence, camera_serial="S1")
            self.pub.send_multipart([b"S1/polar", header.SerializeToString()])
            if self.router.poll(20):
                ident, _, _request = self.router.recv_multipart()
                reply = self.reply or self.control_pb2.Reply()
                if self.reply is None:
                    reply.status.camera.serial = "S1"
                    reply.status.config.publish_endpoint = self.publish
                self.router.send_multipart([ident, b"", reply.SerializeToString()])

    def close(self):
        self.stop.set()
        self.thread.join()
        self.pub.close()
        self.router.close()
        if self.auth:
            self.auth.stop()
        self.ctx.term()


class CurveKeysTest(unittest.TestCase):
    def setUp(self):
        self.keys = Keys()

    def tearDown(self):
        self.keys.tmp.cleanup()

    def test_a_secret_others_can_read_is_refused_with_chmod(self):
        import polar_curve
        os.chmod(self.keys.secret("client"), 0o644)
        with self.assertRaisesRegex(polar_curve.PolarWireError, r"has mode 0644.*chmod 600 .*client.key_secret"):
            polar_curve.load_curve(self.keys.public("server"), self.keys.secret("client"))

    def test_client_key_defaults_and_null(self):
        import polar_curve
        self.assertIsNone(polar_curve.load_curve(None, None))
        with self.assertRaisesRegex(polar_curve.PolarWireError, "--client-key needs --server-key"):
            polar_curve.load_curve(None, self.keys.secret("client"))
        saved = dict(os.environ)
        try:
            os.environ["HOME"] = str(self.keys.dir)  # no ~/.config/polarctl/client.key_secret there
            os.environ.pop("POLARCTL_CLIENT_KEY", None)
            with self.assertRaisesRegex(polar_curve.PolarWireError, r"no client key.*POLARCTL_CLIENT_KEY"):
                polar_curve.load_curve(self.keys.public("server"))
            os.environ["POLARCTL_CLIENT_KEY"] = self.keys.secret("client")
            curve = polar_curve.load_curve(self.keys.public("server"))
            self.assertEqual(curve.client_key_from, "$POLARCTL_CLIENT_KEY")
            del os.environ["POLARCTL_CLIENT_KEY"]
            default = self.keys.dir / ".config" / "polarctl"
            default.mkdir(parents=True)
            shutil.copy(self.keys.secret("client"), default / "client.key_secret")
            os.chmod(default / "client.key_secret", 0o600)
            curve = polar_curve.load_curve(self.keys.public("server"))
            self.assertEqual(curve.client_key, str(default / "client.key_secret"))
        finally:
            os.environ.clear()
            os.environ.update(saved)

    def test_the_servers_own_pair_is_no_client_key(self):
        import polar_curve
        with self.assertRaisesRegex(polar_curve.PolarWireError, "the same public key as the server key"):
            polar_curve.load_curve(self.keys.public("server"), self.keys.secret("server"))


class CurveRefusalTest(unittest.TestCase):
    def setUp(self):
        self.keys = Keys()
        self.servers = []

    def tearDown(self):
        for s in self.servers:
            s.close()
        self.keys.tmp.cleanup()

    def start(self, curve, reply=None):
        s = Servers(self.keys, curve, reply)
        self.servers.append(s)
        return s

    def subscribe(self, server, server_key=None, client_key=None):
        import polar_subscriber
        with polar_subscriber.Subscriber(server.publish, "S1", timeout=LONG, server_key=server_key,
                                         client_key=client_key) as sub:
            return sub.receive()

    def assert_refused(self, pattern, call):
        import polar_curve
        start = time.monotonic()
        with self.assertRaisesRegex(polar_curve.PolarWireError, pattern):
            call()
        self.assertLess(time.monotonic() - start, LONG, "the refusal came as a timeout")

    def test_null_subscriber_of_a_curve_polard(self):
        s = self.start(curve=True)
        for _ in range(5):  # both ways of libzmq's mismatch race
            self.assert_refused(r"^polard at %s requires a CURVE key: pass --server-key and --client-key" % s.publish,
                                lambda: self.subscribe(s))

    def test_curve_subscriber_of_a_null_polard(self):
        s = self.start(curve=False)
        for _ in range(5):
            self.assert_refused(r"does not use CURVE: leave out --server-key",
                                lambda: self.subscribe(s, self.keys.public("server"), self.keys.secret("client")))

    def test_unknown_key_and_wrong_server_key(self):
        s = self.start(curve=True)
        self.assert_refused(r"did not accept this key \(public key .{8}\u2026 of .*stranger.key_secret is not among "
                            r"its authorised keys\)",
                            lambda: self.subscribe(s, self.keys.public("server"), self.keys.secret("stranger")))
        self.assert_refused(r"broke off the CURVE handshake: the server key .*stranger.key",
                            lambda: self.subscribe(s, self.keys.public("stranger"), self.keys.secret("client")))

    def test_the_right_keys_receive_and_discover(self):
        import polar_subscriber
        s = self.start(curve=True)
        header, _ = self.subscribe(s, self.keys.public("server"), self.keys.secret("client"))
        self.assertEqual(header.camera_serial, "S1")
        endpoint, serial, _ = polar_subscriber.discover(s.control, timeout=LONG, server_key=self.keys.public("server"),
                                                        client_key=self.keys.secret("client"))
        self.assertEqual((endpoint, serial), (s.publish, "S1"))
        self.assert_refused("requires a CURVE key", lambda: polar_subscriber.discover(s.control, timeout=LONG))

    def test_permission_denied_names_the_role(self):
        import polar_subscriber
        _, control_pb2 = polar_subscriber.load_protos()
        denied = control_pb2.Reply()
        denied.error.code = control_pb2.ERROR_CODE_PERMISSION_DENIED
        denied.error.field = "role"
        denied.error.message = "role read needed for status; key 'cam-viewer' has role subscribe"
        s = self.start(curve=True, reply=denied)
        self.assert_refused(r"^polard at %s did not accept this key \(role read needed for status; key 'cam-viewer' "
                            r"has role subscribe\)$" % s.control,
                            lambda: polar_subscriber.discover(s.control, timeout=LONG,
                                                              server_key=self.keys.public("server"),
                                                              client_key=self.keys.secret("client")))


def main():
    why = missing_prerequisites()
    if why:
        print("skipped: " + why)
        return SKIP
    result = unittest.main(module=__name__, exit=False, verbosity=2).result
    return 0 if result.wasSuccessful() else 1


if __name__ == "__main__":
    sys.exit(main())
