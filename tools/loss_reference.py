#!/usr/bin/env python3
"""Reference values of the paper's loss functions (Eqs. 6-11), for the unit test
`shapes_match_the_equations_at_sample_points` in server/core/src/losses.rs.

Written from the paper's equations alone, not from the Rust code: the wall location b is found by
bisection on 1 - exp(-1/b^n) = 0.95 (the paper's "95 % of the wall height at the bounds"), in
Python's exact decimal arithmetic at 50 digits. Run: python3 tools/loss_reference.py
"""
from decimal import Decimal as D, getcontext

getcontext().prec = 50


def exp(x):
    return x.exp()


def wall_location(n):
    lo, hi = D("0.01"), D("10")
    for _ in range(400):
        mid = (lo + hi) / 2
        if 1 - exp(-1 / mid**n) > D("0.95"):
            lo = mid  # the wall is still above 95 % at chi' = 1: b is larger
        else:
            hi = mid
    return (lo + hi) / 2


# The Groove parameters of the authors' code: c = 0.1, a1 = 10, a2 = 10, m = 2, n = 20.
C, A1, A2, M, N = D("0.1"), D(10), D(10), 2, 20
B = wall_location(N)


def gaussian(chi, g):
    return -exp(-((chi - g) ** 2) / (2 * C * C))


def polynomial(chi, g):
    return A2 * (chi - g) ** M


def scaled(chi, l, u):
    return (chi - (l + u) / 2) / ((u - l) / 2)


def wall(chi, l, u):
    return A1 * (1 - exp(-scaled(chi, l, u) ** N / B**N))


def groove(chi, g):
    return gaussian(chi, g) + polynomial(chi, g)


def swamp(chi, l, u):
    x = scaled(chi, l, u)
    return (A1 + A2 * x**M) * (1 - exp(-x**N / B**N)) - 1


def swamp_groove(chi, l, u, g):
    return gaussian(chi, g) + polynomial(chi, g) + wall(chi, l, u)


x, l, u, chi, g = D("0.05"), D("-0.2"), D("0.6"), D("0.55"), D("0.1")
for name, value in [
    ("b(n = 20)", B),
    ("gaussian(0.05; g = 0)", gaussian(x, 0)),
    ("groove(0.05; g = 0)", groove(x, 0)),
    ("wall(0.55; [-0.2, 0.6])", wall(chi, l, u)),
    ("swamp(0.55; [-0.2, 0.6])", swamp(chi, l, u)),
    ("swamp_groove(0.55; [-0.2, 0.6], g = 0.1)", swamp_groove(chi, l, u, g)),
    ("swamp(0.59; [-0.2, 0.6])", swamp(D("0.59"), l, u)),
    ("swamp(0.2; [-0.2, 0.6])", swamp(D("0.2"), l, u)),
]:
    print(f"{name:45} {value:.15e}")
