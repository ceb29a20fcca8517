"""The two-dimensional engine room: disc geometry (minimum image, Lees-Edwards images),
neighbour lists (cell lists, Verlet lists), the velocity-Verlet integration, the vector algebra
of one contact around the dimension-free scalar laws of :mod:`micro.contact`, and the step
kernel. A 3D engine gets a sibling ``micro/dem/d3/`` with the same module names and the same
kernel signature; :func:`micro.dem.kernels.step_kernel` picks the room by dimension."""
