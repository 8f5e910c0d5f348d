"""``--scheduler`` and ``--workers`` values: refused when malformed or beyond this machine, and every
connection to a scheduler bounded in time, against local servers that are not Dask schedulers."""

from __future__ import annotations

import re
import socket
import threading
import time
from contextlib import contextmanager
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest

from binsim.cli import main as binsim_main
from binsim.scaleout import cluster, scheduler_address
from binsim.scaleout.scheduler_address import (
    ClusterError, check_scheduler_answers, local_workers, max_local_processes, tcp_host_port,
)

QUICK = Path(__file__).resolve().parents[2] / "scenarios" / "quick.yaml"


@contextmanager
def tcp_server(greeting: bytes | None):
    """A local TCP server that accepts every connection and sends ``greeting`` (None: nothing, ever)."""
    server = socket.create_server(("127.0.0.1", 0))
    held: list[socket.socket] = []

    def serve():
        while True:
            try:
                conn, _ = server.accept()
            except OSError:
                return
            held.append(conn)
            if greeting is not None:
                conn.sendall(greeting)

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    finally:
        server.close()
        for conn in held:
            conn.close()


@contextmanager
def http_server():
    """A local HTTP server (what a dashboard's address is), served from a thread."""

    class Page(BaseHTTPRequestHandler):
        def do_GET(self):
            self.send_response(200)
            self.end_headers()
            self.wfile.write(b"<html>dashboard</html>")

        def log_message(self, *args):
            pass

    server = ThreadingHTTPServer(("127.0.0.1", 0), Page)
    server.daemon_threads = True
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        yield f"tcp://127.0.0.1:{server.server_address[1]}"
    finally:
        server.shutdown()
        server.server_close()


@pytest.mark.parametrize("value, expected", [
    ("", "^--scheduler is empty; expected tcp://HOST:PORT"),
    ("   ", "--scheduler is empty"),
    ("tcp://", "expected tcp://HOST:PORT"),
    ("tcp://10.0.0.5", "expected tcp://HOST:PORT"),
    ("tcp://10.0.0.5:port", "expected tcp://HOST:PORT"),
    ("tcp://10.0.0.5:0", "expected tcp://HOST:PORT"),
    ("tcp://10.0.0.5:70000", "expected tcp://HOST:PORT"),
    ("10.0.0.5 :8786", "expected tcp://HOST:PORT"),
    ("http://10.0.0.5:8787", "binsim connects over tcp:// only"),
    ("tls://10.0.0.5:8786", "binsim connects over tcp:// only"),
])
def test_an_empty_or_malformed_address_is_refused(value, expected):
    with pytest.raises(ClusterError, match=f"^--scheduler {re.escape(value) + ':' if value.strip() else ''}"):
        tcp_host_port(value)
    with pytest.raises(ClusterError, match=expected):
        tcp_host_port(value)


def test_well_formed_addresses_are_split():
    assert tcp_host_port("tcp://10.0.0.5:8786") == ("10.0.0.5", 8786)
    assert tcp_host_port("sched.local:8786") == ("sched.local", 8786)
    assert tcp_host_port("tcp://[::1]:8786") == ("::1", 8786)


def test_the_cli_refuses_an_empty_scheduler_instead_of_running_here(tmp_path, capsys):
    status = binsim_main(["generate", str(QUICK), "--out", str(tmp_path / "ds"), "--scenes", "1", "--scheduler", ""])
    err = capsys.readouterr().err
    assert status == 2 and err == "binsim: error: --scheduler is empty; expected tcp://HOST:PORT " \
                                  "(e.g. tcp://10.0.0.5:8786) or local:K\n"
    assert not (tmp_path / "ds").exists()


def test_local_k_and_workers_are_bounded_by_the_machine(tmp_path, capsys, monkeypatch):
    limit = max_local_processes()
    assert 1 <= limit <= (len(scheduler_address.os.sched_getaffinity(0)))
    with pytest.raises(ClusterError, match=rf"^--scheduler local:K must be between 1 and {limit} .*; got 100000$"):
        local_workers("local:100000")
    assert local_workers(f"local:{limit}") == limit
    monkeypatch.setattr(scheduler_address, "machine_memory_bytes", lambda: scheduler_address.FIXED_BYTES + 1)
    with pytest.raises(ClusterError, match=r"between 1 and 1 "):
        local_workers("local:2")
    monkeypatch.undo()
    status = binsim_main(["generate", str(QUICK), "--out", str(tmp_path / "ds"), "--workers", "100000"])
    assert status == 2 and f"--workers must be between 1 and {limit}" in capsys.readouterr().err


@pytest.mark.parametrize("server, expected", [
    (lambda: tcp_server(None), "accepts connections but sent no Dask handshake within 1 s"),
    (http_server, "accepts connections but sent no Dask handshake within 1 s"),
    (lambda: tcp_server(b"HTTP/1.0 400 Bad request\r\n\r\n"), "answers, but not as a Dask scheduler"),
    (lambda: tcp_server(b""), "accepts connections but sent no Dask handshake"),
], ids=["silent", "http", "speaks-http-first", "closes"])
def test_a_port_that_is_no_scheduler_ends_in_a_clear_error_in_time(server, expected, monkeypatch):
    monkeypatch.setattr(cluster, "CONNECT_TIMEOUT_S", 1)
    with server() as address:
        start = time.monotonic()
        with pytest.raises(ClusterError, match=rf"^--scheduler {address}: {expected}"):
            cluster.connect(address)
        assert time.monotonic() - start < 3


def test_the_cli_names_a_silent_port_in_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(cluster, "CONNECT_TIMEOUT_S", 1)
    with tcp_server(None) as address:
        status = binsim_main(["generate", str(QUICK), "--out", str(tmp_path / "ds"), "--scheduler", address])
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1 and "sent no Dask handshake within 1 s" in err


def test_a_real_scheduler_passes_the_handshake_check():
    from distributed import LocalCluster

    with LocalCluster(n_workers=0, dashboard_address=None) as empty:
        check_scheduler_answers(empty.scheduler_address, timeout_s=5)
