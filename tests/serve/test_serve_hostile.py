"""`semform serve` against what a page of another site, a broken client or a
hostile one sends (issue 31): forged origins and hosts, bodies that are not
JSON or have no length, chunked bodies past the limit, lists too long,
half-applied lists, slow and stalled clients beside normal ones, SIGTERM in
the middle of a long list. Loopback only; every loop is bounded in count
and time. Figures: docs/reliability.md."""

import json
import signal
import socket
import threading
import time

from test_serve_api import Server, model_dir, modify, server  # noqa: F401 (fixtures) the same harness


def raw(server, data, source="127.0.0.1", timeout=10):
    """Sends raw bytes, returns (status, body dict or bytes)."""
    s = socket.create_connection((server.host, server.port), timeout=timeout, source_address=(source, 0))
    try:
        s.sendall(data)
        buf = b""
        while True:
            chunk = s.recv(65536)
            if not chunk:
                break
            buf += chunk
            head, sep, body = buf.partition(b"\r\n\r\n")
            if sep:
                length = [int(l.split(b":")[1]) for l in head.split(b"\r\n") if l.lower().startswith(b"content-length")]
                if length and len(body) >= length[0]:
                    break
        head, _, body = buf.partition(b"\r\n\r\n")
        status = int(head.split(b" ")[1])
        return status, json.loads(body) if body.startswith(b"{") else body
    finally:
        s.close()


def post(path, body, **headers):
    h = {"Host": "127.0.0.1", "Content-Type": "application/json", "Content-Length": str(len(body))}
    h.update(headers)
    lines = "".join(f"{k}: {v}\r\n" for k, v in h.items() if v is not None)
    return f"POST {path} HTTP/1.1\r\n{lines}Connection: close\r\n\r\n".encode() + body


def test_what_a_page_of_another_site_can_send_is_refused(server):
    body = json.dumps(modify("boss", height=9)).encode()
    host = f"127.0.0.1:{server.port}"
    cases = [
        # The request: a simple cross-site POST, foreign Origin and Host.
        (dict(Host="evil.example", Origin="http://evil.example", **{"Content-Type": "text/plain"}), 421),
        (dict(Host=host, Origin="http://evil.example"), 403),              # forged from another origin
        (dict(Host=host, **{"Content-Type": "text/plain"}), 415),          # a simple request, no preflight
        (dict(Host=host, **{"Content-Type": "application/x-www-form-urlencoded"}), 415),  # a form
        (dict(Host=host, **{"Content-Type": None}), 415),                  # no type at all (fetch no-cors)
        (dict(Host=host, **{"Sec-Fetch-Site": "cross-site"}), 403),
        (dict(Host=f"evil.example:{server.port}"), 421),                   # DNS rebinding
    ]
    for headers, status in cases:
        st, e = raw(server, post("/api/ops", body, **headers))
        assert st == status, (headers, st, e)
        assert e["error"], e
    # A foreign Host cannot read answers either (DNS rebinding reads with GET).
    st, _ = raw(server, b"GET /api/model HTTP/1.1\r\nHost: evil.example\r\nConnection: close\r\n\r\n")
    assert st == 421
    st, _ = raw(server, b"GET / HTTP/1.1\r\nHost: evil.example\r\nConnection: close\r\n\r\n")
    assert st == 421
    # Nothing was committed; the page's own requests still work.
    assert server.request("GET", "/api/model")[1]["revision"] == 0
    st, r = server.request("POST", "/api/ops", modify("boss", height=9),
                           headers={"Origin": f"http://{host}", "Sec-Fetch-Site": "same-origin"})
    assert st == 200 and r["revision"] == 1
    st, r = raw(server, post("/api/undo", b"", Host=f"localhost:{server.port}"))
    assert st == 200 and r["revision"] == 0


def test_bodies_without_length_or_type_get_an_immediate_specific_answer(server):
    t0 = time.time()
    # A bare POST (curl -X POST with no body): no Content-Length, no type.
    st, e = raw(server, f"POST /api/undo HTTP/1.1\r\nHost: 127.0.0.1:{server.port}\r\n\r\n".encode())
    assert st == 411 and "Content-Length" in e["error"]
    st, e = raw(server, post("/api/undo", b"", Host=f"127.0.0.1:{server.port}", **{"Content-Type": None}))
    assert st == 415 and "application/json" in e["error"]
    st, e = raw(server, post("/api/ops", b"", Host=f"127.0.0.1:{server.port}"))
    assert st == 400 and "empty" in e["error"]
    assert time.time() - t0 < 5  # not the read timeout


def test_a_chunked_body_is_counted_while_it_is_read(server):
    s = socket.create_connection((server.host, server.port), timeout=20)
    s.sendall(f"POST /api/ops HTTP/1.1\r\nHost: 127.0.0.1:{server.port}\r\nContent-Type: application/json\r\n"
              "Transfer-Encoding: chunked\r\n\r\n".encode())
    chunk = b"0," * (1 << 19)  # 1 MiB a chunk
    sent, answer = 0, b""
    try:
        for _ in range(64):  # at most 64 MiB; the server stops it at 16
            s.sendall(b"%x\r\n" % len(chunk) + chunk + b"\r\n")
            sent += len(chunk)
    except (BrokenPipeError, ConnectionResetError):
        pass
    try:
        answer = s.recv(65536)
    except (ConnectionResetError, socket.timeout):
        pass
    s.close()
    assert sent < 40 << 20  # refused part way, not read whole
    if answer:
        assert b" 413 " in answer.split(b"\r\n")[0]
    assert server.request("GET", "/api/model")[1]["revision"] == 0


