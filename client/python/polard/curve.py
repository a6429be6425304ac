"""CURVE keys and handshake refusals for polard's Python clients (README, 'Remote access').

    curve = polar_curve.load_curve("/etc/polard/keys/server.key", None)   # client key: the defaults
    polar_curve.make_curve_client(sock, curve)                           # before connect
    watch = polar_curve.HandshakeWatch(sock, endpoint, curve)             # before connect
    ... poll watch.socket beside sock; watch.check() raises PolarWireError on a refusal

Key files are CZMQ zcert files as `polarctl keygen PREFIX` writes them (PREFIX.key public,
PREFIX.key_secret secret, mode 600), read with zmq.auth.load_certificate. The client key
defaults, as polarctl's: $POLARCTL_CLIENT_KEY, else ~/.config/polarctl/client.key_secret
when it exists; they are used only when a server key is given (no server key: NULL).

A refused handshake is told at once, not as a timeout, by a socket monitor, with the
messages of polarctl (client/refusal_messages.cpp), including its rule for libzmq 4.3.4's
race (client/handshake_probe.h): a mechanism mismatch may arrive as HANDSHAKE_FAILED_NO_DETAIL
when the server closed first; one NULL handshake then tells a mismatch from a wrong server
key (CURVE both sides) and from a connection that broke off for another reason (NULL both
sides, or no answer: the watch keeps waiting).
"""
import os
import stat
import time
from collections import namedtuple

import zmq
import zmq.auth


class PolarWireError(Exception):
    """A problem with the endpoint, the daemon, a key or a message, with what to do about it."""


Curve = namedtuple("Curve", "server_public client_public client_secret server_key server_key_from "
                            "client_key client_key_from")

DEFAULT_CLIENT_KEY = os.path.join("~", ".config", "polarctl", "client.key_secret")


def choose_client_key(client_key=None):
    """(path, where it came from) of the client key: the argument, $POLARCTL_CLIENT_KEY, the default file."""
    if client_key:
        return client_key, "--client-key"
    if os.environ.get("POLARCTL_CLIENT_KEY"):
        return os.environ["POLARCTL_CLIENT_KEY"], "$POLARCTL_CLIENT_KEY"
    default = os.path.expanduser(DEFAULT_CLIENT_KEY)
    if os.path.isfile(default):
        return default, default
    raise PolarWireError("polard uses CURVE (a server key was given) but no client key was: pass --client-key "
                         "FILE.key_secret, set $POLARCTL_CLIENT_KEY, or create %s with `polarctl keygen %s` "
                         "(README, 'Remote access')" % (default, default[:-len(".key_secret")]))


def _load(path, what, origin, secret):
    try:
        mode = os.stat(path).st_mode
    except OSError as e:
        raise PolarWireError("%s (%s): cannot read '%s': %s" % (what, origin, path, e.strerror))
    if secret and mode & 0o007:
        raise PolarWireError("%s (%s): '%s' has mode %04o: others may read or change the secret key; "
                             "chmod 600 %s" % (what, origin, path, stat.S_IMODE(mode), path))
    try:
        public, secret_key = zmq.auth.load_certificate(path)
    except (ValueError, OSError) as e:
        raise PolarWireError("%s (%s): '%s' is not a CURVE certificate: %s" % (what, origin, path, e))
    if secret and not secret_key:
        raise PolarWireError("%s (%s): '%s' holds no secret key (give the .key_secret file)" % (what, origin, path))
    return public, secret_key


def load_curve(server_key, client_key=None):
    """The Curve identity for `server_key` (polard's public .key), or None for NULL (no server key)."""
    if not server_key:
        if client_key:
            raise PolarWireError("--client-key needs --server-key FILE (polard's public .key)")
        return None
    client_path, client_from = choose_client_key(client_key)
    server_public, _ = _load(server_key, "server key", "--server-key", secret=False)
    client_public, client_secret = _load(client_path, "client key", client_from, secret=True)
    if client_public == server_public:
        raise PolarWireError("client key %s has the same public key as the server key %s: the server key is "
                             "polard's .key (next to its [security] server_secret_key), the client key one of your "
                             "own (polarctl keygen)" % (client_path, server_key))
    return Curve(server_public, client_public, client_secret, server_key, "--server-key", client_path, client_from)


def make_curve_client(sock, curve):
    """ZMQ_CURVE_SERVERKEY, _PUBLICKEY, _SECRETKEY on `sock` (not yet connected); nothing for NULL."""
    if curve is not None:
        sock.curve_serverkey = curve.server_public
        sock.curve_publickey = curve.client_public
        sock.curve_secretkey = curve.client_secret


