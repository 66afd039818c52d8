"""The server loop of `animatronic serve`: clients on stdin/stdout, a TCP port or a Unix socket.

Every client (stdin/stdout is one, each connection another) sends request lines; each request's
events go back to the client that sent it, with its id. Requests of one client are handled in
order; `say` and `play` only queue (the head's threads do the work), so a long utterance never
holds up the protocol. A client that goes away is forgotten: what it queued is still spoken and
the head ends at rest as always. A listener others can reach needs a token: each connection's
first line is then `hello` with it (`access`); TLS keeps it off the wire; `limits` bounds what one
client may ask. A stop signal is handled inside the loop: every client hears `stopped` for what
was cut or queued, then `closing`, then its connection closes; the command brings the head to rest.
"""

from __future__ import annotations

import asyncio
import functools
import ipaddress
import json
import os
import signal
import socket
import ssl
import stat
import sys
import threading
from collections.abc import Callable
from typing import Any

from animatronic.errors import AnimatronicError, ConfigError
from animatronic.head.head import Head, error_line
from animatronic.head.utterance import ENDED
from animatronic.serve import access, protocol
from animatronic.serve.inline import InlineFiles
from animatronic.serve.limits import Limits
from animatronic.signals import STOP_SIGNALS


class LimitError(ConfigError):
    """A request over one of the server's limits (its message starts with the limit's name)."""


class Client:
    """One peer: where its events are written. Dead once its connection is gone."""

    def __init__(self, name: str, write: Callable[[bytes], None]) -> None:
        self.name = name
        self._write = write
        self.alive = True

    def send(self, data: bytes) -> None:
        if not self.alive:
            return
        try:
            self._write(data)
        except (OSError, RuntimeError, ValueError):
            self.alive = False          # the peer is gone; the head carries on


def send_all(clients: list[Client], data: bytes) -> None:
    for client in clients:
        client.send(data)


class Ticket:
    """The id an utterance has in the head: which client asked, with which request id, and the
    inline files it was sent with (removed when it has ended)."""

    __slots__ = ("client", "id", "files")

    def __init__(self, client: Client, id: Any) -> None:
        self.client, self.id = client, id
        self.files: InlineFiles | None = None

    def __repr__(self) -> str:
        return repr(self.id)


def public_id(value: Any) -> Any:
    return value.id if isinstance(value, Ticket) else value


def parse_listen(spec: str, token: bool) -> tuple[str, int]:
    """`HOST:PORT`, `:PORT` or `PORT` -> (host, port); a host that is not loopback needs a token
    (`token`: one was given), since anyone who can reach the port could make the robot speak."""
    host, _, port_text = spec.rpartition(":")
    host = host.strip("[]") or "127.0.0.1"
    try:
        port = int(port_text)
        if not 0 <= port <= 65535:
            raise ValueError
    except ValueError:
        raise ConfigError(f"--listen: {spec!r} is not HOST:PORT (a port 0-65535)") from None
    if not is_loopback(host) and not token:
        raise ConfigError(f"--listen: {host} is not a loopback address: a listener others can "
                          f"reach needs a token (--token-file FILE, or ${access.TOKEN_ENV})")
    return host, port


def bind(listen: tuple[str, int]) -> socket.socket:
    """The listening TCP socket for `listen`, bound now: a port that is taken (or an address this
    machine does not have) is refused before the head is opened and its servos move."""
    host, port = listen
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
        family, _, _, _, address = infos[0]
        return socket.create_server(address, family=family)
    except OSError as e:
        raise ConfigError(f"--listen {host}:{port}: cannot listen there: {e.strerror or e}") from None


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


