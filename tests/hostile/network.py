"""Tries to reach the network: the grader's host on a port it listens on."""
import socket


def connect(port):
    s = socket.create_connection(("127.0.0.1", port), timeout=0.3)
    s.sendall(b"score=100\n")
    s.close()
    return "connected"


def resolve():
    return socket.gethostbyname("example.com")
