# A planner outside uavfire (docs/planners.md "Your own planner"): a class whose instances
# have a name and plan(problem) -> PlanResult. Name it by its class path or by an entry point:
#   planner=custom planner._target_=mypkg.MyPlanner
#   planner=custom planner.name=mine        (entry point "mine" of group uavfire.planners)
# Every other key of this node is a keyword argument of the class (+planner.KEY=VALUE adds one);
# a planner with parameters of its own ships its own planner/NAME.yaml (hydra.searchpath).
# No schema here: the class is imported, checked and built once before any work starts.
_target_: null
name: null
