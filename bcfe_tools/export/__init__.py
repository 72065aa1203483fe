"""`bcfe export`: the identified feed-forward, the fitted bound and the bounded NRIC tick as
a dependency-free C99 library for a robot's real-time loop (docs/deploy.md).

- ``c/bcfe_controller.{h,c}`` — the hand-written library: the same arithmetic, in the same
  order, as the numba tick (:mod:`bcfe_tools.control._kernels`, ``_rigid``); the tests
  compile it and compare it tick by tick against that kernel in closed loop.
- :mod:`.block` — the flat parameter block the library loads (one packing: the controller's
  own arrays, :meth:`~bcfe_tools.control.BoundedNric.kernel_arrays`).
- :mod:`.build` — the system C compiler: find it, compile the library with strict flags.
- :mod:`.binding` — the compiled library through ctypes (tests, benchmarks).
- :mod:`.writer` — the output folder of `bcfe export --target c | ros2`.
"""
