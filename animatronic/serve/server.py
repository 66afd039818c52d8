"""The server loop of `animatronic serve`: clients on stdin/stdout, a TCP port or a Unix socket.

Every client (stdin/stdout is one, each connection another) sends request lines; each request's
events go back to the client that sent it, with its id. Requests of one client are handled in
order; `say` and `play` only queue (the head's threads do the work), so a long utterance never
holds up the protocol. A client that goes away is forgotten: what it queued is still spoken and
the head ends at rest as always. Only loopback addresses are served unless the command line says
otherwise (`--allow-remote`, with a warning).
"""

from __future__ import annotations

import asyncio
import ipaddress
import os
import socket
import stat
import sys
import threading
from collections.abc import Callable
from typing import Any

from animatronic.errors import AnimatronicError, ConfigError
from animatronic.head.head import Head, error_line
from animatronic.serve import protocol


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
    """The id an utterance has in the head: which client asked, with which request id."""

    __slots__ = ("client", "id")

    def __init__(self, client: Client, id: Any) -> None:
        self.client, self.id = client, id

    def __repr__(self) -> str:
        return repr(self.id)


def public_id(value: Any) -> Any:
    return value.id if isinstance(value, Ticket) else value


def parse_listen(spec: str, allow_remote: bool) -> tuple[str, int]:
    """`HOST:PORT`, `:PORT` or `PORT` -> (host, port); a host that is not loopback needs
    `allow_remote`."""
    host, _, port_text = spec.rpartition(":")
    host = host.strip("[]") or "127.0.0.1"
    try:
        port = int(port_text)
        if not 0 <= port <= 65535:
            raise ValueError
    except ValueError:
        raise ConfigError(f"--listen: {spec!r} is not HOST:PORT (a port 0-65535)") from None
    if not is_loopback(host) and not allow_remote:
        raise ConfigError(f"--listen: {host} is not a loopback address: anyone who can reach it "
                          "could make the robot speak (--allow-remote to bind it anyway)")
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
                 log: Callable[[str], object] = sys.stderr.write) -> None:
        self.head = head
        self.loop = loop
        self.log = log
        self.quitting = asyncio.Event()
        self.listening = 0
        self._loop_thread = threading.get_ident()
        self.clients: set[Client] = set()     # connected now: told of a fault found at rest
        head.on_event = self.on_event

    # ---- events from the head's threads ----------------------------------------------------
    def on_event(self, ticket: Any, name: str, fields: dict[str, Any]) -> None:
        if self.loop.is_closed():
            return
        if isinstance(ticket, Ticket):
            data, to = protocol.event(ticket.id, name, **fields), [ticket.client]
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
            if request.op == "say":
                self.head.say(f["text"], lang=f.get("lang"), voice=f.get("voice"),
                              speed=float(f.get("speed", 1.0)), no_audio=f.get("no_audio", False),
                              wait=False, id=Ticket(client, rid))
            elif request.op == "play":
                self.head.play(f["timings"], f.get("wav"), lang=f.get("lang"),
                               fmt=f.get("format", "auto"), no_audio=f.get("no_audio", False),
                               wait=False, id=Ticket(client, rid))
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

    # ---- clients ---------------------------------------------------------------------------
    async def serve_stream(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        peer = writer.get_extra_info("peername") or "unix socket"
        client = Client(str(peer), writer.write)
        self.clients.add(client)
        try:
            while not reader.at_eof():
                try:
                    line = await reader.readuntil(b"\n")
                except asyncio.IncompleteReadError as e:
                    line = e.partial           # the last line, without its newline
                except asyncio.LimitOverrunError:
                    client.send(protocol.event(None, "error", message=f"malformed line: longer "
                                               f"than {protocol.MAX_LINE} bytes; closing"))
                    break
                await self.handle_line(client, line)
                if client.alive:
                    await writer.drain()
        except (ConnectionError, OSError):
            pass                               # the client vanished; the head carries on
        finally:
            client.alive = False
            self.clients.discard(client)
            writer.close()

    async def serve_stdin(self) -> None:
        """stdin/stdout as one client; a thread reads (stdin may be a tty, a file or a pipe)."""
        lines: asyncio.Queue[bytes | None] = asyncio.Queue()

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
                    if len(pending) > protocol.MAX_LINE:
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

    async def run(self, listen: tuple[str, int] | None, socket_path: str | None,
                  sock: socket.socket | None = None) -> None:
        """Serve until quit; `sock`: the socket `bind(listen)` made (bound before the head opened)."""
        self.stop_event = asyncio.Event()
        servers = []
        if listen is not None:
            if sock is None:
                sock = bind(listen)
            server = await asyncio.start_server(self.serve_stream, sock=sock, limit=protocol.MAX_LINE)
            servers.append(server)
            host, port = server.sockets[0].getsockname()[:2]
            if not is_loopback(listen[0]):
                self.log(f"warning: serving on {host}:{port}, which is not loopback: anyone who "
                         "can reach it can make the robot speak\n")
            self.log(f"serve: listening on {host}:{port}\n")
        if socket_path is not None:
            remove_stale_socket(socket_path)
            server = await asyncio.start_unix_server(self.serve_stream, socket_path,
                                                     limit=protocol.MAX_LINE)
            os.chmod(socket_path, 0o600)       # this user only
            servers.append(server)
            self.log(f"serve: listening on {socket_path}\n")
        self.listening = len(servers)
        self.log("ready\n")
        stdin_task = asyncio.create_task(self.serve_stdin())
        try:
            await self.stop_event.wait()
        finally:
            stdin_task.cancel()
            for server in servers:
                server.close()
            if socket_path is not None:
                try:
                    os.unlink(socket_path)
                except OSError:
                    pass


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
