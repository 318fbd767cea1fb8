"""Ray, the optional engine that runs deckland's jobs on more machines than one (the
``ray`` extra). Nothing imports Ray until a command is given ``--ray``."""

from __future__ import annotations

import contextlib
import os

INSTALL = "pip install 'deckland[ray]' (or: bash scripts/setup.sh dev,learn,ray)"
"""How to get Ray, for the error that says it is missing."""


def _ray():
    try:
        import ray
    except ImportError:
        raise ValueError(f"--ray needs Ray, which is not installed: {INSTALL}") from None
    return ray


@contextlib.contextmanager
def session(address: str):
    """Ray, connected for the ``with`` block: ``local`` starts a Ray instance on this
    machine (one worker per core) and stops it afterwards; anything else is the address
    of a running cluster (``HOST:PORT`` of ``ray start --head``, or ``auto``)."""
    if not isinstance(address, str) or not address.strip():
        raise ValueError("--ray takes 'local' or a cluster's address (HOST:PORT, or auto)")
    ray = _ray()
    if ray.is_initialized():  # a caller's own session: use it and leave it running
        yield ray
        return
    if address == "local":
        ray.init(
            num_cpus=os.cpu_count() or 1,
            include_dashboard=False,
            log_to_driver=False,
            configure_logging=False,
        )
    else:
        try:
            ray.init(address=address, log_to_driver=False, configure_logging=False)
        except ConnectionError as error:
            raise ValueError(
                f"no Ray cluster answers at {address!r} ({error}); start one with"
                " `ray start --head`, or give --ray local"
            ) from None
    try:
        yield ray
    finally:
        ray.shutdown()
