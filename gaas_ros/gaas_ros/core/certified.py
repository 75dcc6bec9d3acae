"""One certificate per run: a scenario resolved to a verified certificate, named by a hash.

A `synthesis:` scenario is synthesized once per scenario content, not once per node: the first process
synthesizes under an exclusive lock and writes the certified scenario (the input with the certificate in
place of the synthesis options) atomically into a cache keyed by a hash of the file's bytes; the others
wait for the lock and read it. The cache is only a shortcut: every process verifies the certificate it
runs on, so a stale or edited cache entry can never be run unverified.

The cache directory is $GAAS_CACHE_DIR, else $XDG_CACHE_HOME/gaas_ros, else ~/.cache/gaas_ros.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from . import certificate as cf
from .certificate import Certificate
from .errors import GaasError
from .relation import Relation, WithRelation
from .scenario import Scenario, load_scenario, write_certified
from .verification import Verification, verify

LOCK_POLL = 0.05      # s between attempts to take the cache lock (so that a stop request is seen)


class Stopped(GaasError):
    """Asked to stop (SIGINT/SIGTERM) while waiting for or running the synthesis."""


@dataclass(frozen=True)
class Certified(WithRelation):
    scenario: Scenario          # as the node runs it: with the certificate in
    path: str                   # a scenario file with the certificate in (the input itself if it had one)
    relation: Relation
    verification: Verification
    id: str                     # certificate_id(cert, ε, r̄max)


def certificate_id(cert: Certificate, epsilon: float, rbar_max: float) -> str:
    """16 hex digits of SHA-256 over (M, K, a1, P, Q, R, S, ε, r̄max) as exact float64 bytes: two nodes
    run the same relation exactly when their ids agree."""
    h = hashlib.sha256(b"gaas certificate v1")
    for name in ("M", "K", "a1", "P", "Q", "R", "S"):
        a = np.ascontiguousarray(np.asarray(getattr(cert, name), dtype="<f8"))
        h.update(name.encode() + repr(a.shape).encode() + a.tobytes())
    h.update(np.array([epsilon, rbar_max], dtype="<f8").tobytes())
    return h.hexdigest()[:16]


def cache_dir() -> Path:
    if os.environ.get("GAAS_CACHE_DIR"):
        return Path(os.environ["GAAS_CACHE_DIR"])
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "gaas_ros"


def certify(path: str | Path, stop: Callable[[], bool] = lambda: False,
            log: Callable[[str], None] = lambda _text: None) -> Certified:
    """Load the scenario, resolve its certificate (the cache for `synthesis:`) and verify it.

    The verification is returned, passed or not: the caller refuses a failed one (Certified.verification).
    Raises InputError (bad file), InfeasibleError (no certificate), Stopped.
    """
    sc = load_scenario(path)
    if sc.certificate is None:
        path = cached(path, sc, stop, log)
        sc = load_scenario(path)
    rel = sc.resolve().relation
    v = verify(rel.problem, rel.cert, rbar_max=rel.rbar_max, input_form=sc.input_form, initial=sc.initial_state())
    return Certified(sc, str(Path(path).resolve()), rel, v, certificate_id(rel.cert, rel.problem.epsilon, rel.rbar_max))


def cached(source: str | Path, sc: Scenario, stop: Callable[[], bool], log: Callable[[str], None]) -> Path:
    """The certified scenario of `source` from the cache; synthesized and written there on a miss."""
    data = Path(source).read_bytes()
    key = hashlib.sha256(b"gaas_ros certified v1\0" + data).hexdigest()[:32]
    folder = cache_dir() / "certified" / key
    target = folder / (Path(source).stem + ".yaml")     # the stem keeps the scenario's default name
    if target.is_file():
        return target
    try:
        folder.mkdir(parents=True, exist_ok=True)
        lock = os.open(folder / "lock", os.O_CREAT | os.O_RDWR, 0o644)
    except OSError as exc:
        log(f"certificate cache {folder} not writable ({exc.strerror}): synthesizing without it")
        return _synthesize(source, sc, stop, folder=None)
    try:
        said = False
        while True:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if stop():
                    raise Stopped("stopped while another process synthesized the certificate") from None
                if not said:
                    said = True
                    log(f"another process is synthesizing the certificate of {source}; waiting for it")
                time.sleep(LOCK_POLL)
        if target.is_file():                             # written while we waited
            return target
        log(f"synthesizing the certificate of {source} (once; cached in {folder})")
        return _synthesize(source, sc, stop, folder, target)
    finally:
        os.close(lock)                                   # releases the lock


def _synthesize(source: str | Path, sc: Scenario, stop: Callable[[], bool], folder: Path | None,
                target: Path | None = None) -> Path:
    def progress(_i: int, _n: int, _text: str) -> None:
        if stop():
            raise Stopped("stopped during the synthesis")

    rel = sc.resolve(progress).relation
    problem, cert, rmax = rel.problem, rel.cert, rel.rbar_max
    keep = None if np.isclose(rmax, cf.drift_budget(cert.a1, problem.epsilon), rtol=1e-12, atol=0) else rmax
    if folder is None:                                   # no cache: a private file
        import tempfile

        folder = Path(tempfile.mkdtemp(prefix="gaas-certified-"))
        target = folder / (Path(source).stem + ".yaml")
    assert target is not None
    tmp = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    write_certified(source, problem, cert, tmp, rbar_max=keep)
    os.replace(tmp, target)                              # atomic: a reader sees all of it or nothing
    (folder / "source.json").write_text(json.dumps({"source": str(Path(source).resolve())}))
    return target
