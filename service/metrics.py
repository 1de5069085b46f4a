"""Prometheus metrics of the service, measured in the server process.

One :class:`Metrics` per app (``app.state.metrics``), each with its own
registry, exposed at ``GET /metrics`` in Prometheus' text format:

==========================================  =========  ====================================
name                                        type       what
==========================================  =========  ====================================
``airspring_http_requests_total``           counter    requests by ``method``, ``route``
                                                       (the path template, ``unmatched``
                                                       when answered before routing)
                                                       and ``status``
``airspring_identification_duration_seconds`` histogram  wall time of each identification,
                                                       by ``outcome`` (``ok``, ``error``,
                                                       ``busy``, ``worker_lost``,
                                                       ``timeout``), queueing included
``airspring_pool_workers``                  gauge      worker slots
``airspring_pool_busy_workers``             gauge      slots running a job now
``airspring_pool_queued_jobs``              gauge      jobs waiting for a slot
``airspring_pool_restarts_total``           counter    worker processes replaced
``airspring_pool_ready``                    gauge      1 while the pool takes work
==========================================  =========  ====================================

413 and 503 answers are ``airspring_http_requests_total{status="413"}`` (and
``"503"``); the pool's figures are read when the metrics are scraped. All of it
lives in the one server process, so one scrape covers every worker.
"""

from __future__ import annotations

import time
from collections.abc import Awaitable, Callable, Iterator
from typing import Any, TypeVar

from prometheus_client import CollectorRegistry, Counter, Histogram, generate_latest
from prometheus_client.core import CounterMetricFamily, GaugeMetricFamily, Metric
from prometheus_client.registry import Collector

from service.pool import JobTimeoutError, PoolFullError, PoolStats, WorkerLostError

__all__ = ["CONTENT_TYPE", "Metrics"]

#: The media type of the text exposition format.
CONTENT_TYPE = "text/plain; version=0.0.4; charset=utf-8"

R = TypeVar("R")

#: Bounds of the identification histogram [s]: a fit takes 5 ms to the 10 s budget.
_FIT_BUCKETS = (0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 20.0, 60.0)
_OUTCOMES: tuple[tuple[type[BaseException], str], ...] = (
    (PoolFullError, "busy"),
    (WorkerLostError, "worker_lost"),
    (JobTimeoutError, "timeout"),
)


class _PoolCollector(Collector):
    """The pool's state, read at each scrape."""

    def __init__(self, stats: Callable[[], PoolStats | None]) -> None:
        self._stats = stats

    def collect(self) -> Iterator[Metric]:
        stats = self._stats()
        if stats is None:
            return
        yield GaugeMetricFamily("airspring_pool_workers", "Worker slots.", stats.workers)
        yield GaugeMetricFamily(
            "airspring_pool_busy_workers", "Slots running a job now.", stats.busy
        )
        yield GaugeMetricFamily(
            "airspring_pool_queued_jobs", "Jobs waiting for a slot.", stats.queued
        )
        yield CounterMetricFamily(
            "airspring_pool_restarts", "Worker processes replaced.", stats.restarts
        )
        yield GaugeMetricFamily(
            "airspring_pool_ready", "1 while the pool takes work.", int(stats.ready)
        )


class Metrics:
    """The metrics of one app.

    Parameters
    ----------
    pool_stats : callable
        Returns the worker pool's :class:`~service.pool.PoolStats`, or None
        while there is no pool.
    """

    def __init__(self, pool_stats: Callable[[], PoolStats | None]) -> None:
        self.registry = CollectorRegistry()
        self._requests = Counter(
            "airspring_http_requests",
            "HTTP requests by method, route template and status.",
            ["method", "route", "status"],
            registry=self.registry,
        )
        self._fits = Histogram(
            "airspring_identification_duration_seconds",
            "Wall time of identifications in the server [s], queueing included, by outcome.",
            ["outcome"],
            buckets=_FIT_BUCKETS,
            registry=self.registry,
        )
        self._counters: dict[tuple[str, str, int], Any] = {}
        self.registry.register(_PoolCollector(pool_stats))

    def count_request(self, method: str, route: str, status: int) -> None:
        """Count one finished request."""
        key = (method, route, status)
        counter = self._counters.get(key)
        if counter is None:  # prometheus_client's labels() costs microseconds: look up once
            counter = self._counters[key] = self._requests.labels(method, route, str(status))
        counter.inc()

    async def timed_fit(self, run: Awaitable[R]) -> R:
        """Await an identification, observing its duration under its outcome."""
        start = time.perf_counter()
        outcome = "error"
        try:
            result = await run
            outcome = "ok"
            return result
        except BaseException as exc:
            outcome = next((name for kind, name in _OUTCOMES if isinstance(exc, kind)), "error")
            raise
        finally:
            self._fits.labels(outcome).observe(time.perf_counter() - start)

    def exposition(self) -> bytes:
        """Every metric in the text exposition format."""
        return generate_latest(self.registry)
