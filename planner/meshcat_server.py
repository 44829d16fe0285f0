"""The meshcat server behind `liftplan view`, listening on 127.0.0.1 only.

meshcat's own server (`meshcat.servers.zmqserver`) binds its ZeroMQ socket to 127.0.0.1 but its web port
to every interface; this one is the same bridge with the web port on loopback too. Run as
`python -m liftplan.planner.meshcat_server`; it prints `zmq_url=...` and `web_url=...` as meshcat's does.
"""
from __future__ import annotations

import atexit
import re
import subprocess
import sys

HOST = "127.0.0.1"


def _loopback_bridge():
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class LoopbackBridge(ZMQWebSocketBridge):
        def make_app(self):
            app = super().make_app()
            listen = app.listen
            app.listen = lambda port, **options: listen(port, address=HOST, **options)
            return app

    return LoopbackBridge(host=HOST)


def start() -> tuple[subprocess.Popen, str, str]:
    """Start the server as a child process; (process, zmq_url, web_url). The child is killed when this
    process exits (normally, by Ctrl-C or by SIGTERM through the CLI's handler)."""
    proc = subprocess.Popen([sys.executable, "-u", "-m", "liftplan.planner.meshcat_server"],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, start_new_session=True)
    atexit.register(stop, proc)
    urls = {}
    while len(urls) < 2:
        line = proc.stdout.readline().decode("utf-8", "replace")
        if not line and proc.poll() is not None:
            raise RuntimeError(f"the meshcat server exited at start with status {proc.returncode}")
        match = re.match(r"(zmq_url|web_url)=(\S+)", line.strip())
        if match:
            urls[match.group(1)] = match.group(2)
    return proc, urls["zmq_url"], urls["web_url"]


def stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.kill()
        proc.wait(timeout=10)


def main() -> None:
    bridge = _loopback_bridge()
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass


if __name__ == "__main__":
    main()
