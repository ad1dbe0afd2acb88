"""Register the estimators of issue 4 with the :mod:`flybyinv.invert` front ends.

Importing this module adds::

    invert_inertia(obs, method="linear" | "integral" | "batch", ...)
    invert_com_offset(obs, method="joint" | "batch", bounds=..., ...)

(:func:`register` is idempotent; :func:`unregister` removes them again, for tests that check
the registry.)
"""

from __future__ import annotations

from . import COM_METHODS, INERTIA_METHODS, register_com_method, register_inertia_method
from . import batch as _batch
from . import com_fit as _com
from . import integral as _integral
from . import linear as _linear

INERTIA = ("linear", "integral", "batch")
COM = ("joint", "batch")


def register() -> None:
    """Add "linear", "integral", "batch" (inertia) and "joint", "batch" (offset)."""
    register_inertia_method("linear", _linear.linear, _linear.validate_options,
                            uses_stencil=True)
    register_inertia_method("integral", _integral.integral, _integral.validate_options)
    register_inertia_method("batch", _batch.batch, _batch.validate_options)
    register_com_method("joint", _com.joint, _com.validate_options)
    register_com_method("batch", _com.batch_com, _com.validate_batch_options)


def unregister() -> None:
    """Remove the methods added by :func:`register`."""
    for name in INERTIA:
        INERTIA_METHODS.pop(name, None)
    for name in COM:
        COM_METHODS.pop(name, None)


register()
