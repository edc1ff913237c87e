"""`serve --workers N` as one object: the front on the one URL and N worker processes.

`WorkerSystem(...)` binds the front (`FrontServer`: a taken port fails here, before
any worker starts) and plans the workers: worker k is a `DemoServer` on the front's
port + k (`--port 0`: any free one), all admitted by the front under the one
session cap (`Balancer`, each at most its share), one join token for all when the
host is not loopback. With a class folder, the front answers /class (and the
teacher's controls, under the teacher's token) from the folder the workers write.
`start()` starts the workers and, once all serve, the front;
`stop()` stops both. The command line (app/cli/serve.py) only parses and prints.
"""

from __future__ import annotations

import threading

from app.web.server.capacity import Limits
from app.web.server.gate import is_loopback, new_token
from app.web.workers.balance import Balancer, shares
from app.web.workers.front import FrontServer
from app.web.workers.pool import WorkerPool
from app.web.workers.worker import WorkerSpec


class WorkerSystem:
    """The front on `host:port` (0: any free one; "auto": the next free from 8080) and
    `n` workers; `server`: the `DemoServer` keywords every worker gets (token, limits,
    recordings, class folder, ...); `record`, `rerun`, `laws`: as the serve flags."""

    def __init__(
        self,
        host: str,
        port: int | str,
        n: int,
        limits: Limits,
        server: dict,
        *,
        record: str | None = None,
        rerun: str = "off",
        laws: tuple[str, ...] = (),
    ) -> None:
        if port not in (0, "auto") and port + n > 65535:
            raise ValueError(f"--port {port}: the {n} workers need the ports above it, up to 65535")
        server = dict(server)
        if server.get("token") is None and not is_loopback(host):
            server["token"] = new_token()  # one token for the front and every worker
        if server.get("class_dir") and server["token"] and not server.get("teacher_token"):
            server["teacher_token"] = new_token()  # the class view's, on the front
        self.front = FrontServer(host, 8080 if port == "auto" else port, server["token"],
                                 next_free_port=port == "auto",
                                 teacher_token=server.get("teacher_token"))  # fmt: skip
        specs = [
            WorkerSpec(
                number=k,
                host=host,
                port=0 if port == 0 else self.front.port + k,
                next_free_port=port == "auto",
                server=server,  # its tabs are admitted by the front (`Balancer.take`)
                record=record,
                rerun=rerun,
                laws=laws,
            )
            for k in range(1, n + 1)
        ]
        self.pool = WorkerPool(specs, Balancer(limits, shares(limits.max_sessions, n)))
        if server.get("class_dir") is not None:  # the front reads the folder the workers write
            from app.lab.class_dir import ClassDir
            from app.web.server.routes import serve_class

            folder = ClassDir(server["class_dir"], server.get("class_experiment"))
            serve_class(self.front.door, folder, self.front.url)

    @property
    def url(self) -> str:
        return self.front.url

    @property
    def local_url(self) -> str:
        return self.front.local_url

    @property
    def ports(self) -> list[int]:
        """The workers' ports."""
        return self.pool.ports

    @property
    def exhausted(self) -> threading.Event:
        """Set when no worker is left to serve."""
        return self.pool.exhausted

    def start(self) -> None:
        """Start every worker, then the front; if a worker cannot start (WorkerFailed) or
        the front cannot listen (PortInUse), everything started is stopped and it raises."""
        try:
            self.pool.start()
        except BaseException:
            self.front.stop()
            raise
        try:
            self.front.serve(self.pool)
        except BaseException:
            self.stop()
            raise

    def stop(self) -> None:
        self.front.stop()
        self.pool.stop()
