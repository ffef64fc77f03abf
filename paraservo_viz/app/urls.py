"""The app's URL, for the command line and :attr:`ServoApp.url` alike (no imports: the app's
process prints it before anything heavy is loaded)."""

from __future__ import annotations


def app_url(host: str, port: int) -> str:
    """The URL a browser opens: a wildcard address as the loopback one, IPv6 in brackets
    (RFC 3986: ``http://[::1]:8080``)."""
    host = {"0.0.0.0": "127.0.0.1", "": "127.0.0.1", "::": "::1"}.get(host, host)
    return f"http://[{host}]:{port}" if ":" in host else f"http://{host}:{port}"
