"""The web application: the page, its static files and the websocket.

One broadcaster task builds a state frame ``rate_hz`` times a second (in a worker thread, under the
controller's lock), encodes it once and offers it to every client; each client has one sender task
that always sends the newest frame (a slow page skips frames, it never delays the others) and the
replies to its commands. Commands run in worker threads, so an E-stop does not wait for a frame.
"""

from __future__ import annotations

import contextlib
import asyncio
import itertools
import json
import math
from contextlib import asynccontextmanager
from importlib import resources
from typing import Any, AsyncIterator

from fastapi import FastAPI, Request, WebSocket, WebSocketDisconnect
from fastapi.responses import HTMLResponse, PlainTextResponse, Response
from fastapi.staticfiles import StaticFiles

from .core import Console
from .frames import model_message
from .security import AccessPolicy

__all__ = ["create_app", "DEFAULT_RATE_HZ"]

DEFAULT_RATE_HZ = 30.0
POLICY_VIOLATION = 1008     # websocket close code for a refused handshake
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


def _default(obj: Any) -> Any:
    if hasattr(obj, "tolist"):
        return obj.tolist()
    raise TypeError(f"{type(obj).__name__} is not JSON")


class _Client:
    """One websocket: its outbound queue and the newest frame waiting for it."""

    def __init__(self, ident: str, socket: WebSocket):
        self.ident = ident
        self.socket = socket
        self.queue: asyncio.Queue[Any] = asyncio.Queue()
        self.frame: str | None = None
        self.frame_queued = False
        self.sent_frames = 0

    def offer(self, frame: str) -> None:
        self.frame = frame
        if not self.frame_queued:
            self.frame_queued = True
            self.queue.put_nowait(_FRAME)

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
        task = asyncio.create_task(broadcast())
        try:
            yield
        finally:
            task.cancel()

    app = FastAPI(title="hexaband console", lifespan=lifespan, docs_url=None, redoc_url=None, openapi_url=None)
    static = resources.files("hexaband.console") / "static"
    app.state.clients = clients

    @app.middleware("http")
    async def check_host(request: Request, call_next: Any) -> Response:
        problem = policy.host_problem(request.headers.get("host"))
        if problem:
            return PlainTextResponse(problem, status_code=421)
        return await call_next(request)

    @app.get("/", response_class=HTMLResponse)
    async def index(token: str | None = None) -> Response:
        problem = policy.token_problem(token)
        if problem:
            return PlainTextResponse(problem, status_code=403)
        return HTMLResponse((static / "index.html").read_text(encoding="utf-8"),
                            headers={"Cache-Control": "no-store", "X-Frame-Options": "DENY",
                                     "Content-Security-Policy": "default-src 'self'; connect-src 'self'; "
                                     "img-src 'self' data: blob:; style-src 'self' 'unsafe-inline'; "
                                     "frame-ancestors 'none'"})

    @app.get("/favicon.ico", include_in_schema=False)
    async def favicon() -> Response:
        return Response(status_code=204)

    app.mount("/static", StaticFiles(directory=str(static)), name="static")

    @app.websocket("/ws")
    async def websocket(socket: WebSocket) -> None:
        problem = (policy.host_problem(socket.headers.get("host"))
                   or policy.origin_problem(socket.headers.get("origin"))
                   or policy.token_problem(socket.query_params.get("token")))
        if problem:
            await socket.close(code=POLICY_VIOLATION, reason=problem[:120])
            return
        await socket.accept()
        client = _Client(f"client-{next(numbers)}", socket)
        clients[client.ident] = client
        client.queue.put_nowait(model)
        sender = asyncio.create_task(client.send_loop())
        try:
            # A disconnect ends this client only; the console and the controller go on.
            with contextlib.suppress(WebSocketDisconnect):
                while True:
                    text = await socket.receive_text()
                    try:
                        message = json.loads(text)
                    except ValueError:
                        message = {"cmd": None}      # refused by console.handle with its reason
                    reply = await asyncio.to_thread(console.handle, message, client.ident)
                    client.queue.put_nowait(_json(reply))
        finally:
            clients.pop(client.ident, None)
            client.queue.put_nowait(None)
            sender.cancel()
            await asyncio.to_thread(console.client_left, client.ident)

    return app
