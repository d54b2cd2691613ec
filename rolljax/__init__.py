"""rolljax: kinematics of two rigid bodies in rolling point contact, with spin, without slip.

Implements the Darboux-frame formulation of Cui and Dai, "A Darboux-Frame-Based
Formulation of Spin-Rolling Motion of Rigid Objects With Point Contact", IEEE
Trans. Robotics 26(2), 2010, in pure JAX: every function works under ``jax.jit``,
``jax.vmap``, ``jax.grad`` and ``jax.jacfwd``.
"""

import typing as _typing
from importlib.metadata import PackageNotFoundError as _PackageNotFoundError
from importlib.metadata import version as _version

from . import examples as examples
from . import losses as losses
from . import paths as paths
from . import surfaces as surfaces
from ._contact.arclength import arc_length as arc_length
from ._contact.arclength import arc_length_inverse as arc_length_inverse
from ._contact.arclength import paired_states as paired_states
from ._contact.curve_pair import Contact as Contact
from ._contact.curve_pair import InducedInvariants as InducedInvariants
from ._contact.curve_pair import Kinematics as Kinematics
from ._contact.curve_pair import angular_velocity as angular_velocity
from ._contact.curve_pair import angular_velocity_contact as angular_velocity_contact
from ._contact.curve_pair import angular_velocity_parts as angular_velocity_parts
from ._contact.curve_pair import contact_rates as contact_rates
from ._contact.curve_pair import induced_invariants as induced_invariants
from ._contact.curve_pair import kinematics as kinematics
from ._contact.curve_pair import moving_pose as moving_pose
from ._contact.curve_pair import point_velocity as point_velocity
from ._contact.point import AmbientContact as AmbientContact
from ._contact.point import ContactPoint as ContactPoint
from ._contact.point import RelativeCurvature as RelativeCurvature
from ._contact.point import contact_angle as contact_angle
from ._contact.point import contact_pose as contact_pose
from ._contact.point import relative_curvature as relative_curvature
from ._deprecation import DeprecatedNameWarning as DeprecatedNameWarning
from ._deprecation import module_getattr as _module_getattr
from ._derivatives.along_curves import MotionDerivatives as MotionDerivatives
from ._derivatives.along_curves import motion_derivatives as motion_derivatives
from ._derivatives.along_curves import point_derivatives as point_derivatives
from ._derivatives.forward import ForwardDerivatives as ForwardDerivatives
from ._derivatives.forward import forward_derivatives as forward_derivatives
from ._derivatives.forward import forward_point_derivatives as forward_point_derivatives
from ._drives.along_curves import RollingErrors as RollingErrors
from ._drives.along_curves import roll as roll
from ._drives.along_curves import rolling_errors as rolling_errors
from ._drives.forward import roll_along as roll_along
from ._drives.forward import roll_forward as roll_forward
from ._drives.vector_field import VectorField as VectorField
from ._drives.vector_field import roll_along_vector_field as roll_along_vector_field
from ._drives.vector_field import roll_forward_vector_field as roll_forward_vector_field
from ._drives.vector_field import roll_vector_field as roll_vector_field
from ._fit import FitResult as FitResult
from ._fit import fit as fit
from ._geometry.curve import Curve as Curve
from ._geometry.curve import curve_on_implicit as curve_on_implicit
from ._geometry.curve import curve_on_surface as curve_on_surface
from ._geometry.curve import surface_normal as surface_normal
from ._geometry.frame import Frame as Frame
from ._geometry.frame import Invariants as Invariants
from ._geometry.frame import SurfaceCurvatures as SurfaceCurvatures
from ._geometry.frame import darboux_frame as darboux_frame
from ._geometry.frame import invariants as invariants
from ._geometry.frame import surface_curvatures as surface_curvatures
from ._geometry.surface import ImplicitSurface as ImplicitSurface
from ._precision import Float32Warning as Float32Warning
from ._precision import checks_precision as _checks_precision
from ._trajectories.contact_curves import contact_curves as contact_curves
from ._trajectories.methods import load as load
from ._trajectories.methods import qpos as qpos
from ._trajectories.partner import partner_curve as partner_curve
from ._trajectories.partner import partner_rates as partner_rates
from ._trajectories.types import ForwardTrajectory as ForwardTrajectory
from ._trajectories.types import Motion as Motion
from ._trajectories.types import Trajectory as Trajectory


def _warn_on_float32() -> None:
    """Every public function warns once per process when JAX runs in float32 (rolljax/_precision.py)."""
    import inspect

    namespace = globals()
    for name, obj in list(namespace.items()):
        if not name.startswith("_") and inspect.isfunction(obj) and obj.__module__.startswith("rolljax."):
            namespace[name] = _checks_precision(obj)


_warn_on_float32()

# Old names, for one release (CHANGELOG.md): each access warns with a rolljax.DeprecatedNameWarning.  Type
# checkers see them as the new functions, and not the module __getattr__ (with it, any misspelt attribute of
# rolljax would pass as Any).
if _typing.TYPE_CHECKING:
    angular_velocity_frame = angular_velocity_contact
    roll_and_spin = angular_velocity_parts
    hermite_path = paths.hermite
else:
    __getattr__ = _module_getattr("rolljax", {
        "angular_velocity_frame": ("rolljax.angular_velocity_contact", lambda: angular_velocity_contact),
        "roll_and_spin": ("rolljax.angular_velocity_parts", lambda: angular_velocity_parts),
        "hermite_path": ("rolljax.paths.hermite", lambda: paths.hermite),
    })

try:
    __version__ = _version("rolljax")
except _PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"
