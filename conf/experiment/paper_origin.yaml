# @package _global_
# The paper sweep from the paper's take-off point, the grid origin (section 3.2.1): the
# `paper` experiment with `city.base: origin`, in its own directory.
#   make sweep EXPERIMENT=paper_origin
# Not the default: measured, the approach from the corner multiplies exact A*'s expansions
# per mission by 5-23 (docs/model.md "city.base"), so this sweep took 26.5 min on 2 cores
# (25 December 2026), against 8-9 min for `paper` and its 15-min budget; and some `large`
# fires lie beyond the round-trip range from the corner (rows with status `infeasible`).
defaults:
  - paper
  - _self_
out: results/paper_origin
city:
  base: origin
