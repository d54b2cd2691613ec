"""Drives: how a rolling motion is prescribed, each supplying its state's rates and B's pose to one integrator.

- ``along_curves``: two contact curves and a rolling speed sigma (``roll``, eq. 16);
- ``forward``: B's angular velocity, with optional slip, on charts (``roll_forward``) or a path on A with a
  prescribed spin (``roll_along``);
- ``ambient``: the same two drives in ambient coordinates, for level sets and poles;
- ``vector_field``: each drive's state ODE in diffrax's form ``f(t, y, args)``;
- ``common``: what every drive shares (time-function inputs, step options, chart flags)."""
