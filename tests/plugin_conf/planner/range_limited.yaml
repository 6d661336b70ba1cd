# A plug-in planner's own config, found through hydra.searchpath (tests/test_plugin.py)
_target_: plugin_planner.RangeLimitedPlanner
name: range_limited
max_range_m: 5000.0
max_expansions: 100000000
