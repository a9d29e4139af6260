"""SubprotocolFront: the foxglove-sdk WebSocket server under both names of its protocol.

The Foxglove WebSocket protocol has two subprotocol names for the same messages:
``foxglove.websocket.v1`` (the ws-protocol specification: its own client library,
Lichtblick, earlier Foxglove apps, foxglove_bridge before 3.0) and ``foxglove.sdk.v1``
(foxglove-sdk, foxglove_bridge 3.x, current Foxglove apps). The foxglove-sdk server
(0.30.3, and its main branch: rust/foxglove/src/websocket/handshake.rs) completes a
handshake only when the client offers ``foxglove.sdk.v1`` and answers any other offer with
HTTP 400; it has no option for another name.

The front listens on the served address and relays every connection to the sdk server on
127.0.0.1. It reads nothing but the two HTTP header blocks of the handshake: when a client
offers ``foxglove.websocket.v1`` and not ``foxglove.sdk.v1``, the request the server gets
offers ``foxglove.sdk.v1`` in its place, and the server's 101 answer names
``foxglove.websocket.v1`` back (Sec-WebSocket-Accept depends on the key alone). Every other
request goes through unchanged. After the handshake bytes are relayed unchanged both ways:
the WebSocket framing, the protocol and each client's message queue stay the sdk's. A
client that stops reading blocks only its own relay, so the sdk server's queue for it fills
and drops its oldest messages, as without the front. Towards the client the relay waits
RELAY_COALESCE_S after each copy, so that a 1 kHz suite's messages go in a few copies a
period instead of one wake-up of a Python thread each: up to 5 ms more latency for the
live view, and about the CPU time of the bridge without the front (measured with a client
on clutch_contact and driveline_state: relaying message by message took about 10 % of a
core more).
"""
import socket
import threading
import time

SDK_SUBPROTOCOL = 'foxglove.sdk.v1'              # the only name foxglove-sdk accepts
SPEC_SUBPROTOCOL = 'foxglove.websocket.v1'       # the specification's name, same messages
SUBPROTOCOL_HEADER = 'sec-websocket-protocol'    # HTTP header names are case-insensitive
HANDSHAKE_TIMEOUT_S = 10.0   # a connection that sends no complete request by then is closed
MAX_HEADER_BYTES = 65536     # a larger header block is no WebSocket handshake
RELAY_CHUNK_BYTES = 262144
RELAY_COALESCE_S = 0.005     # towards the client: wait this long after each copy [s]
HEAD_END = b'\r\n\r\n'


class HandshakeError(Exception):
    """The connection sent no complete HTTP header block."""


def _header_name(line):
    return line.split(':', 1)[0].strip().lower() if ':' in line else ''


def request_for_sdk(head):
    """(head, renamed): an HTTP upgrade request's header block as the sdk server accepts
    it, and whether foxglove.sdk.v1 now stands for an offered foxglove.websocket.v1."""
    first, *headers = head.decode('latin-1').split('\r\n')
    offered = [token.strip() for line in headers if _header_name(line) == SUBPROTOCOL_HEADER
               for token in line.split(':', 1)[1].split(',')]
    if SDK_SUBPROTOCOL in offered or SPEC_SUBPROTOCOL not in offered:
        return head, False
    kept = [line for line in headers if _header_name(line) != SUBPROTOCOL_HEADER]
    lines = [first, f'Sec-WebSocket-Protocol: {SDK_SUBPROTOCOL}', *kept]
    return '\r\n'.join(lines).encode('latin-1'), True


def response_for_client(head):
    """The sdk server's answer header block with the chosen subprotocol named
    foxglove.websocket.v1 (for a request that request_for_sdk renamed)."""
    lines = head.decode('latin-1').split('\r\n')
    return '\r\n'.join(f'Sec-WebSocket-Protocol: {SPEC_SUBPROTOCOL}'
                       if _header_name(line) == SUBPROTOCOL_HEADER
                       and line.split(':', 1)[1].strip() == SDK_SUBPROTOCOL else line
                       for line in lines).encode('latin-1')


def read_head(sock):
    """(header block up to and with its blank line, the bytes that came after it)."""
    data = b''
    while HEAD_END not in data:
        if len(data) > MAX_HEADER_BYTES:
            raise HandshakeError(f'no end of the HTTP header block in {MAX_HEADER_BYTES} bytes')
        chunk = sock.recv(RELAY_CHUNK_BYTES)
        if not chunk:
            raise HandshakeError('closed before the end of the HTTP header block')
        data += chunk
    end = data.index(HEAD_END) + len(HEAD_END)
    return data[:end], data[end:]


def _shut(sock):
    try:
        sock.shutdown(socket.SHUT_RDWR)
    except OSError:             # not connected (any more)
        pass


def relay(source, sink, coalesce_s=0.0):
    """Copy source to sink until source ends (then end sink's sending side) or either
    fails (then end both connections); coalesce_s after each copy lets more come first."""
    try:
        while data := source.recv(RELAY_CHUNK_BYTES):
            sink.sendall(data)
            time.sleep(coalesce_s)
        sink.shutdown(socket.SHUT_WR)
    except OSError:             # reset, or closed by SubprotocolFront.close()
        _shut(source)
        _shut(sink)


class SubprotocolFront:
    """Listens on (host, port) (port 0: any free one, see .port) and relays each connection
    to the sdk WebSocket server on 127.0.0.1:server_port; module docstring. Raises OSError
    when it cannot listen there."""

    def __init__(self, host, port, server_port):
        family, kind, proto, _, address = socket.getaddrinfo(
            host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)[0]
        self.listener = socket.create_server(address, family=family)
        self.port = self.listener.getsockname()[1]
        self.server_port = server_port
        self._lock = threading.Lock()
        self._open = set()          # sockets of the connections being relayed
        self._closed = False
        threading.Thread(target=self._accept, name='foxglove front accept', daemon=True).start()

    def _accept(self):
        while True:
            try:
                client, _ = self.listener.accept()
            except OSError:         # close() shut the listener down
                return
            threading.Thread(target=self._connection, args=(client,),
                             name='foxglove front connection', daemon=True).start()

    def _track(self, sock):
        with self._lock:
            if self._closed:
                _shut(sock)
            self._open.add(sock)

    def _connection(self, client):
        self._track(client)
        server = None
        try:
            client.settimeout(HANDSHAKE_TIMEOUT_S)
            head, rest = read_head(client)
            head, renamed = request_for_sdk(head)
            server = socket.create_connection(('127.0.0.1', self.server_port),
                                              timeout=HANDSHAKE_TIMEOUT_S)
            self._track(server)
            server.sendall(head + rest)
            answer, rest = read_head(server)
            client.sendall((response_for_client(answer) if renamed else answer) + rest)
            for sock in (client, server):
                sock.settimeout(None)
                sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            to_client = threading.Thread(target=relay, args=(server, client, RELAY_COALESCE_S),
                                         name='foxglove front relay', daemon=True)
            to_client.start()
            relay(client, server)
            to_client.join()
        except (OSError, HandshakeError):     # the client or the server went away
            pass
        finally:
            with self._lock:
                for sock in (client, server):
                    if sock is not None:
                        self._open.discard(sock)
                        sock.close()

    def close(self):
        """Stop listening and end every relayed connection."""
        with self._lock:
            self._closed = True
            _shut(self.listener)
            self.listener.close()
            for sock in self._open:
                _shut(sock)
