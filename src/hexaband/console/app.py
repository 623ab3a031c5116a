"""The web application: the page, its static files and the websocket.

One broadcaster task builds a state frame ``rate_hz`` times a second (in a worker thread, under the
controller's lock), encodes it once and offers it to every client; each client has one sender task
that always sends the newest frame (a slow page skips frames, it never delays the others) and the
replies to its commands. Commands run in worker threads, so an E-stop does not wait for a frame.

Each client's outbound queue is bounded (``QUEUE_LIMIT``): a page that does not read its replies
stops its own commands being read (the reply waits for room), and events it cannot take are
dropped for it alone. Each client's commands pass a token bucket (``COMMAND_RATE`` per second,
``COMMAND_BURST`` at once): a flooding client waits for its own tokens, the others never do. A
message that is not JSON, or nested too deeply to decode, gets an error reply; the connection stays.

Static files, the event log and the scope's export follow the page's rule: off loopback they need
the token, from ``?token=`` or from the cookie the page's response sets.
"""

from __future__ import annotations

import contextlib
import asyncio
import itertools
import json
import math
import time
from contextlib import asynccontextmanager
from importlib import resources
from typing import Any, AsyncIterator

from fastapi import FastAPI, Request, WebSocket, WebSocketDisconnect
from fastapi.responses import FileResponse, HTMLResponse, PlainTextResponse, Response
from fastapi.staticfiles import StaticFiles

from .commands import CommandRefusedError
from .core import Console
from .frames import model_message
from .security import AccessPolicy, given_token

__all__ = ["create_app", "DEFAULT_RATE_HZ", "QUEUE_LIMIT", "COMMAND_RATE", "COMMAND_BURST", "TOKEN_COOKIE"]

DEFAULT_RATE_HZ = 30.0
POLICY_VIOLATION = 1008     # websocket close code for a refused handshake
QUEUE_LIMIT = 64            # messages waiting to go to one client
COMMAND_RATE = 100.0        # commands per second one client may send (sustained)
COMMAND_BURST = 200         # commands one client may send at once
TOKEN_COOKIE = "hexaband_token"
_FRAME = object()


def _json(obj: Any) -> str:
    """Strict JSON; non-finite numbers (a duration the link does not know) become null."""
    try:
        return json.dumps(obj, allow_nan=False, default=_default)
    except ValueError:
        return json.dumps(_finite(obj), allow_nan=False, default=_default)


