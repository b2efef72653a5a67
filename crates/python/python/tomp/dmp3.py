"""tomp.dmp3: third-order dynamic movement primitives (DMP3), no robot needed.

Encode a sampled rest-to-rest motion into M weights per joint plus its duration,
decode weights back into positions, velocities, accelerations and jerks at any
rate and time scaling::

    import numpy as np, tomp
    t = np.linspace(0.0, 0.5, 126)
    s = t / t[-1]
    q = np.outer(10 * s**3 - 15 * s**4 + 6 * s**5, [1.0, -0.5])   # (K, 2)
    prim = tomp.dmp3.encode(t, q)          # Primitive: weights (2, 30)
    out = tomp.dmp3.decode(prim, dt=0.002, tau=1.2)   # 20 % slower
"""

from ._tomp import Dmp, Primitive, Trajectory, decode, encode

# A decoded motion is a tomp.Trajectory, the class of every trajectory of the package; the
# former name of its class stays for code that names it.
DecodedTrajectory = Trajectory

__all__ = ["DecodedTrajectory", "Dmp", "Primitive", "decode", "encode"]
