#!/usr/bin/env python3
"""Serves examples/web on 127.0.0.1 for test.sh and stores what the page POSTs to /result.

Usage: serve.py ROOT OUT_DIR PORT_FILE. It binds a free port, writes it to PORT_FILE, serves
ROOT, and saves each POST /result?module=P&ms=M&kernel_ms=K&error=E (P the module: f32,
f32-simd or fixed) as OUT_DIR/P.rgba with OUT_DIR/P.json beside it (written last, so its
presence means the pixels are complete).
"""
import functools
import http.server
import json
import os
import sys
import urllib.parse


class Handler(http.server.SimpleHTTPRequestHandler):
    out_dir = "."

    def do_POST(self):
        url = urllib.parse.urlparse(self.path)
        if url.path != "/result":
            self.send_error(404)
            return
        q = dict(urllib.parse.parse_qsl(url.query))
        module = q.get("module", "unknown")
        if module not in ("f32", "f32-simd", "fixed"):
            self.send_error(400)
            return
        body = self.rfile.read(int(self.headers.get("Content-Length", "0")))
        with open(os.path.join(self.out_dir, module + ".rgba"), "wb") as f:
            f.write(body)
        meta = {
            "kernel_ms": round(float(q.get("kernel_ms", "-1")), 1),
            "wall_ms": round(float(q.get("ms", "-1")), 1),
            "error": q.get("error", ""),
            "bytes": len(body),
        }
        tmp = os.path.join(self.out_dir, module + ".json.tmp")
        with open(tmp, "w") as f:
            json.dump(meta, f)
        os.replace(tmp, os.path.join(self.out_dir, module + ".json"))
        self.send_response(200)
        self.end_headers()

    def log_message(self, *args):
        pass


def main():
    root, out_dir, port_file = sys.argv[1:4]
    Handler.out_dir = out_dir
    handler = functools.partial(Handler, directory=root)
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    with open(port_file, "w") as f:
        f.write(str(server.server_address[1]))
    server.serve_forever()


if __name__ == "__main__":
    main()
