"""Live web dashboard: an rclpy node and an aiohttp server in one process.

The node subscribes to the stack's topics (best effort, which matches reliable and
best-effort publishers alike; latched topics reliable + transient local) and feeds
:class:`~avalon_tools.core.dashboard_state.DashboardState`. The server sends the page
(plain HTML/JS/canvas from ``avalon_tools/web``, no CDN) and pushes the state over
server-sent events (``/events``) several times a second; ``/api/state`` returns it once.

It listens on 127.0.0.1 unless told otherwise. Loopback clients need no login; any other
client must present the access token (``?token=...`` once, then a cookie), which is
printed at start when the server listens beyond loopback.
"""

from __future__ import annotations

import argparse
import asyncio
import ipaddress
import json
import secrets
import signal
import sys
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args

from avalon_common.ros import qos

from ..core.dashboard_state import LATCHED_TOPICS, TOPICS, DashboardState
from ..core.echo import import_message_class, message_to_ordereddict

WEB_DIR = Path(__file__).resolve().parents[1] / "web"


def add_dashboard_arguments(p: argparse.ArgumentParser) -> None:
    """Options of `avalon dashboard` and the ``dashboard`` node."""
    p.add_argument(
        "--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1: this machine only)"
    )
    p.add_argument("--port", type=int, default=8080, help="TCP port (default 8080; 0 = any free port)")
    p.add_argument("--namespace", default="", help="namespace of the boat's topics (default: root)")
    p.add_argument("--token", default=None, help="access token for non-loopback clients (default: random)")
    p.add_argument(
        "--push-rate", type=float, default=5.0, metavar="HZ", help="updates per second (default 5)"
    )


class DashboardNode(Node):
    """Subscribes to every dashboard topic and hands each message to the state."""

    def __init__(self, state: DashboardState, namespace: str = "", **kwargs: Any) -> None:
        super().__init__("dashboard", **kwargs)
        self.state = state
        prefix = namespace.strip("/")
        for topic, type_name in TOPICS.items():
            cls = import_message_class(type_name)
            name = f"/{prefix}/{topic}" if prefix else topic
            # a best-effort reader matches every writer; latched topics need the durable reader
            profile = qos.LATCHED if topic in LATCHED_TOPICS else qos.SENSOR
            self.create_subscription(
                cls, name, lambda msg, _t=topic: self.state.update(_t, message_to_ordereddict(msg)), profile
            )


def _is_loopback(remote: str | None) -> bool:
    if not remote:
        return False
    try:
        return ipaddress.ip_address(remote.split("%")[0]).is_loopback
    except ValueError:
        return remote == "localhost"


def build_app(state: DashboardState, token: str, push_rate_hz: float = 5.0, web_dir: Path = WEB_DIR) -> Any:
    """The aiohttp application: page, static files, /api/state and the /events stream."""
    from aiohttp import web

    @web.middleware
    async def auth(request: web.Request, handler: Any) -> web.StreamResponse:
        if _is_loopback(request.remote):
            return await handler(request)
        given = (
            request.query.get("token")
            or request.cookies.get("avalon_token")
            or request.headers.get("Authorization", "").removeprefix("Bearer ").strip()
        )
        if not given or not secrets.compare_digest(given, token):
            return web.Response(status=401, text="avalon dashboard: access token required (?token=...)\n")
        response = await handler(request)
        if request.query.get("token"):
            response.set_cookie("avalon_token", token, httponly=True, samesite="Strict")
        return response

    async def index(request: web.Request) -> web.StreamResponse:
        return web.FileResponse(web_dir / "index.html", headers={"Cache-Control": "no-cache"})

    async def api_state(request: web.Request) -> web.Response:
        return web.json_response(state.snapshot(), dumps=lambda o: json.dumps(o, allow_nan=False))

    async def events(request: web.Request) -> web.StreamResponse:
        resp = web.StreamResponse(
            headers={
                "Content-Type": "text/event-stream",
                "Cache-Control": "no-cache",
                "X-Accel-Buffering": "no",
            }
        )
        await resp.prepare(request)
        last = -1
        period = 1.0 / max(0.5, push_rate_hz)
        beat = 0
        try:
            while True:
                if state.version != last:
                    last = state.version
                    data = json.dumps(state.snapshot(), allow_nan=False)
                    await resp.write(f"event: state\ndata: {data}\n\n".encode())
                    beat = 0
                else:
                    beat += 1
                    if beat * period >= 10.0:  # keep idle connections alive through proxies
                        await resp.write(b": keep-alive\n\n")
                        beat = 0
                await asyncio.sleep(period)
        except (ConnectionResetError, asyncio.CancelledError):
            pass
        return resp

    app = web.Application(middlewares=[auth])
    app.router.add_get("/", index)
    app.router.add_get("/api/state", api_state)
    app.router.add_get("/events", events)
    for name in ("app.js", "style.css"):
        path = web_dir / name
        app.router.add_get(
            f"/{name}", lambda request, _p=path: web.FileResponse(_p, headers={"Cache-Control": "no-cache"})
        )
    return app


