"""The numba layer: every ``@njit`` kernel of rins, and nothing else.

The rule, followed everywhere: a numba kernel lives in ``rins.core``, module for module
beside the Python class that builds its inputs (``core.vehicle`` beside
``truth.vehicle``, ``core.gimbal`` beside ``truth.turntable``, ``core.chebyshev`` beside
``numerics.chebyshev``, ``core.sensors`` beside ``sensors``); no module outside
``rins.core`` is compiled. Kernels take SI floats and contiguous float64 arrays in
radians, never Python objects; they allocate nothing per step and keep their state in the
arrays they are given, so that runs stream in chunks of any size with the same results.
The constant layout tables they read (column indices such as ``SEG_*``, ``PR_*``,
``STATE_SIZE``) are defined beside them. The measured speed choices stay with their
comments: the spelled-out Earth terms of the strapdown kernels, the inline tuple helpers,
the channel-major cell kernel of ``chebyshev``.

The fastmath rule: a kernel that a contracting kernel (``fastmath={"contract"}``) calls,
directly or through inlined helpers, says its own ``fastmath`` (``False`` where it should
not fuse). numba gives a kernel without it the fastmath of the first kernel that compiles
it as a callee (``inherit_if_not_set`` in ``numba/core/cpu.py``), and caches that copy for
every later caller, so its bits would depend on the order of compiling (docs/architecture.md,
the cold start; checked by tests/test_architecture.py).

Modules: ``earth`` (radii, gravity), ``rotations`` (quaternion helpers), ``smootherstep``,
``vehicle`` (trajectory kinematics, position integration), ``body_rates`` (omega_ib^b,
f^b of a moving vehicle), ``gimbal`` (turntable angles and the IMU point rates),
``static_imu`` (closed-form increments), ``chebyshev`` (the integrator's kernels),
``sensors`` (Eq. (10) and the stochastic terms on increments), ``random`` (xoshiro256++
streams and the ziggurat normal), ``strapdown`` and ``strapdown_nsample`` (the
mechanizations), ``allan`` (the phase and second-difference sums of ``rins allan``), ``batch`` (K static-base trajectories at once: counter-based noise, vectorised mechanization).
"""
