"""A private DDS domain per simulation run, found by probing the ports DDS binds.

Two simulations in one DDS domain hear each other: one run's health monitor sees the other's
sensors, its avoidance steers round the other's ships. So every simulation runs in a domain of
its own unless the user names one. RTPS (the DDS wire protocol, OMG DDSI-RTPS 2.x section 9.6.1)
puts domain ``d``'s participant ``p`` on unicast metatraffic port ``PB + DG*d + d1 + PG*p``
(PB 7400, DG 250, PG 2, d1 10); every participant binds its own port exclusively, so a domain in
which any participant of this host runs has the first of these ports taken.
"""

from __future__ import annotations

import os
import random
import socket
from collections.abc import Iterable

PORT_BASE = 7400
DOMAIN_GAIN = 250
PARTICIPANT_GAIN = 2
UNICAST_METATRAFFIC_OFFSET = 10
#: Highest domain id whose ports fit below 65535 with the RTPS port mapping.
MAX_DOMAIN_ID = 232
#: Participants per domain whose ports are probed (a domain whose first participants left may
#: still hold later ones).
PROBED_PARTICIPANTS = 4
#: Where a free domain is looked for: away from 0 (everyone's default) and the low ids people pick.
SEARCH_RANGE = range(120, MAX_DOMAIN_ID + 1)


class DomainError(RuntimeError):
    """No free DDS domain could be found, or a given one is out of range."""


def participant_port(domain_id: int, participant_id: int) -> int:
    """The RTPS unicast metatraffic port of one participant of one domain."""
    return (
        PORT_BASE + DOMAIN_GAIN * domain_id + UNICAST_METATRAFFIC_OFFSET + PARTICIPANT_GAIN * participant_id
    )


def port_in_use(port: int) -> bool:
    """Whether a UDP port is bound on this host (a bind without SO_REUSEADDR fails)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        try:
            sock.bind(("0.0.0.0", port))
        except OSError:
            return True
    return False


def domain_in_use(domain_id: int) -> bool:
    """Whether any of the first participants of ``domain_id`` runs on this host."""
    check_domain_id(domain_id)
    return any(port_in_use(participant_port(domain_id, p)) for p in range(PROBED_PARTICIPANTS))


def check_domain_id(domain_id: int) -> int:
    """``domain_id`` if it is a valid DDS domain id (0-232), else DomainError."""
    if not 0 <= domain_id <= MAX_DOMAIN_ID:
        raise DomainError(f"ROS domain id {domain_id} is outside 0-{MAX_DOMAIN_ID}")
    return domain_id


def free_domain(candidates: Iterable[int] | None = None, seed: int | None = None) -> int:
    """A domain id no participant of this host uses, probed in a shuffled order.

    The order is shuffled (seeded by the process id unless ``seed`` is given) so runs started
    at the same moment rarely probe the same id first.
    """
    ids = list(SEARCH_RANGE if candidates is None else candidates)
    random.Random(os.getpid() if seed is None else seed).shuffle(ids)
    for domain_id in ids:
        if not domain_in_use(domain_id):
            return domain_id
    raise DomainError(
        f"no free ROS domain among {len(ids)} probed (every one has a participant on this host)"
    )


def run_domain(requested: int | None, environ: dict[str, str]) -> tuple[int, str]:
    """The domain a simulation run uses and why: the user's ``--domain``, else ``ROS_DOMAIN_ID``
    if set, else a free one."""
    if requested is not None:
        return check_domain_id(requested), "--domain"
    if environ.get("ROS_DOMAIN_ID", "").strip():
        try:
            return check_domain_id(int(environ["ROS_DOMAIN_ID"])), "ROS_DOMAIN_ID"
        except ValueError:
            raise DomainError(f"ROS_DOMAIN_ID={environ['ROS_DOMAIN_ID']!r} is not a number") from None
    return free_domain(), "a free domain"
