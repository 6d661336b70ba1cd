"""The one packaging fact ``pyproject.toml`` cannot state: ``conf/`` ships as ``uavfire.conf``.

Metadata, dependencies and console scripts live in ``pyproject.toml``. The packages
are found here rather than listed there, so a new ``uavfire`` subpackage or config
group is in the wheel without anyone remembering to list it. ``conf/`` keeps its
place at the top of the checkout; the wheel holds it as ``uavfire/conf/`` (its
groups as namespace packages of YAML files), found through Hydra's
``pkg://uavfire.conf`` search path.
"""

from setuptools import find_namespace_packages, find_packages, setup

CONF = ["uavfire.conf"] + [f"uavfire.conf.{p}" for p in find_namespace_packages(where="conf", exclude=["*__pycache__*"])]

setup(
    packages=find_packages(include=["uavfire", "uavfire.*"]) + CONF,
    package_dir={"uavfire.conf": "conf"},
    # the lazy packages' __init__.pyi: their __init__.py reads the names from it (lazy_loader.attach_stub)
    package_data={"": ["*.pyi"], **{p: ["*.yaml"] for p in CONF}},
)