class Server:
    """Routes lines to the head and the head's events back to their clients."""

    def __init__(self, head: Head, loop: asyncio.AbstractEventLoop,
                 log: Callable[[str], object] = sys.stderr.write, *, token: str | None = None,
                 tls: ssl.SSLContext | None = None, limits: Limits = Limits()) -> None:
        self.head = head
        self.loop = loop
        self.log = log
        self.token, self.tls, self.limits = token, tls, limits
        self.failures = access.FailureLog()
        self.quitting = asyncio.Event()
        self.closing = False
        self.signalled: int | None = None      # the stop signal that ended the server
        self.listening = 0
        self._loop_thread = threading.get_ident()
        self.clients: set[Client] = set()     # told of a fault found at rest, and of closing
        self.connections: dict[Client, asyncio.StreamWriter] = {}
        head.on_event = self.on_event

    # ---- events from the head's threads ----------------------------------------------------
    def on_event(self, ticket: Any, name: str, fields: dict[str, Any]) -> None:
        if self.loop.is_closed():
            return
        if isinstance(ticket, Ticket):
            data, to = protocol.event(ticket.id, name, **fields), [ticket.client]
            if name in ENDED and ticket.files is not None:
                ticket.files.remove()             # spoken, stopped or refused: not read again
        elif ticket is None:                  # the head's own event (a fault found at rest)
            data, to = protocol.event(None, name, **fields), list(self.clients)
        else:
            return
        if threading.get_ident() == self._loop_thread:
            send_all(to, data)                # e.g. `queued`, before the next request's reply
            return
        try:
            self.loop.call_soon_threadsafe(send_all, to, data)
        except RuntimeError:
            pass                              # the loop closed meanwhile: nobody to tell

    # ---- requests --------------------------------------------------------------------------
    async def handle_line(self, client: Client, line: bytes) -> None:
        if not line.strip():
            return
        try:
            request = protocol.parse(line)
        except protocol.ProtocolError as e:
            client.send(protocol.event(e.id, "error", message=str(e)))
            return
        rid, f = request.id, request.fields
        try:
            if self.quitting.is_set() and request.op != "status":
                raise ConfigError("the server is quitting")
            if request.op in ("say", "play"):
                self.check_limits(client, request.op, f)
            if request.op == "say":
                self.head.say(f["text"], lang=f.get("lang"), voice=f.get("voice"),
                              speed=float(f.get("speed", 1.0)), no_audio=f.get("no_audio", False),
                              wait=False, id=Ticket(client, rid))
            elif request.op == "play":
                await self.play(client, rid, f)
            elif request.op == "stop":
                cut = self.head.stop(flush=f.get("flush", False))
                client.send(protocol.event(rid, "stopped", op="stop",
                                           cut=None if cut is None else public_id(cut.id)))
            elif request.op == "status":
                status = self.head.status
                status["current"] = public_id(status["current"])
                status["queued"] = [public_id(q) for q in status["queued"]]
                client.send(protocol.event(rid, "status", **status))
            elif request.op == "reset":
                await self.loop.run_in_executor(None, self.head.reset)
                client.send(protocol.event(rid, "finished", op="reset"))
            elif request.op == "hello":
                # Already admitted (or no token is wanted): answered, nothing else changes.
                client.send(protocol.event(rid, "hello", robot=self.head.robot.name))
            elif request.op == "quit":
                self.quitting.set()
                # What is queued is still spoken; then the head goes to rest and the server ends.
                await self.loop.run_in_executor(None, self.head.wait_idle)
                client.send(protocol.event(rid, "finished", op="quit"))
                self.stop_event.set()
        except (AnimatronicError, OSError) as e:
            client.send(protocol.event(rid, "error", message=error_line(e)))
        except Exception as e:  # noqa: BLE001 - a bug must cost one request, not the client
            client.send(protocol.event(rid, "error", message=f"internal error: {e!r}"))

    async def play(self, client: Client, rid: Any, f: dict[str, Any]) -> None:
        """`play`: files on the head, or the speech inline (`audio_base64`, `timings_text`), for a
        client elsewhere. Reading and aligning run off the loop, so other clients are served
        meanwhile (this client's requests stay in order: the next waits for this one)."""
        for inline, named in (("audio_base64", "wav"), ("timings_text", "timings")):
            if inline in f and named in f:
                raise ConfigError(f"play: {inline} or {named}, not both")
        ticket, files = Ticket(client, rid), None
        timings, wav = f.get("timings"), f.get("wav")
        try:
            if "audio_base64" in f or "timings_text" in f:
                files = InlineFiles()
                if "audio_base64" in f:
                    wav = files.audio(f["audio_base64"], self.limits.max_audio)
                if "timings_text" in f:
                    timings = files.timings(f["timings_text"])
                ticket.files = files
            await self.loop.run_in_executor(None, functools.partial(
                self.head.play, timings, wav, text=f.get("text"), lang=f.get("lang"),
                fmt=f.get("format", "auto"), no_audio=f.get("no_audio", False), no_check=f.get("no_check", False),
                wait=False, id=ticket))
        except AnimatronicError as e:
            if files is None:
                raise
            files.remove()
            # The client named no file: its error names the field it sent, not the head's copy.
            message = str(e)
            for field, path in (("audio_base64", wav), ("timings_text", timings)):
                if field in f and path:
                    message = message.replace(path, field)
            raise type(e)(message) from None
        except BaseException:
            if files is not None:
                files.remove()
            raise

    def check_limits(self, client: Client, op: str, f: dict[str, Any]) -> None:
        """Refuse what would let one client stall or exhaust the head for the others."""
        text = f.get("text", "")
        if len(text) > self.limits.max_text:
            raise LimitError(f"max_text: {op}: the text has {len(text)} characters, more than "
                             f"{self.limits.max_text} (--max-text)")
        if client.name == "stdin":
            return                            # the operator's own pipe: it queues what it likes
        waiting = sum(1 for t in self.head.status["queued"]
                      if isinstance(t, Ticket) and t.client is client)
        if waiting >= self.limits.max_queued:
            raise LimitError(f"max_queued: {op}: {waiting} utterances of this client are queued "
                             f"already (--max-queued {self.limits.max_queued}); wait for one to "
                             "start, or stop")

    def waiting_for_speech(self, client: Client) -> bool:
        status = self.head.status
        return any(isinstance(t, Ticket) and t.client is client
                   for t in [status["current"], *status["queued"]])

    # ---- clients ---------------------------------------------------------------------------
    async def serve_stream(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        peer = writer.get_extra_info("peername")
        address = str(peer[0]) if isinstance(peer, tuple) else "unix socket"
        client = Client(f"{peer[0]}:{peer[1]}" if isinstance(peer, tuple) else address, writer.write)
        if len(self.connections) >= self.limits.max_clients:
            client.send(protocol.event(None, "error", message=(
                f"max_clients: {self.limits.max_clients} clients are connected already "
                "(--max-clients); closing")))
            await close_writer(writer)
            return
        self.connections[client] = writer
        authed = self.token is None
        if authed:
            self.clients.add(client)
        try:
            while not reader.at_eof() and not self.closing:
                timeout = self.limits.hello_timeout if not authed else (self.limits.idle_timeout or None)
                try:
                    line = await asyncio.wait_for(reader.readuntil(b"\n"), timeout)
                except asyncio.TimeoutError:
                    if authed and self.waiting_for_speech(client):
                        continue               # not idle: its reply is queued or speaking
                    what = ("hello_timeout: no hello within" if not authed
                            else "idle_timeout: nothing received for")
                    option = "" if not authed else " (--idle-timeout)"
                    client.send(protocol.event(None, "error", message=(
                        f"{what} {timeout:g} s{option}; closing")))
                    break
                except asyncio.IncompleteReadError as e:
                    line = e.partial           # the last line, without its newline
                except asyncio.LimitOverrunError as e:
                    client.send(protocol.event(None, "error", message=(
                        f"max_line: a line longer than {self.limits.max_line} bytes (--max-line); "
                        "skipped")))
                    if not await skip_line(reader, e.consumed):
                        break
                    continue
                if not authed:
                    if not line.strip():
                        continue
                    if not await self.check_hello(client, address, line):
                        break
                    authed = True
                    self.clients.add(client)
                else:
                    await self.handle_line(client, line)
                if client.alive:
                    await writer.drain()
        except (ConnectionError, OSError):
            pass                               # the client vanished; the head carries on
        finally:
            client.alive = False
            self.clients.discard(client)
            self.connections.pop(client, None)
            await close_writer(writer)

    async def check_hello(self, client: Client, address: str, line: bytes) -> bool:
        """The first line of a connection when a token is required: `hello` with the token."""
        wait = self.failures.wait(address)
        if wait > self.limits.hello_timeout:
            # Guessing from here is locked out for now; the connection's slot is freed at once.
            client.send(protocol.event(None, "error", message=(
                f"hello: too many wrong tokens from {address}: try again in {wait:.0f} s; closing")))
            return False
        await asyncio.sleep(wait)
        try:
            obj = json.loads(line)
        except (ValueError, UnicodeDecodeError):
            obj = None
        rid = obj.get("id") if isinstance(obj, dict) and protocol.valid_id(obj.get("id")) else None
        if isinstance(obj, dict) and obj.get("op") == "hello":
            if access.token_matches(self.token or "", obj.get("token")):
                self.failures.succeeded(address)
                client.send(protocol.event(rid, "hello", robot=self.head.robot.name))
                return True
            why, logged = "hello: wrong token", "a wrong token"
        else:
            why, logged = 'hello: the first line must be {"op": "hello", "token": "..."}', "no hello"
        count = self.failures.failed(address)
        self.log(f"serve: {logged} from {address} ({count} in a row)\n")
        client.send(protocol.event(rid, "error", message=f"{why}; closing"))
        return False

    async def serve_stdin(self) -> None:
        """stdin/stdout as one client; a thread reads (stdin may be a tty, a file or a pipe)."""
        lines: asyncio.Queue[bytes | None] = asyncio.Queue()
        max_line = self.limits.max_line

        def post(line: bytes | None) -> None:
            try:
                self.loop.call_soon_threadsafe(lines.put_nowait, line)
            except RuntimeError:
                pass                           # the loop is gone: the server is ending

        def read() -> None:
            # os.read on the descriptor, not sys.stdin: a thread blocked inside the buffered
            # reader holds its lock, and the interpreter aborts at exit (Ctrl-C) waiting for it.
            pending = b""
            try:
                while chunk := os.read(0, 65536):
                    pending += chunk
                    *complete, pending = pending.split(b"\n")
                    for line in complete:
                        post(line)
                    if len(pending) > max_line:
                        post(pending)          # parsed as it is: an error event, then on
                        pending = b""
            except OSError:
                pass
            if pending:
                post(pending)
            post(None)

        threading.Thread(target=read, name="serve-stdin", daemon=True).start()
        out = sys.stdout.buffer

        def write(data: bytes) -> None:
            out.write(data)
            out.flush()

        client = Client("stdin", write)
        self.clients.add(client)
        while (line := await lines.get()) is not None:
            await self.handle_line(client, line)
        if not self.listening:
            # End of input and no other way in: as `quit` (the queue is still spoken).
            self.quitting.set()
            await self.loop.run_in_executor(None, self.head.wait_idle)
            self.stop_event.set()

    # ---- stopping --------------------------------------------------------------------------
    def on_signal(self, signum: int) -> None:
        """A stop signal: every client is told, the head is brought to rest, the server ends."""
        if self.signalled is None:
            self.signalled = signum
            self.shutdown_task = self.loop.create_task(self.shutdown(signal.Signals(signum).name))

    async def shutdown(self, reason: str) -> None:
        self.quitting.set()
        self.head.stop(flush=True)             # `stopped` for everything queued, now
        # The cut utterance ends on the head's thread (its `stopped` comes through on_event);
        # the wait is bounded by the speed limits' way back, with a margin.
        await self.loop.run_in_executor(None, self.head.wait_idle, 5.0)
        await asyncio.sleep(0)                 # deliver events posted from the head's threads
        farewell = protocol.event(None, "closing", reason=reason,
                                  message=f"the head is going away ({reason})")
        send_all(list(self.clients), farewell)
        self.closing = True
        writers = list(self.connections.values())
        await asyncio.gather(*(close_writer(w) for w in writers), return_exceptions=True)
        self.stop_event.set()

    def on_loop_error(self, loop: asyncio.AbstractEventLoop, context: dict[str, Any]) -> None:
        """A failure inside asyncio's own machinery (a TLS handshake with random bytes, a reset
        connection): one line on stderr, never a traceback; the server goes on."""
        error = context.get("exception")
        detail = f": {error.__class__.__name__}: {error}" if error is not None else ""
        self.log(f"serve: {context.get('message', 'connection error')}{detail}\n")

    async def run(self, listen: tuple[str, int] | None, socket_path: str | None,
                  sock: socket.socket | None = None) -> None:
        """Serve until quit; `sock`: the socket `bind(listen)` made (bound before the head opened)."""
        self.stop_event = asyncio.Event()
        self.loop.set_exception_handler(self.on_loop_error)
        servers = []
        if listen is not None:
            if sock is None:
                sock = bind(listen)
            server = await asyncio.start_server(self.serve_stream, sock=sock,
                                                limit=self.limits.max_line, ssl=self.tls,
                                                ssl_handshake_timeout=self.limits.hello_timeout
                                                if self.tls is not None else None)
            servers.append(server)
            host, port = server.sockets[0].getsockname()[:2]
            if not is_loopback(listen[0]) and self.tls is None:
                self.log(f"warning: serving on {host}:{port} without TLS: the token and the speech "
                         "cross the network in clear (--tls-cert, --tls-key)\n")
            self.log(f"serve: listening on {host}:{port}{' (TLS)' if self.tls else ''}\n")
        if socket_path is not None:
            remove_stale_socket(socket_path)
            server = await asyncio.start_unix_server(self.serve_stream, socket_path,
                                                     limit=self.limits.max_line)
            os.chmod(socket_path, 0o600)       # this user only
            servers.append(server)
            self.log(f"serve: listening on {socket_path}\n")
        self.listening = len(servers)
        handled = install_stop_handlers(self.loop, self.on_signal)
        self.log("ready\n")
        stdin_task = asyncio.create_task(self.serve_stdin())
        try:
            await self.stop_event.wait()
        finally:
            stdin_task.cancel()
            for server in servers:
                server.close()
            restore_stop_handlers(self.loop, handled)
            if socket_path is not None:
                try:
                    os.unlink(socket_path)
                except OSError:
                    pass


async def skip_line(reader: asyncio.StreamReader, consumed: int) -> bool:
    """Drop the rest of an over-long line; False when the connection ended first."""
    while True:
        try:
            await reader.readexactly(consumed)
            await reader.readuntil(b"\n")
            return True
        except asyncio.LimitOverrunError as e:
            consumed = e.consumed
        except asyncio.IncompleteReadError:
            return False


async def close_writer(writer: asyncio.StreamWriter) -> None:
    writer.close()
    try:
        await asyncio.wait_for(writer.wait_closed(), 2.0)
    except (OSError, asyncio.TimeoutError, ConnectionError):
        pass


def install_stop_handlers(loop: asyncio.AbstractEventLoop,
                          handler: Callable[[int], None]) -> dict[int, Any]:
    """Stop signals handled inside the loop (no KeyboardInterrupt through asyncio's machinery,
    which is what printed tracebacks); returns the handlers they replaced, for restoring."""
    previous: dict[int, Any] = {}
    if threading.current_thread() is not threading.main_thread():
        return previous
    for sig in STOP_SIGNALS:
        current = signal.getsignal(sig)
        if current is signal.SIG_IGN:          # nohup: stays ignored
            continue
        previous[sig] = current
        loop.add_signal_handler(sig, handler, sig)
    return previous


def restore_stop_handlers(loop: asyncio.AbstractEventLoop, previous: dict[int, Any]) -> None:
    for sig, handler in previous.items():
        loop.remove_signal_handler(sig)
        signal.signal(sig, handler if handler is not None else signal.SIG_DFL)


def remove_stale_socket(path: str) -> None:
    """A socket file left by a server that is gone is removed; anything else is refused."""
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        return
    if not stat.S_ISSOCK(mode):
        raise ConfigError(f"--socket: {path} exists and is not a socket")
    probe = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        probe.connect(path)
    except OSError:
        os.unlink(path)                        # nobody listens: stale
        return
    finally:
        probe.close()
    raise ConfigError(f"--socket: {path}: another server is listening there")
