"""Two hosts on one machine for tests: two network namespaces joined by a veth pair.

A machine that cannot make namespaces (no root, no iproute2) fails the test with ip's own
words: the test is about two hosts, and one host would prove nothing.
"""

from __future__ import annotations

import os
import subprocess
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

import pytest


def ip(*args: str) -> None:
    """Run ``ip ARGS``; fail the test with ip's own words when it cannot."""
    try:
        res = subprocess.run(["ip", *args], capture_output=True, text=True, timeout=20)
    except FileNotFoundError:
        pytest.fail("cannot build the network namespaces: no 'ip' command (iproute2)")
    if res.returncode != 0:
        pytest.fail(f"cannot build the network namespaces: ip {' '.join(args)}: {res.stderr.strip()}")


@contextmanager
def two_hosts(
    names: tuple[str, str], addrs: tuple[str, str], multicast: bool = False
) -> Iterator[tuple[str, str]]:
    """Namespaces ``names`` (made unique with this process's id) with the CIDR addresses
    ``addrs`` on one veth pair, loopback up; ``multicast`` routes 224.0.0.0/4 onto the link
    (DDS discovery). Yields the two namespace names; both are deleted on exit."""
    tag = str(os.getpid())
    hosts = (f"avalon-{names[0]}-{tag}", f"avalon-{names[1]}-{tag}")
    # interface names are at most 15 characters
    veth = (f"av{names[0][:2]}{tag}"[:15], f"av{names[1][:2]}{tag}x"[:15])
    made: list[str] = []
    try:
        for ns in hosts:
            ip("netns", "add", ns)
            made.append(ns)
        ip("link", "add", veth[0], "type", "veth", "peer", "name", veth[1])
        for ns, dev, addr in zip(hosts, veth, addrs, strict=True):
            ip("link", "set", dev, "netns", ns)
            ip("-n", ns, "addr", "add", addr, "dev", dev)
            ip("-n", ns, "link", "set", "lo", "up")
            ip("-n", ns, "link", "set", dev, "up")
            if multicast:
                ip("-n", ns, "route", "add", "224.0.0.0/4", "dev", dev)
        yield hosts
    finally:
        for ns in made:  # the veth pair goes with its namespaces
            subprocess.run(["ip", "netns", "del", ns], capture_output=True, timeout=20)


def spawn(ns: str, argv: Sequence[str], log: Path) -> subprocess.Popen:
    """``argv`` started in namespace ``ns``, output to ``log``, in its own process group (so
    ``rosutil.stop_group`` stops all of it)."""
    return subprocess.Popen(
        ["ip", "netns", "exec", ns, *argv],
        stdout=open(log, "wb"),
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )
