"""``service.stored_fits``: what is kept of a stored fit's request."""

from __future__ import annotations

from service.stored_fits import request_digest


def test_a_request_digest_ignores_key_order_and_takes_any_integer() -> None:
    a = request_digest({"mass": 9600.0, "options": {"seed": 1, "max_starts": 8}})
    b = request_digest({"options": {"max_starts": 8, "seed": 1}, "mass": 9600.0})
    assert a == b and len(a) == 64
    big = request_digest({"options": {"seed": 2**70}})
    assert big != request_digest({"options": {"seed": 2**70 + 1}})
