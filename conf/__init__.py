"""The Hydra config tree (``config.yaml`` and its groups), shipped in the wheel as ``uavfire.conf``.

``conf/`` stays at the top of the checkout; the build maps the package ``uavfire.conf``
onto it (``setup.py``), so an installed uavfire finds its configs through Hydra's
``pkg://uavfire.conf`` search path from any directory. This file only makes the
directory an importable package; Hydra reads the YAML files beside it.
"""
