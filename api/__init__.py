"""liftplan: lift planning for a hydraulic crane-manipulator on a vessel at sea.

The few entry points of a lift (docs/python.md shows them in use):

    from liftplan import load_crane, read_lift, plan_lift, check_plan
    lift = read_lift()                       # the built-in lift, or read_lift("my_lift.toml")
    planned = plan_lift(lift)                # toppra (default) or plan_lift(lift, method="ocp")
    report = check_plan("plan.json")         # every cylinder, the pump and the slew drive along a plan

The physics lives in `liftplan.models`, the planners in `liftplan.planner`, the built-in crane
descriptions in `liftplan.urdf`.
"""
from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("liftplan")
except PackageNotFoundError:  # a checkout that was never installed
    __version__ = "0+unknown"

from liftplan.models.crane import load_crane
from liftplan.planner.lift import plan_lift, read_lift
from liftplan.planner.check import check_plan
__all__ = ["__version__", "load_crane", "read_lift", "plan_lift", "check_plan"]