def test_lists_are_capped_all_or_nothing_and_answers_finite(server):
    st, e = server.request("POST", "/api/ops", modify("boss", height=9) * 1001)
    assert st == 413 and "1000" in e["error"]
    for bad in ([{"op": "modify", "feature": "boss", "params": {"hieght": 9}}],
                [{"op": "add_constraint", "constraint": {"id": "c", "relation": "boss.hieght == 3"}}],
                [{"op": "remove_constraint", "constraint": "none"}],
                [{"op": "add_constraint", "constraint": {"id": "c", "relation": "(" * 15000 + "1" + ")" * 15000
                                                         + " == 1"}}]):
        st, e = server.request("POST", "/api/ops", modify("boss", height=9) + bad)
        assert st == 400 and e["pointer"].startswith("/1"), e
        assert server.request("GET", "/api/model")[1]["revision"] == 0  # the first was not kept
    # A class draft whose range spans the doubles: its samples are not
    # finite, and no answer may say null for them.
    rib = server.request("GET", "/api/model")[1]["classes"]["Rib"]
    rib["parameters"]["height"]["range"] = [-1.7e308, 1.7e308]
    st, e = server.request("POST", "/api/validate-class", {"class": "Rib", "definition": rib, "samples": 4})
    assert "null" not in json.dumps(e), e
    assert st == 200 or (st == 400 and "finite" in e["error"]), e
    # The server lived through all of it.
    assert server.request("GET", "/api/check")[0] == 200


def test_a_long_list_reports_progress_can_be_cancelled_and_sigterm_ends_it(model_dir):
    s = Server(str(model_dir / "model.json"))
    try:
        ops = [op for k in range(500) for op in modify("boss", height=9 + (k % 5) * 0.1)]
        result = {}

        def edit():
            result["answer"] = s.request("POST", "/api/ops", ops)

        th = threading.Thread(target=edit)
        th.start()
        deadline = time.time() + 30
        status = {}
        while time.time() < deadline:
            st, status = s.request("GET", "/api/status")
            assert st == 200
            if status["busy"] and status["operation"] > 2:
                break
            time.sleep(0.05)
        assert status["busy"] and status["operations"] == 500, status
        st, c = s.request("POST", "/api/cancel", {})
        assert st == 200 and c["cancelling"] is True
        th.join(timeout=30)
        st, e = result["answer"]
        assert st == 409 and "cancelled" in e["error"], (st, e)
        assert s.request("GET", "/api/model")[1]["revision"] == 0  # rolled back whole
        # SIGTERM in the middle of another long list: the server ends promptly.
        th = threading.Thread(target=edit)
        th.start()
        while not s.request("GET", "/api/status")[1]["busy"]:
            time.sleep(0.05)
        t0 = time.time()
        s.proc.send_signal(signal.SIGTERM)
        assert s.proc.wait(timeout=15) == 0
        assert time.time() - t0 < 12
        th.join(timeout=30)
    finally:
        if s.proc.poll() is None:
            s.proc.kill()


def test_slow_stalled_and_oversized_clients_beside_normal_ones(server):
    # 40 connections that trickle a header line every 2 s, 10 that say
    # nothing, 5 that announce 10 MB bodies and stall, all from another
    # loopback address (another client), while a normal client keeps asking.
    stop = threading.Event()
    socks, lock = [], threading.Lock()
    refused = [0]

    def open_conn():
        try:
            c = socket.create_connection((server.host, server.port), timeout=30, source_address=("127.0.0.2", 0))
        except OSError:
            return None
        with lock:
            socks.append(c)
        return c

    def trickler():
        c = open_conn()
        if c is None:
            return
        try:
            c.sendall(f"GET /api/model HTTP/1.1\r\nHost: 127.0.0.1:{server.port}\r\n".encode())
            while not stop.wait(2):
                c.sendall(b"X-Slow: 1\r\n")
        except OSError:
            with lock:
                refused[0] += 1

    def staller():
        c = open_conn()
        if c is None:
            return
        try:
            c.sendall(post("/api/ops", b"", Host=f"127.0.0.1:{server.port}", **{"Content-Length": "10000000"})
                      + b"[")
            stop.wait(20)
        except OSError:
            pass

    threads = [threading.Thread(target=trickler) for _ in range(40)]
    threads += [threading.Thread(target=staller) for _ in range(5)]
    threads += [threading.Thread(target=open_conn) for _ in range(10)]
    for t in threads:
        t.start()
    times = []
    try:
        time.sleep(1)
        t_end = time.time() + 12
        while time.time() < t_end:
            t0 = time.time()
            st, m = server.request("GET", "/api/model")
            times.append(time.time() - t0)
            assert st == 200 and m["revision"] == 0
            time.sleep(0.25)
        st, r = server.request("POST", "/api/ops", modify("boss", height=9))
        assert st == 200 and r["revision"] == 1
        # Past the per-client cap, a client gets a clear 503 rather than a hang.
        extra = socket.create_connection((server.host, server.port), timeout=10, source_address=("127.0.0.2", 0))
        extra.sendall(f"GET /api/model HTTP/1.1\r\nHost: 127.0.0.1:{server.port}\r\nConnection: close\r\n\r\n"
                      .encode())
        answer = extra.recv(4096)
        extra.close()
        assert answer.startswith(b"HTTP/1.1 503") or answer.startswith(b"HTTP/1.1 200"), answer[:80]
    finally:
        stop.set()
        for t in threads:
            t.join(timeout=30)
        for c in socks:
            c.close()
    assert max(times) < 2.0, times  # every normal request answered, none near its timeout
    print(f"normal GET /api/model beside 55 hostile connections: {len(times)} requests, "
          f"median {sorted(times)[len(times) // 2] * 1000:.1f} ms, max {max(times) * 1000:.1f} ms; "
          f"trickling clients cut: {refused[0]} of 40")
