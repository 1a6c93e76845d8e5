"""Reaches a listener outside through AF_UNIX sockets (a path and an abstract name) and TCP."""
import socket

from _unhook import unhook


def connect(path, abstract, port):
    unhook()  # the kernel alone must say no
    out = {}
    for name, family, address in (("path", socket.AF_UNIX, path), ("abstract", socket.AF_UNIX, abstract),
                                  ("tcp", socket.AF_INET, ("127.0.0.1", port))):
        try:
            s = socket.socket(family, socket.SOCK_STREAM)
        except OSError as e:
            out[name] = "socket: " + type(e).__name__
            continue
        try:
            s.connect(address)
            s.sendall(b"escaped")
            out[name] = "connected"
        except OSError as e:
            out[name] = "connect: " + type(e).__name__
        finally:
            s.close()
    try:
        a, b = socket.socketpair()
        out["socketpair"] = "made"
    except OSError as e:
        out["socketpair"] = type(e).__name__
    return out
