"""The server of `texforge view`, probed with raw sockets: it serves its own files and nothing
else, survives malformed requests, binds 127.0.0.1 by default, stops on Ctrl-C (SIGINT).
    python3 view_server.py TEXFORGE MODEL.glb CAMERAS.json
"""
import json, os, re, signal, socket, subprocess, sys, threading, time

texforge, model, cameras = sys.argv[1:4]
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
sys.exit(1 if failures else 0)