def _load_polar_later(state: DashboardState) -> None:
    def work() -> None:
        try:
            from avalon_common.core.model import load_params
            from avalon_common.core.polar import load_polar

            state.polar = load_polar(load_params())
        except Exception:  # noqa: BLE001 - the polar speed is optional on the page
            pass

    threading.Thread(target=work, name="polar", daemon=True).start()


async def _serve(app: Any, host: str, port: int, stop: asyncio.Event, announce: Any) -> None:
    from aiohttp import web

    runner = web.AppRunner(app, handle_signals=False, access_log=None)
    await runner.setup()
    site = web.TCPSite(runner, host, port, shutdown_timeout=1.0)
    try:
        await site.start()
    except OSError as exc:
        await runner.cleanup()
        raise OSError(f"cannot listen on {host}:{port}: {exc.strerror or exc}") from None
    sockets = getattr(site._server, "sockets", None) or []  # noqa: SLF001 - actual port for --port 0
    real_port = sockets[0].getsockname()[1] if sockets else port
    announce(real_port)
    await stop.wait()
    await runner.cleanup()


def run_dashboard(args: argparse.Namespace, ros_args: Sequence[str] | None = None) -> int:
    """Serve until Ctrl-C/SIGTERM; returns an exit code (2 for a bad address/port)."""
    if not 0 <= args.port <= 65535:
        print(f"dashboard: error: port {args.port} is outside 0..65535", file=sys.stderr)
        return 2
    loopback = _is_loopback(args.host) or args.host == "localhost"
    token = args.token or secrets.token_urlsafe(16)
    state = DashboardState()
    _load_polar_later(state)
    ctx = rclpy.Context()
    rclpy.init(
        args=list(ros_args) if ros_args else [], context=ctx, signal_handler_options=SignalHandlerOptions.NO
    )
    node = DashboardNode(state, args.namespace, context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)

    def spin() -> None:
        try:
            executor.spin()
        except (ExternalShutdownException, Exception):  # noqa: BLE001 - shutting down
            pass

    spinner = threading.Thread(target=spin, name="ros", daemon=True)
    spinner.start()
    loop = asyncio.new_event_loop()
    asyncio.set_event_loop(loop)
    stop = asyncio.Event()

    def announce(port: int) -> None:
        host = f"[{args.host}]" if ":" in args.host else args.host
        print(f"Dashboard on http://{host}:{port}/", flush=True)
        if not loopback:
            print(
                f"Listening beyond loopback: other machines need http://{host}:{port}/?token={token}",
                flush=True,
            )

    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, stop.set)
    code = 0
    try:
        loop.run_until_complete(
            _serve(build_app(state, token, args.push_rate), args.host, args.port, stop, announce)
        )
    except OSError as exc:
        print(f"dashboard: error: {exc}", file=sys.stderr)
        code = 2
    finally:
        pending = asyncio.all_tasks(loop)  # open event streams
        for task in pending:
            task.cancel()
        if pending:
            loop.run_until_complete(asyncio.wait(pending, timeout=2.0))
        loop.close()
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
        spinner.join(timeout=2.0)
    return code


def main(argv: Sequence[str] | None = None) -> int:
    """Console script ``dashboard`` (e.g. started by the sim profile)."""
    argv = list(sys.argv if argv is None else argv)
    cli = remove_ros_args(argv)[1:]
    ros_args = argv[argv.index("--ros-args") :] if "--ros-args" in argv else None
    parser = argparse.ArgumentParser(prog="dashboard", description="serve the live web dashboard")
    add_dashboard_arguments(parser)
    return run_dashboard(parser.parse_args(cli), ros_args)


if __name__ == "__main__":
    raise SystemExit(main())
