#!/usr/bin/env python3
"""Serve the Quarry web app from the repository root on 127.0.0.1.

    python3 scripts/serve.py [--plain] [PORT]   (default 8000; 0 picks a free port)

Sends Cross-Origin-Opener-Policy: same-origin and Cross-Origin-Embedder-Policy:
require-corp, so the page is cross-origin isolated and the threaded build runs; the
right MIME types for .wasm and .js; and no caching, so a rebuild shows at once.
Prints the URL of the demo once it listens.

--plain leaves out COOP/COEP, like a plain static host (the tests use it for the
single-threaded fallback and the service-worker path).
"""

import http.server
import os
import socketserver
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


class Handler(http.server.SimpleHTTPRequestHandler):
    extensions_map = {
        **http.server.SimpleHTTPRequestHandler.extensions_map,
        ".wasm": "application/wasm",
        ".js": "text/javascript",
        ".mjs": "text/javascript",
        ".css": "text/css",
        ".html": "text/html; charset=utf-8",
        ".json": "application/json",
        ".wgsl": "text/plain; charset=utf-8",
        ".svg": "image/svg+xml",
    }

    # Send COOP/COEP (off with --plain).
    isolate = True

    def __init__(self, *args, **kwargs):
        super().__init__(*args, directory=ROOT, **kwargs)

    def end_headers(self):
        if self.isolate:
            self.send_header("Cross-Origin-Opener-Policy", "same-origin")
            self.send_header("Cross-Origin-Embedder-Policy", "require-corp")
            self.send_header("Cross-Origin-Resource-Policy", "same-origin")
        self.send_header("Cache-Control", "no-store, must-revalidate")
        self.send_header("Expires", "0")
        super().end_headers()

    def log_message(self, format, *args):
        if os.environ.get("QUARRY_SERVE_QUIET") != "1":
            super().log_message(format, *args)


class Server(socketserver.ThreadingMixIn, http.server.HTTPServer):
    daemon_threads = True
    allow_reuse_address = True


def main():
    args = sys.argv[1:]
    if "--plain" in args:
        args.remove("--plain")
        Handler.isolate = False
    port = int(args[0]) if args else 8000
    with Server(("127.0.0.1", port), Handler) as httpd:
        port = httpd.server_address[1]
        print(f"http://127.0.0.1:{port}/?demo=pit", flush=True)
        try:
            httpd.serve_forever()
        except KeyboardInterrupt:
            pass


if __name__ == "__main__":
    main()
