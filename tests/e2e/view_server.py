"""The server of `texforge view`, probed with raw sockets: it serves its own files and nothing
else, survives malformed requests, binds 127.0.0.1 by default, stops on Ctrl-C (SIGINT). Then the
same server as `texforge map` runs it, with request bodies for its /api/ paths: bounded (411
without Content-Length, 413 beyond the limit, a truncated body does not hang a thread), and still
no body anywhere else.
    python3 view_server.py TEXFORGE MODEL.glb CAMERAS.json [MESH.obj]
"""
import json, os, re, signal, socket, subprocess, sys, threading, time

texforge, model, cameras = sys.argv[1:4]
map_mesh = sys.argv[4] if len(sys.argv) > 4 else None
failures = 0


def check(ok, what):
    global failures
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures += 1


proc = subprocess.Popen([texforge, "view", model, "--photos", cameras, "--no-browser"], stdout=subprocess.PIPE,
                        stderr=subprocess.PIPE, text=True)
line = proc.stdout.readline()
m = re.search(r"http://([^:/]+):(\d+)/", line)
if not m:
    print("FAIL no URL printed: " + line + proc.stderr.read())
    sys.exit(1)
host, port = m.group(1), int(m.group(2))
check(host == "127.0.0.1", "prints a 127.0.0.1 URL: " + line.strip())


def raw(data, read=True, timeout=5.0, until_close=False):
    """Sends bytes, returns everything the server sends until it closes (or the timeout), or
    until one complete keep-alive response arrived (unless until_close)."""
    s = socket.create_connection((host, port), timeout=timeout)
    try:
        if data:
            s.sendall(data)
        if not read:
            return b""
        s.shutdown(socket.SHUT_WR) if read == "half" else None
        out = b""
        while True:
            try:
                chunk = s.recv(65536)
            except socket.timeout:
                break
            if not chunk:
                break
            out += chunk
            if b"\r\n\r\n" in out and not until_close:
                head, _, body = out.partition(b"\r\n\r\n")
                mlen = re.search(rb"Content-Length: (\d+)", head)
                if mlen and len(body) >= int(mlen.group(1)) and b"Connection: keep-alive" in head:
                    break
        return out
    finally:
        s.close()


def get(path, extra=b""):
    return raw(b"GET " + path + b" HTTP/1.1\r\nHost: x\r\nConnection: close\r\n" + extra + b"\r\n")


def status(resp):
    m = re.match(rb"HTTP/1\.1 (\d+)", resp)
    return int(m.group(1)) if m else None


def body(resp):
    return resp.partition(b"\r\n\r\n")[2]


# Listening address: 127.0.0.1 only (from the kernel's table).
with open("/proc/net/tcp") as f:
    listen = [l.split()[1] for l in f.readlines()[1:] if l.split()[3] == "0A"]
check("0100007F:%04X" % port in listen, "listens on 127.0.0.1:%d only" % port)

# Its own files.
r = get(b"/")
check(status(r) == 200 and b"<canvas" in body(r) and b"text/html" in r, "GET / -> 200 index.html")
r = get(b"/viewer.js")
check(status(r) == 200 and len(body(r)) > 100000, "GET /viewer.js -> 200 (%d bytes)" % len(body(r)))
r = get(b"/model.glb")
check(status(r) == 200 and body(r) == open(model, "rb").read(), "GET /model.glb -> the model's bytes")
r = get(b"/views.json")
views = json.loads(body(r)) if status(r) == 200 else {"views": []}
cams = json.load(open(cameras))
check(len(views["views"]) == len(cams["images"]), "views.json: %d views" % len(views["views"]))
photo0 = os.path.join(os.path.dirname(cameras), cams["images"][0]["image"])
r = get(("/" + views["views"][0]["photo"]).encode())
check(status(r) == 200 and body(r) == open(photo0, "rb").read(), "GET the first photo -> its bytes")
r = raw(b"HEAD /views.json HTTP/1.1\r\nConnection: close\r\n\r\n")
check(status(r) == 200 and body(r) == b"", "HEAD -> headers only")
r = raw(b"GET /index.html HTTP/1.1\r\n\r\nGET /views.json HTTP/1.1\r\nConnection: close\r\n\r\n", until_close=True)
check(r.count(b"HTTP/1.1 200 OK") == 2, "two pipelined requests on one connection -> two responses")

# ---- Range requests and ETag / If-None-Match (embed) ----
glb = open(model, "rb").read()
r = get(b"/model.glb", b"Range: bytes=4-11\r\n")
check(status(r) == 206 and body(r) == glb[4:12] and (b"Content-Range: bytes 4-11/%d" % len(glb)) in r,
      "Range: bytes=4-11 -> 206, those 8 bytes, Content-Range")