def refusal_message(endpoint, kind, value, curve):
    """polarctl's words (client/refusal_messages.cpp) for a refused handshake."""
    at = "polard at %s" % endpoint
    if kind == "auth":
        if curve is None:
            return "%s refused the handshake (ZAP status %d)" % (at, value)
        if value == 400:
            return ("%s did not accept this key (public key %s\u2026 of %s is not among its authorised keys): its "
                    "administrator adds the line printed by `polarctl keygen` to polard's [security] "
                    "authorized_keys and reloads polard (README, 'Remote access')"
                    % (at, curve.client_public.decode()[:8], curve.client_key))
        return "%s could not check this key (ZAP status %d, see polard's log); try again" % (at, value)
    if kind == "mismatch":
        if curve is None:
            return "%s requires a CURVE key: pass --server-key and --client-key (README, 'Remote access')" % at
        return "%s does not use CURVE: leave out --server-key (given by %s)" % (at, curve.server_key_from)
    if kind == "no_detail":
        if curve is not None:
            return ("%s broke off the CURVE handshake: the server key %s (from %s) is probably not this polard's "
                    "public key (the .key file next to its [security] server_secret_key)"
                    % (at, curve.server_key, curve.server_key_from))
        return "%s broke off the handshake (error %d)" % (at, value)
    return "%s refused the handshake (ZeroMQ protocol error 0x%08x): is this polard's endpoint?" % (at, value)


_EVENTS = (zmq.EVENT_HANDSHAKE_FAILED_NO_DETAIL | zmq.EVENT_HANDSHAKE_FAILED_PROTOCOL |
           zmq.EVENT_HANDSHAKE_FAILED_AUTH | zmq.EVENT_HANDSHAKE_SUCCEEDED)
_monitors = 0


def _read_events(monitor):
    """[(kind, value)] of the failures queued on a monitor socket, and whether one succeeded."""
    failures, succeeded = [], False
    while True:
        try:
            parts = monitor.recv_multipart(zmq.NOBLOCK)
        except zmq.Again:
            return failures, succeeded
        if len(parts[0]) < 6:
            continue
        event = int.from_bytes(parts[0][:2], "little")
        value = int.from_bytes(parts[0][2:6], "little")
        if event == zmq.EVENT_HANDSHAKE_SUCCEEDED:
            succeeded = True
        elif event == zmq.EVENT_HANDSHAKE_FAILED_AUTH:
            failures.append(("auth", value))
        elif event == zmq.EVENT_HANDSHAKE_FAILED_PROTOCOL:
            failures.append(("mismatch" if value == zmq.PROTOCOL_ERROR_ZMTP_MECHANISM_MISMATCH else "protocol",
                             value))
        elif event == zmq.EVENT_HANDSHAKE_FAILED_NO_DETAIL:
            failures.append(("no_detail", value))


def _attach_monitor(ctx, sock):
    global _monitors
    _monitors += 1
    address = "inproc://polar-curve-monitor-%d-%d" % (os.getpid(), _monitors)
    sock.monitor(address, _EVENTS)
    monitor = ctx.socket(zmq.PAIR)
    monitor.setsockopt(zmq.LINGER, 0)
    monitor.connect(address)
    return monitor


def server_speaks_null(endpoint, socket_type, timeout=2.0):
    """True/False when one NULL handshake of `socket_type` with `endpoint` succeeds/fails; None: no outcome."""
    ctx = zmq.Context()
    sock = ctx.socket(socket_type)
    sock.setsockopt(zmq.LINGER, 0)
    monitor = _attach_monitor(ctx, sock)
    try:
        sock.connect(endpoint)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if monitor.poll(int(max(deadline - time.monotonic(), 0) * 1000) + 1):
                failures, succeeded = _read_events(monitor)
                if failures:
                    return False
                if succeeded:
                    return True
        return None
    finally:
        sock.disable_monitor()
        monitor.close()
        sock.close()
        ctx.term()


class HandshakeWatch:
    """A socket monitor on a client socket: poll `socket` for POLLIN, then check() raises on a refusal."""

    def __init__(self, ctx, sock, endpoint, curve):
        self._sock = sock
        self.endpoint = endpoint
        self.curve = curve
        self.socket = _attach_monitor(ctx, sock)

    def check(self):
        failures, _ = _read_events(self.socket)
        if not failures:
            return
        kind, value = failures[0]
        if kind == "no_detail":  # the race of a mismatch, or a wrong server key (see the module's doc)
            null_server = server_speaks_null(self.endpoint, self._sock.type)
            if null_server is None or (null_server and self.curve is None):
                return  # broke off for another reason (polard stopping?): keep waiting, libzmq reconnects
            if null_server == (self.curve is not None):
                kind = "mismatch"
        raise PolarWireError(refusal_message(self.endpoint, kind, value, self.curve))

    def close(self):
        if self.socket is not None:
            try:
                self._sock.disable_monitor()
            except zmq.ZMQError:
                pass
            self.socket.close()
            self.socket = None


def add_key_arguments(parser):
    """--server-key and --client-key for an argparse parser, as polarctl has them."""
    parser.add_argument("--server-key", metavar="FILE",
                        help="polard's public CURVE key (.key) when it uses CURVE ([security] in its config)")
    parser.add_argument("--client-key", metavar="FILE",
                        help="this client's secret CURVE key (.key_secret, mode 600); default $POLARCTL_CLIENT_KEY, "
                             "else ~/.config/polarctl/client.key_secret if it exists")