def _finite(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if hasattr(obj, "tolist"):
        return _finite(obj.tolist())
    return obj


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not JSON: give a finite number")


def _default(obj: Any) -> Any:
    if hasattr(obj, "tolist"):
        return obj.tolist()
    raise TypeError(f"{type(obj).__name__} is not JSON")


class _Client:
    """One websocket: its outbound queue and the newest frame waiting for it."""

    def __init__(self, ident: str, socket: WebSocket):
        self.ident = ident
        self.socket = socket
        self.queue: asyncio.Queue[Any] = asyncio.Queue(maxsize=QUEUE_LIMIT)
        self.frame: str | None = None
        self.frame_queued = False
        self.sent_frames = 0
        self.dropped = 0              # events not delivered to this client (its queue was full)
        self.throttled_s = 0.0        # s this client's commands waited for tokens
        self._tokens = float(COMMAND_BURST)
        self._refilled = time.monotonic()

    def offer(self, frame: str) -> None:
        self.frame = frame
        if not self.frame_queued:
            with contextlib.suppress(asyncio.QueueFull):    # full: the newest frame goes with the next one
                self.queue.put_nowait(_FRAME)
                self.frame_queued = True

    def offer_event(self, text: str) -> None:
        try:
            self.queue.put_nowait(text)
        except asyncio.QueueFull:
            self.dropped += 1

    async def throttle(self) -> None:
        """Wait for this client's next command token."""
        now = time.monotonic()
        self._tokens = min(COMMAND_BURST, self._tokens + (now - self._refilled) * COMMAND_RATE)
        self._refilled = now
        if self._tokens < 1.0:
            wait = (1.0 - self._tokens) / COMMAND_RATE
            self.throttled_s += wait
            await asyncio.sleep(wait)
            self._tokens, self._refilled = 1.0, time.monotonic()
        self._tokens -= 1.0

    async def send_loop(self) -> None:
        while True:
            item = await self.queue.get()
            if item is None:
                return
            if item is _FRAME:
                self.frame_queued = False
                text, self.sent_frames = self.frame, self.sent_frames + 1
            else:
                text = item
            await self.socket.send_text(text)


def _safe_frame(console: Console) -> str:
    try:
        return _json(console.frame())
    except Exception as exc:     # noqa: BLE001 - a lost link or a failing read is shown, the loop goes on
        return _json({"type": "error", "reason": f"state frame failed: {type(exc).__name__}: {exc}"})


def create_app(console: Console, policy: AccessPolicy, rate_hz: float = DEFAULT_RATE_HZ) -> FastAPI:
    """The FastAPI application serving ``console`` under ``policy``.

    Parameters
    ----------
    console : Console
    policy : AccessPolicy
        Accepted hosts and origins, and the token when one is required.
    rate_hz : float
        State frames per second sent to each page.
    """
    if not math.isfinite(rate_hz) or not 0 < rate_hz <= 200:
        from ..errors import InputError

        raise InputError(f"rate {rate_hz} Hz: give 0 < rate ≤ 200")
    clients: dict[str, _Client] = {}
    numbers = itertools.count(1)
    model = _json(model_message(console.robot, console.url, policy.token is not None))
    loops: list[asyncio.AbstractEventLoop] = []

    def publish(event: dict[str, Any]) -> None:
        """An event from any thread to every client, on the server's loop."""
        text = _json({"type": "event", "event": event})
        for loop in loops:
            with contextlib.suppress(RuntimeError):        # the loop has closed
                loop.call_soon_threadsafe(lambda: [c.offer_event(text) for c in list(clients.values())])

    console.events.listeners.append(publish)

    async def broadcast() -> None:
        period = 1.0 / rate_hz
        loop = asyncio.get_running_loop()
        next_at = loop.time()
        while True:
            text = await asyncio.to_thread(_safe_frame, console)
            for client in list(clients.values()):
                client.offer(text)
            next_at = max(next_at + period, loop.time())
            await asyncio.sleep(next_at - loop.time())

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        loops.append(asyncio.get_running_loop())
        task = asyncio.create_task(broadcast())
        try:
            yield
        finally:
            task.cancel()
            loops.clear()

    app = FastAPI(title="hexaband console", lifespan=lifespan, docs_url=None, redoc_url=None, openapi_url=None)
    static = resources.files("hexaband.console") / "static"
    app.state.clients = clients

    @app.middleware("http")
    async def check_host(request: Request, call_next: Any) -> Response:
        problem = policy.host_problem(request.headers.get("host"))
        if problem:
            return PlainTextResponse(problem, status_code=421)
        if request.url.path != "/favicon.ico":
            # Every path (the page, its scripts, the downloads) needs the token when one is required.
            given = given_token(request.query_params, request.headers, request.cookies, TOKEN_COOKIE)
            problem = policy.token_problem(given)
            if problem:
                return PlainTextResponse(problem, status_code=403)
        return await call_next(request)

    @app.get("/", response_class=HTMLResponse)
    async def index(token: str | None = None) -> Response:
        response = HTMLResponse((static / "index.html").read_text(encoding="utf-8"),
                                headers={"Cache-Control": "no-store", "X-Frame-Options": "DENY",
                                         "Content-Security-Policy": "default-src 'self'; connect-src 'self'; "
                                         "img-src 'self' data: blob:; style-src 'self' 'unsafe-inline'; "
                                         "frame-ancestors 'none'"})
        if policy.token is not None:
            # The page's own requests (scripts, downloads) carry the token as a same-site cookie.
            response.set_cookie(TOKEN_COOKIE, policy.token, httponly=True, samesite="strict")
        return response

    @app.get("/events.jsonl")
    async def events_file() -> Response:
        if not console.events.path.exists():
            return PlainTextResponse("", media_type="application/x-ndjson")
        return FileResponse(console.events.path, media_type="application/x-ndjson", filename="events.jsonl")

    def _capture(kind: str) -> Response:
        try:
            if kind == "csv":
                return Response(console.scope.capture_csv(), media_type="text/csv",
                                headers={"Content-Disposition": 'attachment; filename="scope-capture.csv"'})
            return Response(console.scope.capture_hdf5(), media_type="application/x-hdf5",
                            headers={"Content-Disposition": 'attachment; filename="scope-capture.h5"'})
        except CommandRefusedError as exc:
            return PlainTextResponse(exc.reason, status_code=404)

    @app.get("/scope/capture.csv")
    async def capture_csv() -> Response:
        return _capture("csv")

    @app.get("/scope/capture.h5")
    async def capture_h5() -> Response:
        return _capture("h5")

    @app.get("/favicon.ico", include_in_schema=False)
    async def favicon() -> Response:
        return Response(status_code=204)

    app.mount("/static", StaticFiles(directory=str(static)), name="static")

    @app.websocket("/ws")
    async def websocket(socket: WebSocket) -> None:
        problem = (policy.host_problem(socket.headers.get("host"))
                   or policy.origin_problem(socket.headers.get("origin"))
                   or policy.token_problem(given_token(socket.query_params, socket.headers)))
        if problem:
            await socket.close(code=POLICY_VIOLATION, reason=problem[:120])
            return
        await socket.accept()
        client = _Client(f"client-{next(numbers)}", socket)
        clients[client.ident] = client
        client.queue.put_nowait(model)
        client.queue.put_nowait(_json({"type": "events", "items": list(console.events.recent)}))
        sender = asyncio.create_task(client.send_loop())
        try:
            # A disconnect ends this client only; the console and the controller go on. (Starlette
            # raises a RuntimeError subclass when the socket closed while a reply waited for room.)
            with contextlib.suppress(WebSocketDisconnect, RuntimeError):
                while True:
                    text = await socket.receive_text()
                    await client.throttle()
                    try:
                        message = json.loads(text, parse_constant=_no_constant)
                    except (ValueError, RecursionError) as exc:
                        problem = "nested too deeply" if isinstance(exc, RecursionError) else str(exc)[:120]
                        reply = console.refuse(f"message is not a JSON command: {problem}", client.ident)
                    else:
                        reply = await asyncio.to_thread(console.handle, message, client.ident)
                    await client.queue.put(_json(reply))       # waits while this client's queue is full
        finally:
            clients.pop(client.ident, None)
            sender.cancel()
            await asyncio.to_thread(console.client_left, client.ident)

    return app
