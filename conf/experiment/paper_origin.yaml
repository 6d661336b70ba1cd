# @package _global_
# The paper sweep from the paper's take-off point, the grid origin (section 3.2.1): the
# `paper` experiment with `city.base: origin`, in its own directory.
#   make sweep EXPERIMENT=paper_origin
# Not the default: measured, the approach from the corner multiplies exact A*'s expansions
# per mission by 5-23 (docs/model.md "city.base"), so this sweep takes hours on 2 cores,
# not the 15 minutes of `paper`; and some `large` fires lie beyond the round-trip range
# from the corner (rows with status `infeasible`, for every planner alike).
defaults:
  - paper
  - _self_
out: results/paper_origin
city:
  base: origin
