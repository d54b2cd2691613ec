"""Time derivatives of the drives to any order, by the Taylor-mode engine of :mod:`rolljax._taylor_engine`:
along two curves (``motion_derivatives``) and for the forward drives (``forward_derivatives``)."""
