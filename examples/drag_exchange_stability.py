"""The largest stable step of the implicit drag, with one exchange of
neighbour velocities per step (`implicit_drag` as built) or more.

The scheme, per particle (eqs 10 and 11, linearised about rest):

    m (v' - v) / dt = -K x + beta (mean_j u_j - v'),   x' = x + dt v'

where u is the neighbours' velocity: the step's start for one exchange, the
last estimate of v' for each exchange after it. The script builds the
amplification matrix of (x, v) over one step and finds, by bisection, the
largest step at which no eigenvalue exceeds 1, for two networks:

- a ring of springs k, each particle dragged towards its two neighbours'
  mean (its alternating mode is the stiffest and the least damped);
- a cell-like network: a stiff ring (the membrane, springs k) around a
  soft triangular interior (springs k / 1000), each particle dragged
  towards the mean of every particle it is joined to.

The numbers are those of the Fig 10a layer (docs/accuracy.md, "Implicit
drag"): m = 1e-7 kg, beta = 2e-3 kg/s, k = 1.8 N/m, the M-M stiffness of
its critical step. Needs numpy; about six minutes on one core.

    python3 examples/drag_exchange_stability.py
"""

import numpy as np

MASS = 1e-7  # kg, a particle's mass at the scene's masses
BETA = 2e-3  # kg/s, eq 11's drag
K_STIFF = 1.8  # N/m


def ring(n=16):
    """Positions on a circle and the bonds between neighbours, all stiff."""
    angle = np.linspace(0, 2 * np.pi, n, endpoint=False)
    points = np.c_[np.cos(angle), np.sin(angle)] * n * 0.3e-6 / (2 * np.pi)
    bonds = [(i, (i + 1) % n, K_STIFF) for i in range(n)]
    return points, bonds


def cell(seed=1):
    """A stiff ring of 62 around 99 soft interior particles (lengths in um)."""
    rng = np.random.default_rng(seed)
    spacing = 0.5
    inside = [
        p
        for i in range(-12, 13)
        for j in range(-12, 13)
        if np.linalg.norm(p := np.array([i * spacing + (j % 2) * spacing / 2, j * spacing * np.sqrt(3) / 2])) < 2.6
    ]
    inside = [p + rng.normal(0, 0.05, 2) for p in inside]
    n_ring = int(2 * np.pi * 3 / 0.3)
    angle = np.linspace(0, 2 * np.pi, n_ring, endpoint=False)
    points = np.vstack([inside, 3 * np.c_[np.cos(angle), np.sin(angle)]])
    first_ring = len(inside)
    bonds = []
    for i in range(len(points)):
        for j in range(i + 1, len(points)):
            if i >= first_ring and (j - i == 1 or j - i == n_ring - 1):
                bonds.append((i, j, K_STIFF))
            elif np.linalg.norm(points[i] - points[j]) < 0.8:
                bonds.append((i, j, K_STIFF / 1000))
    return points * 1e-6, bonds


def matrices(points, bonds):
    """The stiffness matrix and the neighbour-mean operator, both 2N x 2N."""
    n = len(points)
    stiffness = np.zeros((2 * n, 2 * n))
    joined = np.zeros((n, n))
    for i, j, k in bonds:
        d = points[j] - points[i]
        block = k * np.outer(d, d) / d.dot(d)
        for a, b, sign in [(i, i, 1), (j, j, 1), (i, j, -1), (j, i, -1)]:
            stiffness[2 * a : 2 * a + 2, 2 * b : 2 * b + 2] += sign * block
        joined[i, j] = joined[j, i] = 1
    mean = np.kron(joined / joined.sum(1, keepdims=True), np.eye(2))
    return stiffness, mean


def growth(dt, mass, stiffness, mean, exchanges):
    """The largest eigenvalue modulus of one step's amplification matrix."""
    a = BETA * dt / mass
    one = np.eye(len(stiffness))
    force = -dt / mass * stiffness
    # v' = vx x + vv v, first from the start's velocities, then again
    vx, vv = force / (1 + a), (one + a * mean) / (1 + a)
    for _ in range(exchanges - 1):
        vx, vv = (force + a * mean @ vx) / (1 + a), (one + a * mean @ vv) / (1 + a)
    step = np.block([[one + dt * vx, dt * vv], [vx, vv]])
    return np.abs(np.linalg.eigvals(step)).max()


def largest_stable_step(mass, stiffness, mean, exchanges):
    """Bisection on a log scale between 1e-6 and 1e-1 s. Rigid motions give
    eigenvalues of 1 that rounding moves by about 1e-8, hence the margin."""
    low, high = 1e-6, 1e-1
    for _ in range(25):
        mid = np.sqrt(low * high)
        low, high = (mid, high) if growth(mid, mass, stiffness, mean, exchanges) <= 1 + 1e-5 else (low, mid)
    return low


def main():
    print("| network | masses | one exchange (s) | two (s) | three (s) |")
    print("|---|---|---|---|---|")
    for name, network in [("ring of 16", ring()), ("cell of 161", cell())]:
        stiffness, mean = matrices(*network)
        for scale in [1, 10]:
            steps = [largest_stable_step(MASS * scale, stiffness, mean, k) for k in (1, 2, 3)]
            print(f"| {name} | x{scale} | " + " | ".join(f"{s:.3g}" for s in steps) + " |")


if __name__ == "__main__":
    main()