r = get(b"/model.glb", b"Range: bytes=-16\r\n")
check(status(r) == 206 and body(r) == glb[-16:], "Range: bytes=-16 -> the last 16 bytes")
r = get(b"/model.glb", b"Range: bytes=%d-\r\n" % len(glb))
check(status(r) == 416 and (b"Content-Range: bytes */%d" % len(glb)) in r, "a range past the end -> 416, bytes */SIZE")
etag = re.search(rb"ETag: (\"[^\"]+\")", get(b"/model.glb"))
check(etag is not None, "GET /model.glb has an ETag")
if etag:
    r = raw(b"GET /model.glb HTTP/1.1\r\nHost: x\r\nIf-None-Match: " + etag.group(1) + b"\r\n\r\n"
            b"GET /views.json HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n", until_close=True)
    check(r.startswith(b"HTTP/1.1 304 Not Modified") and b"HTTP/1.1 200 OK" in r and r.rstrip().endswith(b"}"),
          "If-None-Match with it -> 304 without a body, and the connection goes on (then views.json)")

# Nothing else: traversal in every spelling, absolute paths, files beside the photos.
secret = os.path.abspath(photo0)
for path in [b"/../../../../etc/passwd", b"/%2e%2e/%2e%2e/%2e%2e/etc/passwd", b"/%2E%2E%2F%2E%2E%2Fetc%2Fpasswd",
             b"/photos/..%2f..%2f..%2fetc%2fpasswd", b"/photos/../../cameras.json", b"/..%5c..%5cetc%5cpasswd",
             b"/etc/passwd", b"//etc/passwd", secret.encode(), b"/" + os.path.basename(cameras).encode(),
             b"/images/" + os.path.basename(photo0).encode(), b"/photos/", b"/index.html%00.png",
             b"http://127.0.0.1/../../etc/passwd", b"/./index.html", b"/.%2e/etc/passwd"]:
    r = get(path)
    check(status(r) == 404 and b"root:" not in r, "GET %s -> %s" % (path.decode(), status(r)))
check(status(raw(b"POST / HTTP/1.1\r\nConnection: close\r\n\r\n")) == 405, "POST -> 405")

# Malformed requests: each gets an error or a close, and the server keeps serving.
cases = {
    "garbage": os.urandom(2000).replace(b"\n", b"x"),
    "garbage with blank line": b"\x00\x01\x02 garbage \xff\xfe\r\n\r\n",
    "no version": b"GET /\r\n\r\n",
    "HTTP/2 preface": b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n",
    "header without colon": b"GET / HTTP/1.1\r\nHost x\r\n\r\n",
    "huge header": b"GET / HTTP/1.1\r\nX: " + b"a" * 200000 + b"\r\n\r\n",
    "many headers": b"GET / HTTP/1.1\r\n" + b"X-A: b\r\n" * 5000 + b"\r\n",
    "huge target": b"GET /" + b"a" * 100000 + b" HTTP/1.1\r\n\r\n",
    "body": b"POST / HTTP/1.1\r\nContent-Length: 4\r\n\r\nabcd",
    "chunked": b"GET / HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n0\r\n\r\n",
}
for name, data in cases.items():
    try:
        r = raw(data)
    except (ConnectionResetError, BrokenPipeError):
        r = b"(reset)"
    st = status(r)
    check(st in (400, 405, 431) or r in (b"", b"(reset)"), "%s -> %s" % (name, st or r[:20]))
# Truncated requests: the client goes away mid-head, or stops sending (held open meanwhile).
raw(b"GET /index.html HTTP/1.1\r\nHo", read=False)
stalled = [socket.create_connection((host, port)) for _ in range(20)]
for s in stalled:
    s.sendall(b"GET / HTTP/1.1\r\nHost")
t0 = time.time()
r = get(b"/")
check(status(r) == 200 and time.time() - t0 < 2, "serves while 20 connections hold truncated requests (%.2f s)" % (time.time() - t0))
for s in stalled:
    s.close()
# Many connections at once beyond the limit: refused or served, never a crash.
flood = []
for _ in range(100):
    try:
        flood.append(socket.create_connection((host, port), timeout=2))
    except OSError:
        break
for s in flood:
    s.close()
time.sleep(0.5)
check(status(get(b"/views.json")) == 200 and proc.poll() is None, "alive and serving after all of the above")

# Ctrl-C with a browser still connected: an idle keep-alive connection and a half-sent request.
held = socket.create_connection((host, port))
held.sendall(b"GET /views.json HTTP/1.1\r\n\r\n")
held.recv(65536)
half = socket.create_connection((host, port))
half.sendall(b"GET /index.html HTTP/1.1\r\nHo")
time.sleep(0.2)
t0 = time.time()
proc.send_signal(signal.SIGINT)
try:
    code = proc.wait(timeout=5)
except subprocess.TimeoutExpired:
    proc.kill()
    code = None
check(code == 0 and time.time() - t0 < 2, "SIGINT stops it with connections open: exit %s after %.2f s" % (code, time.time() - t0))
held.close()
half.close()

# ---- texforge map: the API's bodies ----
if map_mesh:
    proc = subprocess.Popen([texforge, "map", map_mesh, "--no-browser"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline()
    m = re.search(r"http://([^:/]+):(\d+)/", line)
    check(m is not None, "texforge map prints its URL: " + line.strip())
    if m:
        host, port = m.group(1), int(m.group(2))

        def post(path, data, headers=b""):
            return raw(b"POST " + path + b" HTTP/1.1\r\nHost: x\r\nConnection: close\r\n" + headers + b"\r\n" + data, until_close=True)

        r = get(b"/views.json")
        check(status(r) == 200 and json.loads(body(r)).get("mode") == "map", "map: views.json says mode map")
        r = get(b"/api/state")
        st = json.loads(body(r)) if status(r) == 200 else {}
        check((st.get("mesh") or {}).get("vertices", 0) > 0, "map: GET /api/state -> the mesh given on the command line")
        obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
        r = post(b"/api/mesh?name=tri.obj", obj, b"Content-Length: %d\r\n" % len(obj))
        check(status(r) == 200 and json.loads(body(r)).get("vertices") == 3, "map: POST a mesh with Content-Length -> 200, 3 vertices")
        r = post(b"/api/mesh?name=tri.obj", obj)
        check(status(r) == 411, "map: POST without Content-Length -> %s" % status(r))
        r = post(b"/api/mesh?name=tri.obj", b"4\r\nabcd\r\n0\r\n\r\n", b"Transfer-Encoding: chunked\r\n")
        check(status(r) == 411, "map: chunked POST -> %s" % status(r))
        r = post(b"/api/mesh?name=big.obj", b"", b"Content-Length: %d\r\n" % (300 << 20))
        check(status(r) == 413, "map: Content-Length of 300 MiB -> %s" % status(r))
        r = post(b"/index.html", b"abcd", b"Content-Length: 4\r\n")
        check(status(r) == 400, "map: a body to a non-API path -> %s" % status(r))
        r = post(b"/index.html", b"", b"Content-Length: 0\r\n")
        check(status(r) == 405, "map: POST to a non-API path -> %s" % status(r))
        r = post(b"/api/mesh?name=tri.obj", b"v 0", b"Content-Length: 5\r\nContent-Length: 5\r\n")
        check(status(r) == 400, "map: two Content-Length headers -> %s" % status(r))
        r = post(b"/api/map", b"{not json", b"Content-Length: 9\r\n")
        e = json.loads(body(r)).get("error", "") if status(r) == 422 else ""
        check("not JSON" in e, "map: a bad map request -> 422 with a one-line error: %s" % e)
        r = raw(b"DELETE /api/state HTTP/1.1\r\nConnection: close\r\n\r\n", until_close=True)
        check(status(r) == 405, "map: DELETE /api/state -> %s" % status(r))
        # Truncated bodies: the client sends part and goes away, or stalls (10 s limit per byte gap):
        # neither blocks the others.
        raw(b"POST /api/mesh?name=a.obj HTTP/1.1\r\nContent-Length: 1000\r\n\r\nv 0 0", read=False)
        stalled = [socket.create_connection((host, port)) for _ in range(10)]
        for s in stalled:
            s.sendall(b"POST /api/mesh?name=a.obj HTTP/1.1\r\nContent-Length: 100000\r\n\r\nv 0 0 0\n")
        t0 = time.time()
        r = get(b"/api/state")
        check(status(r) == 200 and time.time() - t0 < 2, "map: serves while 10 bodies stall (%.2f s)" % (time.time() - t0))
        for s in stalled:
            s.close()
        # A body split over many small sends arrives whole.
        s = socket.create_connection((host, port), timeout=5)
        s.sendall(b"POST /api/mesh?name=tri.obj HTTP/1.1\r\nConnection: close\r\nContent-Length: %d\r\n\r\n" % len(obj))
        for i in range(0, len(obj), 5):
            s.sendall(obj[i:i + 5])
            time.sleep(0.01)
        r = b""
        while True:
            c = s.recv(65536)
            if not c:
                break
            r += c
        s.close()
        check(status(r) == 200, "map: a body sent in pieces -> %s" % status(r))
        check(proc.poll() is None, "map: alive after all of the above")
    proc.send_signal(signal.SIGINT)
    try:
        code = proc.wait(timeout=5)
    except subprocess.TimeoutExpired:
        proc.kill()
        code = None
    check(code == 0, "map: SIGINT stops it: exit %s" % code)
sys.exit(1 if failures else 0)
